# expect: duplicate_component.yaml:6: duplicate key 'g' (first at line 5)
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  g: {python: 'cosim.blocks:Gain'}
  g: {python: 'cosim.blocks:Constant'}
  m1: {fmu: fmus/MassSpringDamper.fmu}
connections:
  - m1.x -> g.u
