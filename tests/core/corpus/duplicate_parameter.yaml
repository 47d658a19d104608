# expect: duplicate key 'k' (first at line 9)
# expect: duplicate_parameter.yaml:10
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  m1:
    fmu: fmus/MassSpringDamper.fmu
    parameters:
      k: 1.0
      k: 2.0
