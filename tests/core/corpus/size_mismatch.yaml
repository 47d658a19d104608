# expect: size mismatch: vec.y has 3 element(s) but spring.x1 has 1
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  vec: {python: 'blocks.py:Vector3'}
  spring: {python: 'cosim.blocks:Spring'}
connections:
  - vec.y -> spring.x1
