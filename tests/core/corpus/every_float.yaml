# expect: components.m1.every: Input should be a valid integer
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu, every: 2.5}
