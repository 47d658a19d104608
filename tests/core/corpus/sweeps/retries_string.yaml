# expect: retries: Input should be a valid integer
name: s
scenario: scenario_base.yaml
retries: "3"
grid: {time.step: [0.01]}
