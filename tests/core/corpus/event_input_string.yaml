# expect: event target 'm1.F' (Real): expected a number, got 'push' (a string)
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu}
events:
  - {at: 0.5, set: {m1.F: push}}
