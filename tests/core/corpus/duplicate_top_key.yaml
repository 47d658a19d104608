# expect: duplicate_top_key.yaml:6: duplicate key 'time' (first at line 3)
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu}
time: {start: 0.0, stop: 2.0, step: 0.01}
