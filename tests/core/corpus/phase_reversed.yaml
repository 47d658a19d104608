# expect: phase 'pull': stop (0.2) must be after start (0.8)
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu}
phases:
  - {name: pull, start: 0.8, stop: 0.2}
