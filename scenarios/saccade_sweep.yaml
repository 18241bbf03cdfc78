version: 1
name: saccade_sweep
description: >
  Every move 0 -> N, N = 1..16, on the thesis plant (14.4 Hz, zeta 0.19; 16.1 Hz for moves of
  13 levels or more, the amplitude rule of section 3.2.2). MSDSVS with both objectives
  (fewest unit toggles, then earliest last switch; or earliest last switch) and both
  constraint modes: levels bounded by the start and target (eq 47) or the full actuator
  range 0..16; the time-optimal command with the antagonistic pair (-16..16) and the
  unshaped step for comparison. Residual vibration is computed exactly on the design model.
plant:
  preset: thesis
task:
  kind: saccade
  start_level: 0
  target_level: {from: 1, to: 16}
methods:
  - step
  - {name: msdsvs, label: min_switches bounded, objective: min_switches, levels: bounded}
  - {name: msdsvs, label: min_switches actuator, objective: min_switches, levels: actuator}
  - {name: msdsvs, label: min_time bounded, objective: min_time, levels: bounded}
  - {name: msdsvs, label: min_time actuator, objective: min_time, levels: actuator}
  - {name: msdsvs, label: min_time pair, objective: min_time, levels: pair}
metrics:
  band: 0.02
