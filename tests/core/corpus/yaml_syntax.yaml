# expect: YAML syntax error: expected ',' or '}', but got ':' (while parsing a flow mapping started at line 6)
# expect: yaml_syntax.yaml:7
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu
connections: []
