# expect: in variant 'fine'
# expect: time.step: the value must be a number, got 'small' (a string)
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu}
variants:
  fine: {time: {step: small}}
