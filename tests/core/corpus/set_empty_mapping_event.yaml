# expect: an event must set at least one value
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu}
events:
  - {at: 0.5, set: {}}
