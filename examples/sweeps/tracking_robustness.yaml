# cosim sweep examples/sweeps/tracking_robustness.yaml --workers 2
# Monte Carlo robustness study of the two controllers of tracking.yaml: plant mass, friction and
# disturbance vary, and the controller's model of the mass is off by up to +-10 %.
name: tracking_robustness
description: model-based vs robust controller under model error, friction and disturbance
scenario: tracking.yaml
variants: [model_based, robust_adaptive]
monte_carlo:
  samples: 50
  seed: 7
  parameters:
    components.plant.parameters.m: {uniform: [1.5, 2.5]}
    components.plant.parameters.mu: {uniform: [0.0, 0.1]}
    components.plant.parameters.disturbance: {uniform: [0.0, 1.0]}
    components.ctrl.parameters.m_hat: {scale_uniform: [-0.1, 0.1]}
report:
  worst: 8
  run_reports: 2
