# expect: give exactly one of 'fmu: path/to/file.fmu' or 'python: module:Class'
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu, python: 'cosim.blocks:Gain'}
