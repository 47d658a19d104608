# expect: a scenario must be a YAML mapping
- name: c
- time: {start: 0.0, stop: 1.0, step: 0.01}
