# expect: duplicate key 'off' (first at line 7)
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu}
variants:
  off: {}
  "off": {}
