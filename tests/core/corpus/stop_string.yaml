# expect: time.stop: the value must be a number, got '10' (a string)
name: c
time: {start: 0.0, stop: "10", step: 0.01}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu}
