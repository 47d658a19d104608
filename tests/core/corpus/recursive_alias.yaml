# expect: alias *loop refers to a node that contains it
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu}
record: &loop [m1.x, *loop]
