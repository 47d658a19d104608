# expect: the value must be a number, got 'low' (a string)
name: s
scenario: scenario_base.yaml
monte_carlo:
  samples: 2
  parameters:
    components.g.parameters.k: {uniform: [low, high]}
