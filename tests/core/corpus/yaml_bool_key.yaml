# expect: (top level): unknown key 'on'
# expect: yaml_bool_key.yaml:7
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu}
on: true
