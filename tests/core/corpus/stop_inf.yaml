# expect: time.stop: the value must be a finite number, got inf
name: c
time: {start: 0.0, stop: .inf, step: 0.01}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu}
