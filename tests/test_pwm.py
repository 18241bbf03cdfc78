"""PWM baselines: open-loop PWM (Table 13) and PWM-quantized LQR (Fig 73)."""

from __future__ import annotations

import control
import numpy as np
import pytest

import qcontrol as qc
from qcontrol.profiles import Profile

P2 = qc.Plant.thesis()
P3 = qc.Plant.thesis(order=3)


def test_open_loop_widths_are_linear_in_the_targets():
    # ramp of one level over 0.5 s with 10 pulses: duty_j = x(t_on,j+1) = j/10
    tl = qc.pwm_open_loop(P2, "ramp", duration=0.5, pulses=10)
    period = 0.05
    times, deltas = tl.times, tl.deltas
    ons, offs = times[deltas > 0], times[deltas < 0]
    np.testing.assert_allclose(ons, period * np.arange(10), atol=1e-15)  # eq 45 grid
    np.testing.assert_allclose(offs - ons[:9], period * np.arange(1, 10) / 10, atol=1e-15)
    assert tl.final_level == 1  # the 10th pulse is full width and merges with the hold
    assert times[-1] == pytest.approx(0.45)


def test_open_loop_uses_the_same_pulses_as_pursuit_and_ignores_dynamics():
    profile = Profile.named("half_sine", duration=0.407, amplitude=0.8)  # duty stays < 1
    pwm = qc.pwm_open_loop(P3, profile, pulses=20)
    ours = qc.pursuit(P3, profile, pulses=20)
    assert pwm.n_switches == 2 * 19 and pwm.meta["pulses"] == ours.meta["pulses"] == 20
    lagged = qc.pwm_open_loop(P3, profile, pulses=20, lag_compensation=True)
    widths = np.diff(pwm.times)[::2]
    lagged_widths = np.diff(lagged.times)[::2]
    rate = profile.derivative(np.arange(1, 20) * 0.407 / 20)  # at the targets t_on,j+1
    np.testing.assert_allclose(lagged_widths - widths,
                               0.407 / 20 * 0.005 * rate / P3.degrees_per_level, atol=1e-12)


def test_lqr_tracks_the_slow_ramp_with_high_frequency_switching():
    profile = Profile.named("ramp", duration=0.229)
    tl = qc.pwm_lqr(P2, profile)
    levels = np.concatenate(([0], tl.levels))
    assert levels.min() == 0 and levels.max() == 1  # quantized within the increment
    rms = qc.metrics.rms_error(P2, tl, profile, (0.0, 0.229))
    assert rms < 0.005
    assert tl.n_switches > 200
    # no pulse shorter than the 10 us tick of the 100 kHz controller
    assert qc.metrics.max_unit_switching_rate(tl) <= 1e5 * (1 + 1e-9)
    assert np.min(np.diff(tl.times)) >= 1e-5 - 1e-12


def test_lqr_gain_is_a_stabilising_dlqr_of_the_zoh_model():
    tl = qc.pwm_lqr(P3, "half_sine", duration=0.407)
    gain = np.asarray(tl.meta["lqr_gain"]).reshape(1, -1)
    discrete = control.sample_system(P3.to_state_space(), 1e-3, method="zoh")
    closed = np.asarray(discrete.A) - np.asarray(discrete.B) @ gain
    assert np.max(np.abs(np.linalg.eigvals(closed))) < 1.0
    open_loop = np.max(np.abs(np.linalg.eigvals(np.asarray(discrete.A))))
    assert np.max(np.abs(np.linalg.eigvals(closed))) < open_loop  # faster than the plant


def test_lqr_feedback_beats_open_loop_pwm_on_table13_profiles():
    for shape, duration, pulses in (("half_triangle", 0.36, 20), ("abs_sine", 0.35, 20)):
        profile = Profile.named(shape, duration=duration)
        lqr = qc.pwm_lqr(P3, profile)
        pwm = qc.pwm_open_loop(P3, profile, pulses=pulses)
        window = (0.0, duration)
        assert qc.metrics.rms_error(P3, lqr, profile, window) < qc.metrics.rms_error(
            P3, pwm, profile, window)


def test_lqr_options_are_validated():
    with pytest.raises(ValueError, match=r"tick_s=0.002 must be in \(0, 1/sample_rate_hz"):
        qc.pwm_lqr(P2, "ramp", duration=0.2, tick_s=0.002)
    with pytest.raises(ValueError, match="sample_rate_hz: 10.0 must be >= 50.0"):
        qc.pwm_lqr(P2, "ramp", duration=0.2, sample_rate_hz=10.0)
    with pytest.raises(ValueError, match="pulses=None and the task sets no pulses"):
        qc.pwm_open_loop(P2, "ramp", duration=0.2)
