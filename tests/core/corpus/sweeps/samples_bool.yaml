# expect: monte_carlo.samples: Input should be a valid integer
name: s
scenario: scenario_base.yaml
monte_carlo:
  samples: true
  parameters:
    components.g.parameters.k: {uniform: [1, 2]}
