# expect: Gain has no parameter 'gain'
# expect: valid: k
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  g: {python: 'cosim.blocks:Gain', parameters: {gain: 2.0}}
