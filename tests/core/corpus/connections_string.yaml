# expect: connections: Input should be a valid list
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu}
connections: m1.x -> m1.F
