"""Robust (ZVD-like) saccades, tick-aware designs, reference shapers, sensitivity, plots."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

import qcontrol as qc
from qcontrol.plots.saccade import (
    draw_vectors,
    saccade_figure,
    sensitivity_figure,
    vector_diagram,
)
from qcontrol.synth.saccade import ReferenceCommand, round_to_ticks, um_zv, zv, zvd
from qcontrol.synth.saccade.robust import zvd_equations
from qcontrol.synth.saccade.sensitivity import max_residual, sensitivity

PLANT = qc.Plant.thesis()


def relative_residual(plant, command, frequency_factor=1.0, damping_factor=1.0):
    p = plant.replace(natural_frequency_hz=plant.natural_frequency_hz * frequency_factor,
                      damping_ratio=plant.damping_ratio * damping_factor,
                      large_stroke_frequency_hz=None)
    return qc.residual(p, command).relative


# ---------------------------------------------------------------------- robust variant
@pytest.fixture(scope="module")
def robust4():
    return qc.saccade(PLANT, 0, 4, robust="zvd")


def test_robust_n4_stays_below_5_percent_over_10_percent_frequency_error(robust4):
    worst = max(relative_residual(PLANT, robust4, f) for f in np.linspace(0.9, 1.1, 401))
    assert worst <= 0.05
    nominal = qc.saccade(PLANT, 0, 4)
    assert max(relative_residual(PLANT, nominal, f) for f in (0.9, 1.1)) > 0.05
    assert robust4.meta["robustness"]["max_residual_pm10_pct"] == pytest.approx(
        100 * worst, abs=1e-3)


def test_robust_command_has_zero_frequency_and_damping_derivative(robust4):
    nominal = qc.saccade(PLANT, 0, 4)
    eps = 1e-3
    for factor in (1 - eps, 1 + eps):
        # first-order insensitive: residual O(eps^2) instead of O(eps)
        assert relative_residual(PLANT, robust4, factor) < 0.02 * relative_residual(
            PLANT, nominal, factor)
        assert relative_residual(PLANT, robust4, 1.0, factor) < 0.02 * relative_residual(
            PLANT, nominal, 1.0, factor)
    osc_angles = robust4.times * PLANT.damped_frequency
    kappa = PLANT.decay_rate / PLANT.damped_frequency
    assert np.max(np.abs(zvd_equations(kappa, robust4.deltas, osc_angles))) < 1e-9


def test_robust_price_is_reported(robust4):
    price = robust4.meta["robustness"]
    assert price["nominal_switches"] == 4 and robust4.n_switches > 4
    assert price["nominal_last_switch_ms"] == pytest.approx(43.364, abs=1e-3)
    assert 1e3 * robust4.end_time > price["nominal_last_switch_ms"]
    assert robust4.meta["optimality"] == "best_found"
    running = np.concatenate(([0], robust4.levels))
    assert running.min() >= 0 and running.max() <= 4


def test_robust_and_tick_cannot_be_combined():
    with pytest.raises(ValueError, match="robust='zvd' cannot be combined with tick"):
        qc.saccade(PLANT, 0, 4, robust="zvd", tick=1e-3, tolerance=0.01)


# ---------------------------------------------------------------------- tick grid
def test_naive_rounding_breaks_the_bound_that_the_tick_aware_design_meets():
    tick, bound = 1e-3, 0.01
    for target in (4, 8):
        continuous = qc.saccade(PLANT, 0, target)
        rounded = round_to_ticks(continuous, tick)
        aware = qc.saccade(PLANT, 0, target, tick=tick, tolerance=bound)
        assert qc.residual(continuous.plant, rounded).amplitude > bound
        assert qc.residual(aware.plant, aware).amplitude <= bound
        ticks = aware.times / tick
        np.testing.assert_allclose(ticks, np.rint(ticks), atol=1e-9)
        assert aware.meta["optimality"] == "proven" and aware.meta["search"]["full_grid"]


def _brute_tick(plant, move, lower, upper, tick, horizon_ticks, tolerance, max_switches):
    """Exhaustive over patterns and tick tuples (first switch at tick 0: shifts don't help)."""
    s = plant.decay_rate + 1j * plant.damped_frequency
    c = abs(next(m.coefficient for m in plant.modes() if m.oscillatory))
    for switches in range(abs(move), max_switches + 1, 2):
        best = None
        for events in range(1, switches + 1):
            values = [a for a in range(-switches, switches + 1) if a]
            for pattern in itertools.product(values, repeat=events):
                lv = np.cumsum(pattern)
                if (sum(pattern) != move or sum(map(abs, pattern)) != switches
                        or lv.min() < lower or lv.max() > upper):
                    continue
                if events == 1:
                    continue
                combos = np.array(list(itertools.combinations(range(1, horizon_ticks + 1),
                                                              events - 1)))
                t = np.hstack((np.zeros((len(combos), 1)), combos)) * tick
                amp = c * np.exp(-plant.decay_rate * t[:, -1]) * np.abs(
                    np.exp(s * t) @ np.asarray(pattern, dtype=float))
                ok = np.flatnonzero(amp <= tolerance)
                if ok.size:
                    last = int(combos[ok, -1].min())
                    best = last if best is None else min(best, last)
        if best is not None:
            return switches, best
    return None, None


@pytest.mark.parametrize("tol", [0.03, 0.01])
def test_tick_grid_milp_matches_an_exhaustive_grid_search(tol):
    tick = 2e-3
    tl = qc.saccade(PLANT, 0, 1, tick=tick, tolerance=tol)
    key = (tl.n_switches, int(round(tl.end_time / tick)))
    horizon = int(math.floor(2 * math.pi / PLANT.damped_frequency / tick + 1e-9))
    circle = _brute_tick(PLANT, 1, 0, 1, tick, horizon, tol, 5)
    inner = _brute_tick(PLANT, 1, 0, 1, tick, horizon, tol * math.cos(math.pi / 16), 5)
    # the MILP bounds the residual by a 16-gon inscribed in the tolerance circle
    assert circle <= key <= inner
    assert tl.meta["optimality"] == "proven"


@pytest.mark.parametrize("objective", ["min_switches", "min_time"])
def test_fine_ticks_split_a_switch_of_the_continuous_design(objective):
    tick, bound = 1e-5, 1e-4
    continuous = qc.saccade(PLANT, 0, 4, objective=objective)
    assert qc.residual(PLANT, round_to_ticks(continuous, tick)).amplitude > bound
    design = qc.design_saccade(PLANT, 0, 4, objective=objective, tick=tick, tolerance=bound)
    assert design.success and design.optimality == "best_found"
    tl = design.timeline
    assert tl.meta["search"]["full_grid"] is False
    assert "split search" in tl.meta["search"]["method"]
    assert qc.residual(PLANT, tl).amplitude <= bound
    assert tl.n_switches == continuous.n_switches  # a split keeps the toggle count
    np.testing.assert_allclose(tl.times / tick, np.rint(tl.times / tick), atol=1e-6)
    running = np.concatenate(([0], tl.levels))
    assert running.min() >= 0 and running.max() <= 4


def test_round_to_ticks_validates_and_merges():
    tl = qc.Timeline(times=[0.0, 0.0004, 0.0011], deltas=[1, 1, 1])
    rounded = round_to_ticks(tl, 1e-3)
    assert rounded.times.tolist() == [0.0, 0.001] and rounded.deltas.tolist() == [2, 1]
    with pytest.raises(ValueError, match="tick=0.0 must be a positive number"):
        round_to_ticks(tl, 0.0)


# ---------------------------------------------------------------------- shapers
def test_continuous_shapers_cancel_and_zvd_is_flat():
    k = math.exp(-PLANT.damping_ratio * math.pi / math.sqrt(1 - PLANT.damping_ratio**2))
    shaper = zv(PLANT, 0, 4)
    np.testing.assert_allclose(shaper.deltas, 4 * np.array([1, k]) / (1 + k))
    assert qc.residual(PLANT, shaper).amplitude < 1e-12
    robust = zvd(PLANT, 0, 4)
    assert qc.residual(PLANT, robust).amplitude < 1e-12
    assert relative_residual(PLANT, robust, 1.001) < 1e-4 < relative_residual(PLANT, shaper, 1.001)
    assert isinstance(shaper, qc.Command) and not isinstance(shaper, qc.Timeline)


def test_um_zv_is_unity_magnitude_and_zero_vibration():
    tl = um_zv(PLANT, 3, 6)
    assert tl.deltas.tolist() == [3, -3, 3] and tl.levels.tolist() == [6, 3, 6]
    assert qc.residual(tl.plant, tl).amplitude < 1e-12
    with pytest.raises(ValueError, match="nothing to shape"):
        um_zv(PLANT, 3, 3)


def test_reference_command_validation():
    with pytest.raises(ValueError, match="increase strictly"):
        ReferenceCommand([0.0, 0.0], [1.0, 1.0])
    with pytest.raises(ValueError, match="same length"):
        ReferenceCommand([0.0], [1.0, 2.0])
    with pytest.raises(ValueError, match="finite"):
        ReferenceCommand([0.0, math.nan], [1.0, 2.0])


# ---------------------------------------------------------------------- sensitivity
def test_sensitivity_of_a_step_is_one_everywhere():
    curve = sensitivity(PLANT, qc.Timeline.step(0, 3), errors=np.linspace(-0.2, 0.2, 9))
    np.testing.assert_allclose(curve.relative, 1.0, rtol=1e-12)
    assert curve.within(0.5) is None


def test_sensitivity_curve_of_msdsvs():
    tl = qc.saccade(PLANT, 0, 4)
    curve = sensitivity(PLANT, tl, parameter="damping")
    assert curve.relative[np.argmin(np.abs(curve.errors))] < 1e-12
    lo, hi = curve.within(0.05)
    assert lo < 0 < hi
    worst = max_residual(PLANT, tl, band=0.1)
    dense = max(relative_residual(PLANT, tl, f) for f in np.linspace(0.9, 1.1, 2001))
    assert worst >= dense - 1e-9 and worst == pytest.approx(dense, abs=1e-4)
    with pytest.raises(ValueError, match="parameter='mass' must be one of"):
        sensitivity(PLANT, tl, parameter="mass")
    with pytest.raises(ValueError, match="errors must be finite"):
        sensitivity(PLANT, tl, errors=[-1.0])
    with pytest.raises(ValueError, match="band=1.0 must be a relative error"):
        max_residual(PLANT, tl, band=1.0)


# ---------------------------------------------------------------------- plots
def test_vector_diagram_closes_for_zero_vibration_commands():
    from matplotlib.figure import Figure

    ax = Figure().subplots()
    assert abs(draw_vectors(ax, PLANT, qc.saccade(PLANT, 0, 7))) < 1e-12
    assert abs(draw_vectors(ax, PLANT, qc.Timeline.step(0, 2))) == pytest.approx(2.0)
    assert abs(draw_vectors(ax, PLANT, zv(PLANT, 0, 2), undamped=False)) < 1e-12
    assert len(vector_diagram(PLANT, qc.saccade(PLANT, 0, 2)).axes) == 1


def test_saccade_and_sensitivity_figures(tmp_path):
    tl = qc.saccade(PLANT, 0, 4)
    fig = saccade_figure(PLANT, tl, compare=[("step", qc.Timeline.step(0, 4))])
    assert len(fig.axes) == 3
    fig.savefig(tmp_path / "saccade.png")
    fig = sensitivity_figure(PLANT, [("msdsvs", tl), ("zvd", zvd(PLANT, 0, 4))],
                             errors=np.linspace(-0.2, 0.2, 11))
    lines = fig.axes[0].get_lines()
    assert len(fig.axes) == 2 and len(lines) >= 2
    np.testing.assert_allclose(lines[0].get_ydata()[5], 0.0, atol=1e-9)  # nominal: zero
