# expect: record.0: Input should be a valid string
# expect: YAML reads unquoted yes/no/on/off/true/false as booleans
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu}
record: [off]
