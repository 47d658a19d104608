# expect: MassSpringDamper has no parameter or input 'mass'
# expect: valid: F, c, fail_at, k, m
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu, parameters: {mass: 2.0}}
