# expect: m1.x is a scalar port, not an array: write m1.x without [1]
# expect: scalar_port_index.yaml:9
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu}
  spring: {python: 'cosim.blocks:Spring'}
connections:
  - m1.x[1] -> spring.x1
