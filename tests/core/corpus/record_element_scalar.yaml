# expect: record pattern 'm1.x[1]' matches no signal
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu}
record: ['m1.x[1]']
