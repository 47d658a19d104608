# expect: event target 'h.k' (Real): expected a number, got 'double' (a string)
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  g: {python: 'cosim.blocks:Constant'}
  h: {python: 'cosim.blocks:Gain'}
connections:
  - g.y -> h.u
events:
  - {at: 0.5, set: {h.k: double}}
