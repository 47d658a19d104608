# cosim sweep examples/sweeps/tracking_gains.yaml
# A grid over controller gains and the communication step, times a few Monte Carlo samples.
name: tracking_gains
scenario: tracking.yaml
variants: [model_based]
grid:
  components.ctrl.parameters.kp: [20, 40, 80]
  components.ctrl.parameters.kd: [4, 8]
  time.step: [0.001, 0.002]
monte_carlo:
  samples: 5
  seed: 1
  parameters:
    components.plant.parameters.mu: {normal: [0.05, 0.01]}
