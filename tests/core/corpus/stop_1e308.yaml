# expect: communication steps ((stop - start) / step); the limit is 1,000,000,000
name: c
time: {start: 0.0, stop: 1e308, step: 0.01}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu}
