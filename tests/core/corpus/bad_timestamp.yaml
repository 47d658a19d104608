# expect: bad_timestamp.yaml:3: cannot read the timestamp '2001-13-45'
name: c
time: {start: 0.0, stop: 2001-13-45, step: 0.01}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu}
