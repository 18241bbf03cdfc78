version: 1
name: step_fig9
description: >
  The thesis's step-input experiment (Fig 9, Fig 7b): an unshaped step on the identified
  second-order plant (14.4 Hz, zeta 0.19). Its 2 % settling time is the analytic
  benchmark every vibration-suppressing command is compared with (about 220 ms).
plant:
  preset: thesis
task:
  kind: saccade
  start_level: 0
  target_level: [1, 4, 8]
  frames: {rate_hz: 30, exposure_s: 0.01, count: 10}
methods:
  - step
metrics:
  band: 0.02
