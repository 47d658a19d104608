# expect: algebraic loop
# expect: g1.y -> g2.u -> g2.y -> g1.u
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  g1: {python: 'cosim.blocks:Gain'}
  g2: {python: 'cosim.blocks:Gain'}
connections:
  - g1.y -> g2.u
  - g2.y -> g1.u
