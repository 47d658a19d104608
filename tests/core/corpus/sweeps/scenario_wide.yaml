# a valid scenario recording 1000 signals (not a case)
name: sweep-wide
time: {start: 0.0, stop: 1.0, step: 0.01}
components:
  w: {python: '../blocks.py:Wide'}
