version: 1
name: table14_tests5_10
description: >
  Thesis Tables 14-15, tests #5-#10 (Fig 85): tracking during the image-acquisition
  window, then the vibration-suppression tail (eqs 62-71), versus the tracking-only
  controller (Algorithm 1 over the whole desired-motion time, no switch after it).
  Desired-motion / acquisition times 300/100, 300/210, 310/180, 310/240, 510/90,
  510/390 ms; pulses from the control frequencies of Table 14 (60 Hz x 300 ms = 18,
  97 Hz x 310 ms = 30, 59 Hz x 510 ms = 30). The thesis does not state the three
  velocity profiles (only Fig 85 shows them); here: a ramp (tests 5-6), a piecewise-linear
  curve through 11 samples of the cosine S-curve (1 - cos(pi t/T))/2 at t = 0, T/10, ..., T
  (7-8) and a slow-then-fast two-segment polyline (9-10), each from level 0 to level 1.
  The thesis's Table 15 (hardware): settling improved by 209, 43, 393, 97, 208, 239 ms and
  switches reduced by 23, 8, 16, 8, 28, 5 in tests 5-10. Designed on the second-order part of the 3rd-order chapter VI model (eq 42
  lag compensation) and evaluated on the 3rd-order plant; settling into a 2 % band of
  the one-level move, measured from t = 0.
plant:
  preset: thesis_third_order
task:
  kind: pursuit
  start_level: 0
  target_level: 1
  duration_s: 0.3
  profile: {shape: ramp}
  pulses: 18
  cases:
    - {label: "test 5", duration_s: 0.3, pulses: 18, exposure: {start: 0.0, end: 0.1}}
    - {label: "test 6", duration_s: 0.3, pulses: 18, exposure: {start: 0.0, end: 0.21}}
    - label: "test 7"
      duration_s: 0.31
      pulses: 30
      exposure: {start: 0.0, end: 0.18}
      profile: &scurve
        shape: samples
        units: levels
        times: [0.0, 0.031, 0.062, 0.093, 0.124, 0.155, 0.186, 0.217, 0.248, 0.279, 0.31]
        values: [0.0, 0.0245, 0.0955, 0.2061, 0.3455, 0.5, 0.6545, 0.7939, 0.9045, 0.9755, 1.0]
    - {label: "test 8", duration_s: 0.31, pulses: 30, exposure: {start: 0.0, end: 0.24},
       profile: *scurve}
    - label: "test 9"
      duration_s: 0.51
      pulses: 30
      exposure: {start: 0.0, end: 0.09}
      profile: &twospeed
        shape: samples
        units: levels
        times: [0.0, 0.255, 0.51]
        values: [0.0, 0.25, 1.0]
    - {label: "test 10", duration_s: 0.51, pulses: 30, exposure: {start: 0.0, end: 0.39},
       profile: *twospeed}
methods:
  - {name: pursuit, label: tracking + tail}
  - {name: pursuit, label: tracking only, tail: false}
metrics:
  band: 0.02
  include: [settling_time_ms, n_switches, window_switches, rms_error_deg, residual_vibration,
            last_switch_ms]
