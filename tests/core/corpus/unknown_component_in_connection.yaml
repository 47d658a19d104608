# expect: unknown component 'm2'; did you mean 'm1'?; components: m1, spring
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu}
  spring: {python: 'cosim.blocks:Spring'}
connections:
  - m2.x -> spring.x1
