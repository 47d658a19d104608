# cosim sweep examples/sweeps/door_realistic.yaml --workers 2        (or --scheduler tcp://HOST:8786)
# Monte Carlo of the realistic door opening (scenarios/paper_realistic.yaml, issue #14): per-body
# model errors (a new draw of mass, centre-of-mass and inertia errors per sample through
# model_seed), the uniform model error, an unknown payload, hinge and handle position errors,
# force-sensor noise, the door closer and the joint friction. Sample i has the same plant and
# model for both controllers (paired comparison). For a quick look: --out /tmp/door and samples: 4.
name: door_realistic
description: model-based vs robust adaptive door opening under per-link model errors, payload, geometry errors, sensor noise
scenario: ../../scenarios/paper_realistic.yaml
variants: [model_based, robust_adaptive]
monte_carlo:
  samples: 100
  seed: 2026
  parameters:
    components.controller.parameters.model_seed: {uniform: [0, 1000000]}
    components.controller.parameters.model_error: {uniform: [-0.1, 0.1]}
    components.controller.parameters.link_mass_spread: {uniform: [0.0, 0.15]}
    components.controller.parameters.link_com_spread: {uniform: [0.0, 0.015]}
    components.controller.parameters.link_inertia_spread: {uniform: [0.0, 0.3]}
    components.controller.parameters.hinge_error_x: {uniform: [-0.008, 0.008]}
    components.controller.parameters.hinge_error_y: {uniform: [-0.008, 0.008]}
    components.controller.parameters.handle_error_z: {uniform: [-0.005, 0.005]}
    components.plant.parameters.payload_mass: {uniform: [0.0, 0.6]}
    components.plant.parameters.force_sensor_noise: {uniform: [0.1, 0.6]}
    components.plant.parameters.door_closer_preload: {uniform: [8.0, 15.0]}
    components.plant.parameters.friction_coulomb: {uniform: [0.25, 0.75]}
report:
  rank_by: handle_err_rms_deg
  worst: 10
  run_reports: 3
