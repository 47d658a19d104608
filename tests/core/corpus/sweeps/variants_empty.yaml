# expect: variants: List should have at least 1 item
name: s
scenario: scenario_base.yaml
variants: []
grid: {time.step: [0.01]}
