# expect: cannot import module 'nosuchpackage.blocks'
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  g: {python: 'nosuchpackage.blocks:Gain'}
