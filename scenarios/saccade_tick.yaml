version: 1
name: saccade_tick
description: >
  Tick-aware commands for a controller with a coarse 1 ms tick: the continuous MSDSVS design
  rounded to the tick (what a naive export does) against the design made on the tick grid
  (small MILPs over every toggle count and last tick of one damped period, scipy/HiGHS with
  deterministic node limits, proven optimal on the grid) with a residual bound of 0.01
  level. The residual column is exact on the design model.
plant:
  preset: thesis
task:
  kind: saccade
  start_level: 0
  target_level: [4, 8]
methods:
  - {name: msdsvs, label: continuous, objective: min_switches}
  - {name: msdsvs, label: rounded to 1 ms, objective: min_switches, tick_s: 0.001, tick_rounding: naive}
  - {name: msdsvs, label: tick-aware 1 ms, objective: min_switches, tick_s: 0.001, tolerance: 0.01}
  - {name: msdsvs, label: min_time rounded to 1 ms, objective: min_time, tick_s: 0.001, tick_rounding: naive}
  - {name: msdsvs, label: min_time tick-aware 1 ms, objective: min_time, tick_s: 0.001, tolerance: 0.01}
metrics:
  band: 0.02
