version: 1
name: table13_test4
description: >
  Thesis Table 13, test #4 (Fig 82): tracking |sin| over one full period (0 -> 1 -> 0 -> 1 -> 0 level) over 350 ms with 20 pulses,
  within one level increment. Designed on the second-order part of the 3rd-order
  chapter VI model with the eq 42 lag compensation and evaluated on the 3rd-order plant
  (11.4 Hz, zeta 0.19, tau 5 ms). RMS position error over the tracking time, against
  open-loop PWM with the same pulses and PWM-quantized LQR at 1 kHz. The thesis measured
  0.0368 / 0.1862 deg on hardware. "switches in window" counts the tracking part (the
  proposed command adds its vibration-suppression tail after the window).
plant:
  preset: thesis_third_order
task:
  kind: pursuit
  duration_s: 0.35
  start_level: 0
  target_level: 1
  profile: {shape: abs_sine, amplitude: 1, units: levels}
  pulses: 20
methods:
  - {name: pursuit, label: Algorithm 1}
  - {name: pursuit, label: Algorithm 1 + joint rms timings, objective: rms}
  - {name: pwm_open_loop, label: open-loop PWM}
  - {name: pwm_lqr, label: PWM-LQR 1 kHz}
  - {name: mpc, label: MPC 1 kHz nearest}
  - {name: mpc, label: MPC 1 kHz sigma-delta, quantizer: sigma_delta}
metrics:
  include: [rms_error_deg, rms_over_limit, max_error_deg, n_switches, window_switches, max_unit_rate_hz, max_unit_rate_fifo_hz,
            solve_ms_per_sample, residual_vibration]
