# expect: recording 1000 signal(s) at 100,000,001 communication points needs 745.8 GiB
name: s
scenario: scenario_wide.yaml
grid: {time.stop: [1.0, 100000.0], time.step: [0.001]}
