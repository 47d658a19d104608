# expect: key '3' has the tag 'int'; keys are names
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  !!int 3: {fmu: fmus/MassSpringDamper.fmu}
