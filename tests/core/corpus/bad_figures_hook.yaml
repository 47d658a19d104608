# expect: bad_figures_hook.yaml:7: report.figures: 'paper figures' must look like 'package.module:function'
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu}
report:
  figures: paper figures
