# expect: the run would have 1e+12 communication steps
name: s
scenario: scenario_base.yaml
grid: {time.stop: [1000000000.0], time.step: [0.001]}
