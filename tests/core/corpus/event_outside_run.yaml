# expect: event at t=5.0 lies outside the run [0.0, 1.0]
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu}
events:
  - {at: 5.0, set: {m1.k: 2.0}}
