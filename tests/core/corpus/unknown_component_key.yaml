# expect: components.m1: unknown key 'fmuu'
# expect: unknown_component_key.yaml:7
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  m1:
    fmuu: fmus/MassSpringDamper.fmu
