"""Metrics against analytic values and brute-force evaluation written in the tests."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

import qcontrol as qc
from qcontrol import metrics
from qcontrol.simulate import level_response

SECOND = qc.Plant.thesis()
THIRD = qc.Plant.thesis(order=3)


def eq6(plant: qc.Plant, t: float) -> float:
    z, wn = plant.damping_ratio, plant.natural_frequency
    wd = wn * math.sqrt(1 - z**2)
    return 1 - math.exp(-z * wn * t) * (math.cos(wd * t) + z / math.sqrt(1 - z**2) * math.sin(wd * t))


def analytic_settling(plant: qc.Plant, band: float) -> float:
    """Last exit of the unit step (eq 6) from |y − 1| ≤ band, solved independently.

    Extrema of eq 6 are at ωd t = kπ with |y − 1| = exp(−σ kπ/ωd); the last one above the
    band is k* = floor(ln(1/band) ωd / (σ π)); the exit lies between it and the next one.
    """
    sigma, wd = plant.decay_rate, plant.damped_frequency
    k = math.floor(math.log(1 / band) * wd / (sigma * math.pi))
    t_k, t_next = k * math.pi / wd, (k + 1) * math.pi / wd
    sign = 1.0 if eq6(plant, t_k) > 1 else -1.0
    return brentq(lambda t: sign * (eq6(plant, t) - 1) - band, t_k, t_next, xtol=1e-15)


@pytest.mark.parametrize("band", [0.02, 0.05, 0.01])
@pytest.mark.parametrize("move", [1, 4, 12])
def test_settling_time_matches_analytic(band, move):
    expected = analytic_settling(SECOND, band)
    got = metrics.settling_time(SECOND, qc.Timeline.step(0, move), band)
    assert abs(got - expected) < 1e-9  # the issue asks ≤ 1 ms; the method is exact
    if band == 0.02:
        assert 0.215 < got < 0.225  # the thesis's "≈ 220 ms" of a step


def test_settling_time_reference_time_and_late_step():
    tl = qc.Timeline.step(0, 1, at=0.1)
    assert metrics.settling_time(SECOND, tl) == pytest.approx(analytic_settling(SECOND, 0.02))
    assert metrics.settling_time(SECOND, tl, reference_time=0.0) == pytest.approx(
        0.1 + analytic_settling(SECOND, 0.02))


def brute_force_settling(plant, timeline, half_width_deg, t_end=2.0, dt=1e-6):
    t = np.arange(timeline.start_time, t_end, dt)
    final = float(plant.angle_of_level(timeline.final_level))
    outside = np.flatnonzero(np.abs(qc.simulate(plant, timeline, t) - final) > half_width_deg)
    return t[outside[-1]] - timeline.start_time if outside.size else 0.0


@pytest.mark.parametrize("plant", [SECOND, THIRD], ids=["second", "third"])
def test_settling_time_matches_brute_force_on_multi_switch_command(plant):
    tl = qc.Timeline(times=[0.0, 0.011, 0.024, 0.05], deltas=[3, -1, 2, -1])
    half_width = 0.02 * 3 * plant.degrees_per_level
    got = metrics.settling_time(plant, tl)
    assert got == pytest.approx(brute_force_settling(plant, tl, half_width), abs=2e-6)


def test_settling_zero_move_needs_absolute_band():
    pulse = qc.Timeline(times=[0.0, 0.01], deltas=[1, -1])
    with pytest.raises(ValueError, match="band_deg"):
        metrics.settling_time(SECOND, pulse)
    got = metrics.settling_time(SECOND, pulse, band_deg=0.01)
    assert got == pytest.approx(brute_force_settling(SECOND, pulse, 0.01), abs=2e-6)


@pytest.mark.parametrize("band", [0.0, 1.0, -0.1, float("nan")])
def test_settling_rejects_bad_band(band):
    with pytest.raises(ValueError, match="band"):
        metrics.settling_time(SECOND, qc.Timeline.step(0, 1), band)


def test_never_outside_band_is_zero():
    # a band wider than the whole swing (peak 1.54 levels = 0.99 deg from a start 0.64 deg
    # below the target): the response never leaves it, so the settling time is 0
    step = qc.Timeline.step(0, 1)
    peak = (1 + metrics.overshoot(SECOND, step)) * SECOND.degrees_per_level
    assert metrics.settling_time(SECOND, step, band_deg=1.01 * SECOND.degrees_per_level) == 0.0
    # just below the initial offset, the response starts outside the band: positive time
    assert metrics.settling_time(SECOND, step, band_deg=0.99 * SECOND.degrees_per_level) > 0.0
    assert peak - SECOND.degrees_per_level < 0.99 * SECOND.degrees_per_level  # overshoot inside
    # a command that never moves is settled from the start
    assert metrics.settling_time(SECOND, qc.Timeline(times=[], deltas=[], initial_level=2),
                                 band_deg=0.1) == 0.0
    # measured from long before the switch, the time includes the wait
    held = qc.Timeline.step(0, 1, at=-50.0)
    assert metrics.settling_time(SECOND, held, reference_time=-50.0) > 0.2


def test_overshoot_peak_time_rise_time_analytic():
    z = SECOND.damping_ratio
    tl = qc.Timeline.step(0, 3)
    assert metrics.overshoot(SECOND, tl) == pytest.approx(
        math.exp(-z * math.pi / math.sqrt(1 - z**2)), rel=1e-12)
    assert metrics.peak_time(SECOND, tl) == pytest.approx(math.pi / SECOND.damped_frequency,
                                                          rel=1e-10)
    t10 = brentq(lambda t: eq6(SECOND, t) - 0.1, 0, 0.02)
    t90 = brentq(lambda t: eq6(SECOND, t) - 0.9, 0, 0.03)
    assert metrics.rise_time(SECOND, tl) == pytest.approx(t90 - t10, abs=1e-10)


def test_overshoot_negative_move_and_none():
    down = qc.Timeline(times=[0.0], deltas=[-2], initial_level=4)
    z = SECOND.damping_ratio
    assert metrics.overshoot(SECOND, down) == pytest.approx(
        math.exp(-z * math.pi / math.sqrt(1 - z**2)))
    with pytest.raises(ValueError, match="zero"):
        metrics.overshoot(SECOND, qc.Timeline(times=[0, 0.01], deltas=[1, -1]))


def test_peak_velocity_analytic():
    sigma, wd, wn = SECOND.decay_rate, SECOND.damped_frequency, SECOND.natural_frequency
    t_star = math.atan(wd / sigma) / wd  # zero of the acceleration of eq 6
    expected = SECOND.degrees_per_level * wn / math.sqrt(1 - SECOND.damping_ratio**2) \
        * math.exp(-sigma * t_star) * math.sin(wd * t_star)
    assert metrics.peak_velocity(SECOND, qc.Timeline.step(0, 1)) == pytest.approx(expected,
                                                                                  rel=1e-10)
    assert metrics.peak_velocity(SECOND, qc.Timeline.step(0, 8)) == pytest.approx(8 * expected)


def test_peak_velocity_brute_force_third_order():
    tl = qc.Timeline(times=[0.0, 0.004, 0.02], deltas=[4, -2, 3])
    t = np.arange(0, 0.5, 1e-6)
    assert metrics.peak_velocity(THIRD, tl) == pytest.approx(
        np.max(np.abs(qc.velocity(THIRD, tl, t))), rel=1e-7)


def test_rms_and_max_error_against_trapezoid():
    tl = qc.Timeline(times=[0.0, 0.01, 0.03], deltas=[1, -1, 1])

    def reference(t):
        return 0.5 * SECOND.degrees_per_level * np.sin(20 * t)

    window = (0.005, 0.2)
    t = np.linspace(*window, 200_001)
    error = qc.simulate(SECOND, tl, t) - reference(t)
    expected = math.sqrt(np.trapezoid(error**2, t) / (window[1] - window[0]))
    assert metrics.rms_error(SECOND, tl, reference, window) == pytest.approx(expected, rel=1e-4)
    assert metrics.max_error(SECOND, tl, reference, window) == pytest.approx(
        np.max(np.abs(error)), rel=1e-3)
    with pytest.raises(ValueError, match="window"):
        metrics.rms_error(SECOND, tl, reference, (0.2, 0.1))
    with pytest.raises(ValueError, match="shape"):
        metrics.rms_error(SECOND, tl, lambda t: 0.0, window)


def test_exposure_motion_matches_dense_sampling():
    tl = qc.Timeline.step(0, 4)
    window = (0.02, 0.05)  # contains the first peak
    t = np.linspace(*window, 300_001)
    y = qc.simulate(SECOND, tl, t)
    assert metrics.exposure_motion(SECOND, tl, window) == pytest.approx(np.ptp(y), abs=1e-9)


def test_switch_counts_and_unit_rate():
    tl = qc.Timeline(times=[0.0, 0.001, 0.004, 0.0045], deltas=[2, -1, 1, 1])
    assert metrics.n_switches(tl) == 5
    assert metrics.min_switch_interval(tl) == pytest.approx(0.0005)
    # unit 2 toggles at 0, 0.001, 0.004 -> fastest gap 1 ms; unit 3 toggles once
    assert metrics.max_unit_switching_rate(tl) == pytest.approx(1000.0)
    assert metrics.max_unit_switching_rate(qc.Timeline.step(0, 3)) == 0.0
    assert metrics.min_switch_interval(qc.Timeline.step(0, 3)) == math.inf


def test_residual_vibration_metric():
    assert metrics.residual_vibration(SECOND, qc.Timeline.step(0, 2)) == pytest.approx(
        2 / math.sqrt(1 - SECOND.damping_ratio**2))


def test_quiet_time_bounds_the_deviation():
    tl = qc.Timeline(times=[0.0, 0.02], deltas=[3, 1])
    quiet = metrics.quiet_time(THIRD, tl, 0.05)
    t = np.linspace(quiet, quiet + 1.0, 10_000)
    assert np.max(np.abs(level_response(THIRD, tl, t) - tl.final_level)) <= 0.05 + 1e-12
