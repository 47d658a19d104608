# expect: duplicate_variant.yaml:8: duplicate key 'soft' (first at line 7)
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu}
variants:
  soft: {components: {m1: {parameters: {k: 0.5}}}}
  soft: {components: {m1: {parameters: {k: 0.1}}}}
