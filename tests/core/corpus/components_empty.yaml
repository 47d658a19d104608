# expect: at least one component is required
name: c
time: {start: 0.0, stop: 1.0, step: 0.01}
components: {}
