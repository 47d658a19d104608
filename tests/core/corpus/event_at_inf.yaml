# expect: events.0.at: the value must be a finite number, got inf
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu}
events:
  - {at: .inf, set: {m1.k: 2.0}}
