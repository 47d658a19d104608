# expect: metrics: cannot import module 'cosim.nosuch'
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu}
metrics: cosim.nosuch:compute
