# expect: ... and
# expect: more problems
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  m1: {fmu: fmus/MassSpringDamper.fmu, every: 0}
  m2: {fmu: fmus/MassSpringDamper.fmu, every: 0}
  m3: {fmu: fmus/MassSpringDamper.fmu, every: 0}
  m4: {fmu: fmus/MassSpringDamper.fmu, every: 0}
  m5: {fmu: fmus/MassSpringDamper.fmu, every: 0}
  m6: {fmu: fmus/MassSpringDamper.fmu, every: 0}
  m7: {fmu: fmus/MassSpringDamper.fmu, every: 0}
  m8: {fmu: fmus/MassSpringDamper.fmu, every: 0}
  m9: {fmu: fmus/MassSpringDamper.fmu, every: 0}
  m10: {fmu: fmus/MassSpringDamper.fmu, every: 0}
  m11: {fmu: fmus/MassSpringDamper.fmu, every: 0}
  m12: {fmu: fmus/MassSpringDamper.fmu, every: 0}
  m13: {fmu: fmus/MassSpringDamper.fmu, every: 0}
  m14: {fmu: fmus/MassSpringDamper.fmu, every: 0}
  m15: {fmu: fmus/MassSpringDamper.fmu, every: 0}
  m16: {fmu: fmus/MassSpringDamper.fmu, every: 0}
  m17: {fmu: fmus/MassSpringDamper.fmu, every: 0}
  m18: {fmu: fmus/MassSpringDamper.fmu, every: 0}
  m19: {fmu: fmus/MassSpringDamper.fmu, every: 0}
  m20: {fmu: fmus/MassSpringDamper.fmu, every: 0}
  m21: {fmu: fmus/MassSpringDamper.fmu, every: 0}
  m22: {fmu: fmus/MassSpringDamper.fmu, every: 0}
  m23: {fmu: fmus/MassSpringDamper.fmu, every: 0}
  m24: {fmu: fmus/MassSpringDamper.fmu, every: 0}
  m25: {fmu: fmus/MassSpringDamper.fmu, every: 0}
  m26: {fmu: fmus/MassSpringDamper.fmu, every: 0}
  m27: {fmu: fmus/MassSpringDamper.fmu, every: 0}
  m28: {fmu: fmus/MassSpringDamper.fmu, every: 0}
  m29: {fmu: fmus/MassSpringDamper.fmu, every: 0}
  m30: {fmu: fmus/MassSpringDamper.fmu, every: 0}
  m31: {fmu: fmus/MassSpringDamper.fmu, every: 0}
  m32: {fmu: fmus/MassSpringDamper.fmu, every: 0}
  m33: {fmu: fmus/MassSpringDamper.fmu, every: 0}
  m34: {fmu: fmus/MassSpringDamper.fmu, every: 0}
  m35: {fmu: fmus/MassSpringDamper.fmu, every: 0}
  m36: {fmu: fmus/MassSpringDamper.fmu, every: 0}
  m37: {fmu: fmus/MassSpringDamper.fmu, every: 0}
  m38: {fmu: fmus/MassSpringDamper.fmu, every: 0}
  m39: {fmu: fmus/MassSpringDamper.fmu, every: 0}
  m40: {fmu: fmus/MassSpringDamper.fmu, every: 0}
