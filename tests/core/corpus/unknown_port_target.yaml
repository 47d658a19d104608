# expect: spring has no input 'x3'
# expect: inputs of spring: x1, v1, x2, v2
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu}
  spring: {python: 'cosim.blocks:Spring'}
connections:
  - m1.x -> spring.x3
