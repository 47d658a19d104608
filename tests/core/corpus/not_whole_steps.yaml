# expect: is not a whole number of steps of 0.3
name: c
time: {start: 0.0, stop: 1.0, step: 0.3}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu}
