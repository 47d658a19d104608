# expect: input spring.x1 is driven twice: by m1.x
# expect: and by m1.v
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu}
  spring: {python: 'cosim.blocks:Spring'}
connections:
  - m1.x -> spring.x1
  - m1.v -> spring.x1
