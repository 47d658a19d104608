# expect: scenario name '/tmp/elsewhere' must be
name: /tmp/elsewhere
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu}
