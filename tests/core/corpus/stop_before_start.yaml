# expect: stop (0.5) must be after start (1.0)
name: c
time: {start: 1.0, stop: 0.5, step: 0.01}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu}
