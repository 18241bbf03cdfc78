version: 1
name: saccade_robust
description: >
  Robustness (section 3.3, Fig 12) for the move 0 -> 4 on the thesis plant: the MSDSVS
  command, its ZVD-like robust variant (zero residual and zero derivative of the residual
  with respect to the natural frequency, which also flattens it in the damping ratio), the
  unity-magnitude UM-ZV shaper (+4 -4 +4) and the continuous ZV / ZVD shapers, which need
  non-integer amplitudes and are shown for reference only. The last column is the largest
  residual vibration over a +-10 % natural-frequency error, in percent of the move (the
  envelope after the last switch divided by the 4 levels moved; an unshaped step's own
  residual is 1/sqrt(1 - zeta^2) = 1.019 of the move).
plant:
  preset: thesis
task:
  kind: saccade
  start_level: 0
  target_level: [4]
methods:
  - step
  - {name: msdsvs, label: MSDSVS, objective: min_switches, levels: bounded}
  - {name: msdsvs, label: MSDSVS robust (ZVD-like), objective: min_switches, levels: bounded, robust: zvd}
  - um_zv
  - zv
  - zvd
  - {name: band_robust, label: "band-robust <=5 %, <=20 switches", limit_pct: 5, max_switches: 20}
metrics:
  band: 0.02
  include: [n_switches, last_switch_ms, settling_time_ms, peak_velocity_deg_s, residual_vibration,
            robust_residual_pct]
