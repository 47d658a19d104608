# expect: monte_carlo.seed: Input should be greater than or equal to 0
name: s
scenario: scenario_base.yaml
monte_carlo:
  samples: 2
  seed: -1
  parameters:
    components.g.parameters.k: {uniform: [1, 2]}
