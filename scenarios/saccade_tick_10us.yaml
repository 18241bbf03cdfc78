version: 1
name: saccade_tick_10us
description: >
  Tick-aware commands for a controller with a 10 us tick, every move 0 -> N, N = 1..16, at
  the default residual tolerance of 1e-6 level: the continuous MSDSVS design rounded to the
  tick (what a naive export does) against the designs made on the tick grid (the continuous
  optimum on integer ticks with two unit trim switches solved exactly and rounded; best
  found). The residual column is exact on the design model.
plant:
  preset: thesis
task:
  kind: saccade
  start_level: 0
  target_level: {from: 1, to: 16}
methods:
  - {name: msdsvs, label: min_switches rounded to 10 us, objective: min_switches, tick_s: 1.0e-5, tick_rounding: naive}
  - {name: msdsvs, label: min_switches tick-aware 10 us, objective: min_switches, tick_s: 1.0e-5}
  - {name: msdsvs, label: min_time actuator tick-aware 10 us, objective: min_time, levels: actuator, tick_s: 1.0e-5}
metrics:
  band: 0.02
  include: [n_switches, last_switch_ms, settling_time_ms, residual_vibration]
