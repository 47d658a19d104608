# expect: undefined_alias.yaml:5: alias *params names no anchor
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu, parameters: *params}
