# expect: event target 'm1.x0' is a fixed parameter; only tunable parameters can change during a run
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu}
events:
  - {at: 0.5, set: {m1.x0: 2.0}}
