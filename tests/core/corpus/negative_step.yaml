# expect: step must be a positive number
# expect: negative_step.yaml:4
name: c
time: {start: 0.0, stop: 1.0, step: -0.01}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu}
