# expect: variant name '..' must be 1-100 letters, digits
# expect: it becomes a folder name
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu}
variants:
  "..": {components: {m1: {parameters: {k: 2.0}}}}
