version: 1
name: saccade_fig6_7
description: >
  Figs 6-7 of the thesis: a saccade-like point-to-point move with vibration-suppression
  commands against the unshaped step, seen by a 30 fps camera (frame k exposes from
  (k-1)/30 s for 10 ms, the command starts with frame 1). A frame counts as free of motion
  blur when the camera turns by at most 0.05 deg during its exposure; "first still frame"
  is the first frame from which every later frame is still. The thesis reports the 4th
  frame for its vibration-suppression input and the 6th for the step.
plant:
  preset: thesis
task:
  kind: saccade
  start_level: 0
  target_level: [4, 8]
  frames: {rate_hz: 30, exposure_s: 0.01, count: 10}
methods:
  - step
  - {name: msdsvs, label: MSDSVS bounded, objective: min_switches, levels: bounded}
  - {name: msdsvs, label: min_time actuator, objective: min_time, levels: actuator}
metrics:
  band: 0.02
  still_threshold_deg: 0.05
  horizon_s: 0.35
