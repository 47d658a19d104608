# expect: the run would have 1e+12 communication steps
# expect: use a larger step or a shorter run
name: c
time: {start: 0.0, stop: 1000000000.0, step: 0.001}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu}
