# expect: parameter 'm': expected one value, got [1, 2] (a list)
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu, parameters: {m: [1, 2]}}
