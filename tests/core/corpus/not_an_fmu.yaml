# expect: is not an FMU (not a zip archive)
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  m1: {fmu: not_an_fmu.yaml}
