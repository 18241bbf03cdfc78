version: 1
name: saccade_third_order
description: >
  Saccades on the third-order model of section 6.3.1 (eq 40-41: 11.4 Hz, zeta 0.19,
  tau 5 ms). The oscillatory condition (eqs 62-63) uses this model's natural frequency and
  damping, so the residual vibration is zero on it; the lag mode only adds a non-oscillatory
  creep of time constant tau, which the settling time includes. Compare with
  saccade_2nd_on_3rd, where commands designed on the 14.4 Hz second-order model are
  evaluated on this plant.
plant:
  preset: thesis_third_order
task:
  kind: saccade
  start_level: 0
  target_level: [4, 8, 12]
methods:
  - step
  - {name: msdsvs, label: min_switches bounded, objective: min_switches, levels: bounded}
  - {name: msdsvs, label: min_time actuator, objective: min_time, levels: actuator}
  - {name: settle_optimal, label: settle-optimal min_switches, objective: min_switches, levels: bounded}
  - {name: settle_optimal, label: settle-optimal min_time, objective: min_time, levels: actuator}
metrics:
  band: 0.02
