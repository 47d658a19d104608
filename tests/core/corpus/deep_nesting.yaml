# expect: deep_nesting.yaml:4: the document is nested deeper than 50 levels
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
description: [[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]
components:
  m1: {fmu: fmus/MassSpringDamper.fmu}
