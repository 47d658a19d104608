# a valid scenario the sweep corpus points at (not a case)
name: sweep-base
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  src: {python: 'cosim.blocks:Constant', parameters: {value: 1.0}}
  g: {python: 'cosim.blocks:Gain', parameters: {k: 2.0}}
connections:
  - src.y -> g.u
variants:
  low: {components: {g: {parameters: {k: 1.0}}}}
  high: {components: {g: {parameters: {k: 4.0}}}}
