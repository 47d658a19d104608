# expect: is not an FMU file (a folder)
# expect: components.m1
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  m1: {fmu: fmus}
