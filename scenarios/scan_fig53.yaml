version: 1
name: scan_fig53
description: >
  Visual-motor coordination (§5.1, Figs 52-54): the eye scans five equally spaced positions
  (total travel 16 levels), exposing one 33 ms frame at each, with 60 ms allotted to every
  move. Reports the motion left inside each exposure (blur) and the total scan time.
plant:
  preset: thesis
task:
  kind: scan
  levels: [0, 4, 8, 12, 16]
  exposure_s: 0.033
  move_time_s: 0.060
methods:
  - step
  - {name: msdsvs, label: MSDSVS min_switches, objective: min_switches}
  - {name: msdsvs, label: MSDSVS min_time actuator, objective: min_time, levels: actuator}
metrics:
  still_threshold_deg: 0.05
