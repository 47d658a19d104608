# expect: event target 'm1.k' (Real): expected one value, got [1.0, 2.0] (a list)
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu}
events:
  - {at: 0.5, set: {m1.k: [1.0, 2.0]}}
