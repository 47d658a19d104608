# expect: an alias (*nm) cannot be a key
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
description: &nm m1
components:
  *nm : {fmu: fmus/MassSpringDamper.fmu}
