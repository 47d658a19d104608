# expect: step must be a positive number of seconds, got 0.0
name: c
time: {start: 0.0, stop: 1.0, step: 0}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu}
