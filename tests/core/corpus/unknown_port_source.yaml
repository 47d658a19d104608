# expect: m1 has no output 'xx'; did you mean 'x'?
# expect: outputs of m1: x, v, a, steps, moving
# expect: unknown_port_source.yaml:11
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu}
  spring: {python: 'cosim.blocks:Spring'}
connections:
  - m1.x -> spring.x1
  - m1.xx -> spring.x2
