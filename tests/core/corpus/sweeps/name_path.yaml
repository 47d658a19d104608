# expect: sweep name '../../etc' must be
name: ../../etc
scenario: scenario_base.yaml
grid: {time.step: [0.01]}
