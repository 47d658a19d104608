# expect: expected a mapping or list of mappings for merging
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  m1: {<<: 5, fmu: fmus/MassSpringDamper.fmu}
