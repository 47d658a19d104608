# expect: is a folder, not a YAML file
name: s
scenario: .
grid: {time.step: [0.01]}
