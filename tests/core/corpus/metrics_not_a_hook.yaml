# expect: metrics: ':compute' must look like 'package.module:function'
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu}
metrics: ':compute'
