"""Exact simulation: closed forms, python-control cross-check, residual vibration."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest

import qcontrol as qc
from qcontrol.simulate import level_response

PLANTS = {
    "second": qc.Plant.thesis(),
    "third": qc.Plant.thesis(order=3),
}


def eq6_step(plant: qc.Plant, t: np.ndarray) -> np.ndarray:
    """Eq 6 written out independently: unit step of the 2nd-order plant (levels)."""
    z, wn = plant.damping_ratio, plant.natural_frequency
    wd = wn * math.sqrt(1 - z**2)
    t = np.asarray(t, float)
    y = 1 - np.exp(-z * wn * t) * (np.cos(wd * t) + z / math.sqrt(1 - z**2) * np.sin(wd * t))
    return np.where(t >= 0, y, 0.0)


def eq41_step(plant: qc.Plant, t: np.ndarray) -> np.ndarray:
    """Eq 41 (third order), with the transcription's sign of the lag exponent corrected
    (it must decay) and C1 read as the reciprocal, derived by partial fractions here."""
    z, wn, tau = plant.damping_ratio, plant.natural_frequency, plant.time_constant_s
    wd = wn * math.sqrt(1 - z**2)
    eta = 1 / (tau * z * wn)
    c1 = eta * (eta - 2) * z**2 + 1  # thesis writes C1 = 1/(...); its terms are divided by C1
    c2 = eta * (eta - 2) * z**2
    c3 = eta * ((eta - 2) * z**2 + 1)
    t = np.asarray(t, float)
    y = (1 - np.exp(-t / tau) / c1
         - np.exp(-z * wn * t) / c1 * (c2 * np.cos(wd * t)
                                        + c3 * z / math.sqrt(1 - z**2) * np.sin(wd * t)))
    return np.where(t >= 0, y, 0.0)


def random_timeline(n: int, seed: int, dt: float, horizon_ticks: int) -> qc.Timeline:
    rng = np.random.default_rng(seed)
    ticks = np.sort(rng.choice(np.arange(1, horizon_ticks), n, replace=False))
    level, deltas = 8, []
    for step in rng.choice([-2, -1, 1, 2], n):
        if not 0 <= level + step <= 16:
            step = -step
        level += step
        deltas.append(int(step))
    return qc.Timeline(times=ticks * dt, deltas=deltas, initial_level=8)


def test_second_order_step_matches_eq6():
    plant = PLANTS["second"]
    t = np.linspace(-0.01, 0.5, 5001)
    y = level_response(plant, qc.Timeline.step(0, 1), t)
    np.testing.assert_allclose(y, eq6_step(plant, t), atol=1e-13)


def test_third_order_step_matches_eq41():
    plant = PLANTS["third"]
    t = np.linspace(0, 0.5, 5001)
    y = level_response(plant, qc.Timeline.step(0, 1), t)
    np.testing.assert_allclose(y, eq41_step(plant, t), atol=1e-13)


def test_analytic_peak_time_and_overshoot():
    plant = PLANTS["second"]
    z = plant.damping_ratio
    peak = math.pi / plant.damped_frequency  # first extremum of eq 6
    y = qc.simulate(plant, qc.Timeline.step(0, 1), peak) / plant.degrees_per_level
    assert float(y) == pytest.approx(1 + math.exp(-z * math.pi / math.sqrt(1 - z**2)), abs=1e-13)


@pytest.mark.parametrize("order", ["second", "third"])
@pytest.mark.parametrize("n_switches", [1, 200])
def test_matches_python_control_zoh(order, n_switches):
    """Cross-check against python-control's forced_response on the ZOH-discretised
    state-space model, with switches on grid points (≤ 1e-9 of one level)."""
    plant = PLANTS[order]
    dt = 1e-5
    if n_switches == 1:
        timeline = qc.Timeline(times=[0.0123], deltas=[5], initial_level=3)
    else:
        timeline = random_timeline(n_switches, seed=7, dt=dt, horizon_ticks=40_000)
    t = np.arange(50_000) * dt
    u = timeline.levels_at(t).astype(float)
    sysd = control.sample_system(plant.to_state_space(), dt, method="zoh")
    x0 = np.linalg.solve(np.eye(sysd.nstates) - sysd.A, sysd.B[:, 0] * timeline.initial_level)
    reference = control.forced_response(sysd, t, u, X0=x0).outputs
    ours = qc.simulate(plant, timeline, t)
    error_levels = np.max(np.abs(reference - ours)) / plant.degrees_per_level
    assert error_levels <= 1e-9


def test_superposition_and_shape():
    plant = PLANTS["second"]
    a = qc.Timeline(times=[0.0, 0.02], deltas=[2, -1])
    t = np.linspace(0, 0.3, 600).reshape(3, -1)
    y = level_response(plant, a, t)
    assert y.shape == t.shape
    expected = 2 * eq6_step(plant, t) - eq6_step(plant, t - 0.02)
    np.testing.assert_allclose(y, expected, atol=1e-12)


def test_rest_before_first_switch_and_initial_level():
    plant = PLANTS["third"]
    tl = qc.Timeline(times=[0.1], deltas=[1], initial_level=5)
    assert float(level_response(plant, tl, 0.05)) == 5.0
    assert float(qc.simulate(plant, tl, 0.0)) == pytest.approx(5 * plant.degrees_per_level)


def test_velocity_is_derivative_of_angle():
    plant = PLANTS["third"]
    tl = qc.Timeline(times=[0.0, 0.013, 0.03], deltas=[3, -1, 2])
    t = np.linspace(0.001, 0.2, 400)
    h = 1e-7
    numeric = (qc.simulate(plant, tl, t + h) - qc.simulate(plant, tl, t - h)) / (2 * h)
    np.testing.assert_allclose(qc.velocity(plant, tl, t), numeric, rtol=1e-5, atol=1e-6)


def test_long_timeline_is_numerically_stable():
    # modal states carry only decaying factors: a 60 s command must not overflow
    plant = PLANTS["second"]
    tl = qc.Timeline(times=np.arange(0, 60, 0.5), deltas=[1, -1] * 60, initial_level=0)
    y = level_response(plant, tl, np.array([59.9, 80.0]))
    assert np.all(np.isfinite(y))
    assert y[1] == pytest.approx(0.0, abs=1e-12)


def zv_command(plant: qc.Plant):
    """Continuous zero-vibration shaper (Singer–Seering), written out independently."""
    k = math.exp(-plant.damping_ratio * math.pi / math.sqrt(1 - plant.damping_ratio**2))

    class Shaped:
        times = np.array([0.0, math.pi / plant.damped_frequency])
        deltas = np.array([1 / (1 + k), k / (1 + k)])
        initial_level = 0

    return Shaped()


def test_residual_zero_for_zv_shaper_and_matches_free_response():
    plant = PLANTS["second"]
    res = qc.residual(plant, zv_command(plant))
    assert res.amplitude < 1e-14
    # a unit step rings with envelope 1/sqrt(1-ζ²) and the analytic phase
    step = qc.residual(plant, qc.Timeline.step(0, 1))
    assert step.amplitude == pytest.approx(1 / math.sqrt(1 - plant.damping_ratio**2), rel=1e-13)
    assert step.relative == pytest.approx(1.0)
    t = np.linspace(0, 0.3, 300)
    free = level_response(plant, qc.Timeline.step(0, 1), t) - 1
    np.testing.assert_allclose(step.deviation(plant, t), free, atol=1e-13)


def test_residual_third_order_lag_term():
    plant = PLANTS["third"]
    tl = qc.Timeline(times=[0.0, 0.02], deltas=[2, -1])
    res = qc.residual(plant, tl)
    t = np.linspace(0.02, 0.4, 200)
    free = level_response(plant, tl, t) - tl.final_level
    np.testing.assert_allclose(res.deviation(plant, t), free, atol=1e-12)
    assert res.lag_amplitude != 0


def test_level_table_is_a_static_output_map():
    table = tuple(0.6 * k + 0.002 * k * (k - 16) for k in range(17))
    plant = qc.Plant.thesis().replace(level_angles_deg=table)
    tl = qc.Timeline.step(0, 12)
    settled = float(qc.simulate(plant, tl, 5.0))
    assert settled == pytest.approx(table[12], abs=1e-9)
    levels = level_response(plant, tl, np.array([0.01, 0.02]))
    np.testing.assert_allclose(qc.simulate(plant, tl, [0.01, 0.02]),
                               np.interp(levels, np.arange(17), table))


def test_response_object_matches_functions():
    plant = PLANTS["third"]
    tl = random_timeline(30, seed=3, dt=1e-4, horizon_ticks=3000)
    r = qc.Response(plant, tl)
    t = np.linspace(0, 0.5, 101)
    np.testing.assert_array_equal(r.angle(t), qc.simulate(plant, tl, t))
    np.testing.assert_array_equal(r.velocity(t), qc.velocity(plant, tl, t))
    with pytest.raises(ValueError, match="derivative"):
        r.levels(t, derivative=-1)
