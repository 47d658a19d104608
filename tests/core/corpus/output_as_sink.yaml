# expect: m2.v is an output and cannot be connected as a sink
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu}
  m2: {fmu: fmus/MassSpringDamper.fmu}
connections:
  - m1.x -> m2.v
