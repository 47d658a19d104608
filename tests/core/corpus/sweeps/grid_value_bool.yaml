# expect: time.step: the value must be a number, got True (a boolean)
name: s
scenario: scenario_base.yaml
grid: {time.step: [0.01, true]}
