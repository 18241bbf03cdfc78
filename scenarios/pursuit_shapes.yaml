version: 1
name: pursuit_shapes
description: >
  The desired-motion shapes beyond the thesis's (issue 9 item 19), tracked over one level
  by Algorithm 1 with its vibration-suppression tail, beside open-loop PWM: the rest-to-rest
  smoothstep and minimum-jerk polynomials, the trapezoidal-velocity (1/3 rule) and
  jerk-limited S-curve motions, and a formula given in the file (parsed, never eval'd).
  RMS and max error over the exposure window; 3rd-order chapter VI model.
plant:
  preset: thesis_third_order
task:
  kind: pursuit
  duration_s: 0.3
  start_level: 0
  target_level: 1
  pulses: 18
  exposure: {start: 0.0, end: 0.3}
  profile: {shape: smoothstep}
  cases:
    - {label: smoothstep}
    - {label: minimum_jerk, profile: {shape: minimum_jerk}}
    - {label: trapezoid, profile: {shape: trapezoid, accel_fraction: 0.3333}}
    - {label: s_curve, profile: {shape: s_curve, accel_fraction: 0.3, jerk_fraction: 0.25}}
    - label: expression
      profile: {shape: expression, units: levels, expression: "t/0.3 - sin(2*pi*t/0.3)/(2*pi)"}
methods:
  - {name: pursuit, label: Algorithm 1}
  - {name: pwm_open_loop, label: open-loop PWM}
metrics:
  sample_period_s: 0.0001
  include: [rms_error_deg, max_error_deg, n_switches, window_switches, settling_time_ms,
            residual_vibration]
