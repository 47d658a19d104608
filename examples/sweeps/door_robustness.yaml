# cosim sweep examples/sweeps/door_robustness.yaml --workers 2        (or --scheduler tcp://HOST:8786)
# Robustness of the paper's numerical example (section 4.1): model-based vs robust adaptive control
# over 200 paired Monte Carlo samples of model error (+-10 %), joint friction, disturbance amplitude
# and door mass. Sample i has the same plant and model error for both controllers, so the report's
# "robust_adaptive has the lower constraint force error in N % of 200 samples" compares like with like.
# Needs the door FMUs: cosim build-fmus. For a quick look: --out /tmp/door and samples: 4.
name: door_robustness
description: model-based vs robust adaptive door opening under model error, friction, disturbance, door mass
scenario: ../../scenarios/paper_numerical.yaml
variants: [model_based, robust_adaptive]
monte_carlo:
  samples: 200
  seed: 2024
  parameters:
    components.controller.parameters.model_error: {uniform: [-0.1, 0.1]}
    components.plant.parameters.friction_coulomb: {uniform: [0.25, 0.75]}
    components.plant.parameters.friction_viscous: {scale_uniform: [-0.2, 0.2]}
    components.plant.parameters.disturbance_amplitude: {uniform: [0.5, 1.5]}
    components.plant.parameters.door_mass: {uniform: [20.0, 30.0]}
report:
  rank_by: force_rms_N
  worst: 10
  run_reports: 3
