# expect: in variant 'stiff'
# expect: unknown key 'stiffness'
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu}
variants:
  stiff: {components: {m1: {stiffness: 5}}}
