# expect: time.stop: the value must be a number, got True (a boolean)
# expect: stop_true.yaml:4
name: c
time: {start: 0.0, stop: true, step: 0.01}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu}
