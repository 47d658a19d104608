# expect: components.m1.every: Input should be greater than or equal to 1
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu, every: 0}
