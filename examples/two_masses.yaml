name: two_masses
description: >
  Two mass-spring-damper FMUs (the C test FMU, FMI 2.0 and FMI 3.0) coupled by a Python
  spring-damper. Compare the Jacobi and Gauss-Seidel coupling errors with 'cosim run'.
time: {start: 0.0, stop: 10.0, step: 0.01}
algorithm: jacobi
components:
  m1: {fmu: ../fmus/MassSpringDamper.fmu, parameters: {m: 1.0, k: 1.0, c: 0.1, x0: 1.0}}
  m2: {fmu: ../fmus/MassSpringDamper3.fmu, parameters: {m: 2.0, k: 2.0, c: 0.2, x0: 0.0}}
  spring: {python: cosim.blocks:Spring, parameters: {k: 5.0, c: 0.5}}
connections:
  - m1.x -> spring.x1
  - m1.v -> spring.v1
  - m2.x -> spring.x2
  - m2.v -> spring.v2
  - spring.f1 -> m1.F
  - spring.f2 -> m2.F
record: [m1.x, m1.v, m2.x, m2.v, spring.f1]
events:
  - {at: 5.0, set: {m1.k: 4.0}}
phases:
  - {name: soft, start: 0.0, stop: 5.0}
  - {name: stiff, start: 5.0, stop: 10.0}
report:
  plots:
    - {title: Positions, signals: [m1.x, m2.x], unit: m}
    - {title: Coupling force, signals: [spring.f1], unit: N}
variants:
  jacobi: {}
  gauss_seidel: {algorithm: gauss-seidel}
