# expect: phases.0.start: the value must be a number, got False (a boolean)
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu}
phases:
  - {name: pull, start: no, stop: 0.2}
