# expect: components.m1.parameters: parameter 'k': expected a number, got 'stiff' (a string)
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu, parameters: {k: stiff}}
