# expect: type mismatch: m1.steps is Integer but spring.x1 is Real
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu}
  spring: {python: 'cosim.blocks:Spring'}
connections:
  - m1.steps -> spring.x1
