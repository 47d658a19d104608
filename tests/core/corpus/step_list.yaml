# expect: time.step: the value must be a number, got [0.01] (a list)
name: c
time: {start: 0.0, stop: 1.0, step: [0.01]}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu}
