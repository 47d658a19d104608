# expect: scenario name '..' must be 1-100 letters
name: ..
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu}
