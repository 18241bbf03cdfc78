version: 1
name: fig73_slow_ramp
description: >
  Thesis Figs 72, 73 and 77: a ramp from level 0 to level 1 at a tenth of the step
  response's peak velocity x_p / t_p (Fig 72; on the identified 2nd-order plant, 14.4 Hz,
  zeta 0.19: x_p = 0.9895 deg at t_p = 35.36 ms, 27.98 deg/s, so the ramp takes
  0.6407 / 2.798 = 229 ms). PWM-quantized LQR feedback at 1 kHz (Fig 73) tracks it with
  high-frequency switching of the units; the proposed pulse primitives (Fig 77, 12
  pulses: 52 Hz) need an order of magnitude fewer switches. Compare "switches" and
  "max unit rate".
plant:
  preset: thesis
task:
  kind: pursuit
  duration_s: 0.229
  start_level: 0
  target_level: 1
  profile: {shape: ramp, amplitude: 1, units: levels}
  pulses: 12
methods:
  - {name: pursuit, label: proposed (Algorithm 1 + tail)}
  - {name: pursuit, label: proposed rms timings, objective: rms}
  - {name: pwm_lqr, label: PWM-LQR 1 kHz}
  - {name: mpc, label: MPC 1 kHz nearest}
  - {name: mpc, label: MPC 1 kHz sigma-delta, quantizer: sigma_delta}
metrics:
  include: [rms_error_deg, rms_over_limit, max_error_deg, n_switches, window_switches, max_unit_rate_hz, max_unit_rate_fifo_hz,
            solve_ms_per_sample, settling_time_ms, residual_vibration]
