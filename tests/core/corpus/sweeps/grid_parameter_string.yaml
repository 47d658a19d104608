# expect: parameter 'k' of Gain is a number (default 1.0), got 'big' (a string)
name: s
scenario: scenario_base.yaml
grid: {components.g.parameters.k: [big, 1.0]}   # a bad later value is a failed row
