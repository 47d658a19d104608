# expect: grid 'time.step': value 0.01 (float) is listed twice
name: s
scenario: scenario_base.yaml
grid: {time.step: [0.01, 0.02, 0.01]}
