version: 1
name: tracking_8deg_s
description: >
  Thesis §6.5, tracking test #1 (Table 16, Figs 87a, 88): the camera matches an object
  moving at 8 deg/s during a 35 ms exposure, then settles on the next level with the
  vibration-suppression tail. The desired motion is the object's constant velocity over
  one level (0.6407 deg / 8 deg/s = 80 ms; 7 pulses, 87.5 Hz: with 8-16 pulses and the
  eq 42 lag term a primitive is out of reach, eq 61); tracking runs in the
  exposure only. RMS and max error are over the exposure window; settling into 2 % of
  the level from t = 0. Evaluated on the 3rd-order chapter VI model.
plant:
  preset: thesis_third_order
task:
  kind: pursuit
  duration_s: 0.08
  start_level: 0
  target_level: 1
  profile: {shape: constant_velocity, velocity: 8.0, units: degrees}
  exposure: {start: 0.0, end: 0.035}
  pulses: 7
methods:
  - {name: pursuit, label: proposed (tracking + tail)}
  - {name: pursuit, label: proposed rms timings, objective: rms}
  - {name: pwm_open_loop, label: open-loop PWM}
  - {name: pwm_lqr, label: PWM-LQR 1 kHz}
metrics:
  include: [rms_error_deg, max_error_deg, n_switches, window_switches, settling_time_ms,
            residual_vibration, last_switch_ms]
