# expect: event target 'spring.x1' is a connected input
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu}
  spring: {python: 'cosim.blocks:Spring'}
connections:
  - m1.x -> spring.x1
events:
  - {at: 0.5, set: {spring.x1: 2.0}}
