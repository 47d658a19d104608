# expect: recording 1000 signal(s) at 100,000,001 communication points needs 745.8 GiB
# expect: record fewer signals with 'record: [...]', use a larger 'step'
name: c
time: {start: 0.0, stop: 100000.0, step: 0.001}
components:
  w: {python: 'blocks.py:Wide'}
