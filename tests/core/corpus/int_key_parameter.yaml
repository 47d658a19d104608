# expect: MassSpringDamper has no parameter or input '1'
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu, parameters: {1: 2.0}}
