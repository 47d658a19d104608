# expect: event target 'm1.kk': m1 has no tunable parameter or unconnected input 'kk'; did you mean 'k'?
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu}
events:
  - {at: 0.5, set: {m1.kk: 2.0}}
