# expect: parameter 'k' of Gain is a number (default 1.0), got 'two' (a string)
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  g: {python: 'cosim.blocks:Gain', parameters: {k: two}}
