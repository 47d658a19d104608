# expect: m1.k is a parameter, not a port; set it under components.m1.parameters (or change it with an event)
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu}
  g: {python: 'cosim.blocks:Constant'}
connections:
  - g.y -> m1.k
