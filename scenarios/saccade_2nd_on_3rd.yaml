version: 1
name: saccade_2nd_on_3rd
description: >
  Model mismatch: MSDSVS commands designed on the thesis's second-order model (14.4 Hz,
  zeta 0.19, section 3.1) evaluated on the third-order model identified later
  (section 6.3.1: 11.4 Hz, zeta 0.19, tau 5 ms). The residual vibration and the
  +-10 % robustness column are measured on the third-order plant.
plant:
  preset: thesis
evaluation_plant:
  preset: thesis_third_order
task:
  kind: saccade
  start_level: 0
  target_level: [4, 8, 12]
methods:
  - step
  - {name: msdsvs, label: min_switches bounded, objective: min_switches, levels: bounded}
  - {name: msdsvs, label: robust bounded, objective: min_switches, levels: bounded, robust: zvd}
  - {name: msdsvs, label: min_time actuator, objective: min_time, levels: actuator}
  - {name: settle_optimal, label: settle-optimal min_switches, objective: min_switches, levels: bounded}
  - {name: settle_optimal, label: settle-optimal min_time, objective: min_time, levels: actuator}
metrics:
  band: 0.02
