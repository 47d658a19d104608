# expect: module 'cosim.blocks' has no class 'Gian'; did you mean 'Gain'?
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  g: {python: 'cosim.blocks:Gian'}
