# expect: complex_key.yaml:6: a list cannot be a key
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu}
  ? [m2, m3]
  : {fmu: fmus/MassSpringDamper.fmu}
