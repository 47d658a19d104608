# expect: report.plots.0.error: Input should be a valid boolean
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu}
report:
  plots:
    - {title: X, signals: [m1.x], error: "nope"}
