# expect: step 1e-08 is too small for times around 1e+09
name: c
time: {start: 1000000000.0, stop: 1000000000.001, step: 0.00000001}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu}
