# expect: missing required key 'time'
name: c
components:
  m1: {fmu: fmus/MassSpringDamper.fmu}
