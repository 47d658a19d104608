# A Python-only scenario (no FMU, no compiler) for the sweep examples: a mass with friction and a
# disturbance follows a minimum-jerk reference; two controllers are compared.
name: tracking
description: mass-spring with friction following a minimum-jerk move; model-based vs robust control
time: {start: 0.0, stop: 3.0, step: 0.002}
algorithm: gauss-seidel
components:
  ref:
    python: cosim.sweep.demo:Reference
    parameters: {target: 0.5, duration: 1.0, t0: 0.2}
  ctrl:
    python: cosim.sweep.demo:Controller
    parameters: {kp: 40.0, kd: 8.0, ki: 0.0, m_hat: 2.0, c_hat: 1.0, k_hat: 5.0}
  plant:
    python: cosim.sweep.demo:Plant
    parameters: {m: 2.0, c: 1.0, k: 5.0, mu: 0.05, disturbance: 0.5}
connections:
  - ref.r -> ctrl.r
  - ref.rd -> ctrl.rd
  - ref.rdd -> ctrl.rdd
  - plant.x -> ctrl.x
  - plant.v -> ctrl.v
  - ctrl.F -> plant.F
metrics: cosim.sweep.demo:tracking_metrics
variants:
  model_based: {}
  robust_adaptive:
    components:
      ctrl:
        parameters: {kp: 160.0, kd: 25.0, ki: 120.0}
