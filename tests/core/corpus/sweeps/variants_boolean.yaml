# expect: variants.0: Input should be a valid string
# expect: YAML reads unquoted yes/no/on/off/true/false as booleans
name: s
scenario: scenario_base.yaml
variants: [off]
grid: {time.step: [0.01]}
