# expect: variants: Input should be a valid dictionary
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu}
variants: [a, b]
