# expect: grid.time.step: Input should be a valid list
name: s
scenario: scenario_base.yaml
grid: {time.step: 0.01}
