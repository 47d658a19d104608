# expect: event target 'm1.k' (Real): expected a number, got 'stiff' (a string)
# expect: event_value_string.yaml:8
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu}
events:
  - {at: 0.5, set: {m1.k: stiff}}
