# expect: the value must be a finite number, got inf
name: s
scenario: scenario_base.yaml
monte_carlo:
  samples: 2
  parameters:
    components.g.parameters.k: {uniform: [0, .inf]}
