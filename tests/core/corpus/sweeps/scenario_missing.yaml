# expect: nope.yaml: file not found
name: s
scenario: nope.yaml
grid: {time.step: [0.01]}
