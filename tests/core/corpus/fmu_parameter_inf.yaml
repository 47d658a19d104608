# expect: parameter 'v0': expected a finite number, got inf
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu, parameters: {v0: .inf}}
