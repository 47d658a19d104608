# expect: connection 'm1.x => spring.x1' must look like 'comp.output -> comp.input'
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu}
  spring: {python: 'cosim.blocks:Spring'}
connections:
  - m1.x => spring.x1
