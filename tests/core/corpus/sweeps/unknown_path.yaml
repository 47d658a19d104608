# expect: 'components.gg.parameters.k' is not in the scenario (low): no key 'gg' under components
name: s
scenario: scenario_base.yaml
grid: {components.gg.parameters.k: [1, 2]}
