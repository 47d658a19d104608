# expect: vec.y has elements 1..3; [4] is out of range
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  vec: {python: 'blocks.py:Vector3'}
  spring: {python: 'cosim.blocks:Spring'}
connections:
  - vec.y[4] -> spring.x1
