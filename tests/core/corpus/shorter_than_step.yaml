# expect: stop - start (0.001) is shorter than one step of 0.01
name: c
time: {start: 0.0, stop: 0.001, step: 0.01}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu}
