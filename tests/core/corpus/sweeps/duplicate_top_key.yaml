# expect: duplicate key 'grid' (first at line 4)
name: s
scenario: scenario_base.yaml
grid: {time.step: [0.01]}
grid: {time.step: [0.02]}
