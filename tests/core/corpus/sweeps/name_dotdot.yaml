# expect: sweep name '..' must be 1-100 letters
name: ..
scenario: scenario_base.yaml
grid: {time.step: [0.01]}
