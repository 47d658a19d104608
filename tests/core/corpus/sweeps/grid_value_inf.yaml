# expect: time.stop: the value must be a finite number, got inf
name: s
scenario: scenario_base.yaml
grid: {time.stop: [1.0, .inf]}
