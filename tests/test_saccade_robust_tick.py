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
from qcontrol.simulate import Command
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
    step_amplitude = 1 / math.sqrt(1 - PLANT.damping_ratio**2)  # a unit step's envelope
    assert robust4.meta["robustness"]["max_residual_pm10_pct_of_move"] == pytest.approx(
        100 * worst * step_amplitude, abs=1e-3)
    assert robust4.meta["robustness"]["max_residual_pm10_pct_of_move"] <= 5.0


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


@pytest.mark.slow
def test_robust_min_time_uses_the_actuator_range():
    """Defect 4: robust min_time with the actuator range returned the bounded answer
    [3, -2, 3, -2, 2] at 56.58 ms; the bang-bang (16, -16, 16, -16, 4) is at 43.47 ms."""
    tl = qc.saccade(PLANT, 0, 4, robust="zvd", objective="min_time", levels="actuator")
    assert 1e3 * tl.end_time <= 43.5
    kappa = PLANT.decay_rate / PLANT.damped_frequency
    assert np.max(np.abs(zvd_equations(kappa, tl.deltas, tl.times * PLANT.damped_frequency))) \
        < 1e-9
    worst = max(qc.residual(PLANT.replace(natural_frequency_hz=14.4 * f), tl).amplitude / 4
                for f in np.linspace(0.9, 1.1, 401))
    assert worst <= 0.05  # of the move
    running = np.concatenate(([0], tl.levels))
    assert running.min() >= 0 and running.max() <= 16
    certificate = tl.meta["certificate"]
    # review 2, finding 1: the bound stated was 36 toggles while 68 were returned; the
    # robust min_time default is |move| + 4 * range, which admits the five-event bang-bang
    assert tl.n_switches == 68 and tl.meta["search"]["max_switches"] == 68
    assert "of the 68 toggles allowed" in certificate
    assert "bang-bang pattern" in certificate


def test_robust_min_time_respects_max_switches():
    """Review 2, finding 1: the bang-bang patterns bypassed max_switches."""
    free = qc.saccade(PLANT, 0, 4, robust="zvd", objective="min_time")
    assert free.deltas.tolist() == [4, -4, 4, -4, 4]  # 20 toggles = |move| + 4 * range
    capped = qc.saccade(PLANT, 0, 4, robust="zvd", objective="min_time", max_switches=12)
    assert capped.n_switches <= 12 and capped.meta["search"]["max_switches"] == 12
    assert list(capped.meta["search"]["bang_bang_patterns"]) == []
    assert capped.end_time > free.end_time
    kappa = PLANT.decay_rate / PLANT.damped_frequency
    angles = capped.times * PLANT.damped_frequency
    assert np.max(np.abs(zvd_equations(kappa, capped.deltas, angles))) < 1e-9


def test_robust_design_of_a_heavily_damped_plant_fails_cleanly():
    """Review 2, finding 4: zeta 0.95 raised numpy.linalg.LinAlgError (singular matrix)."""
    heavy = qc.Plant.second_order(14.4, 0.95, degrees_per_level=0.64)
    design = qc.design_saccade(heavy, 0, 4, robust="zvd")
    if design.success:  # any command returned must be ZVD-like on that plant
        kappa = heavy.decay_rate / heavy.damped_frequency
        angles = design.timeline.times * heavy.damped_frequency
        assert np.max(np.abs(zvd_equations(kappa, design.timeline.deltas, angles))) < 1e-6
    else:
        assert "5-event integer patterns examined" in design.message
    # a moderately heavy plant still gets a robust command
    assert qc.design_saccade(heavy.replace(damping_ratio=0.7), 0, 4, robust="zvd").success


def test_robust_failure_names_the_five_event_parity_limit():
    """Review 2, finding 5: cap 1 said 'raise max_switches or horizon_s', but five ±1 events
    never sum to 4."""
    design = qc.design_saccade(PLANT, 0, 4, robust="zvd", max_units_per_instant=1)
    assert not design.success
    assert "uses exactly 5 events" in design.message
    assert "five events of ±1 unit always sum to an odd number" in design.message
    assert "max_units_per_instant to 2 or more" in design.message
    assert "raise max_switches" not in design.message
    # an odd move is possible with cap 1 (+1 -1 +1 -1 +1 patterns exist)
    assert qc.design_saccade(PLANT, 0, 3, robust="zvd", max_units_per_instant=1).success
    short = qc.design_saccade(PLANT, 0, 4, robust="zvd", max_switches=4)
    assert "the fewest is 6" in short.message and "raise max_switches to at least 6" in \
        short.message


def test_robust_and_tick_cannot_be_combined():
    with pytest.raises(ValueError, match="robust='zvd' cannot be combined with tick_s"):
        qc.saccade(PLANT, 0, 4, robust="zvd", tick_s=1e-3, tolerance=0.01)


# ---------------------------------------------------------------------- tick grid
def test_naive_rounding_breaks_the_bound_that_the_tick_aware_design_meets():
    tick, bound = 1e-3, 0.01
    for target in (4, 8):
        continuous = qc.saccade(PLANT, 0, target)
        rounded = round_to_ticks(continuous, tick)
        aware = qc.saccade(PLANT, 0, target, tick_s=tick, tolerance=bound)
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


@pytest.mark.parametrize("tol", [0.03, pytest.param(0.01, marks=pytest.mark.slow)])
def test_tick_grid_milp_matches_an_exhaustive_grid_search(tol):
    tick = 2e-3
    tl = qc.saccade(PLANT, 0, 1, tick_s=tick, tolerance=tol)
    key = (tl.n_switches, int(round(tl.end_time / tick)))
    horizon = int(math.floor(2 * math.pi / PLANT.damped_frequency / tick + 1e-9))
    circle = _brute_tick(PLANT, 1, 0, 1, tick, horizon, tol, 5)
    inner = _brute_tick(PLANT, 1, 0, 1, tick, horizon, tol * math.cos(math.pi / 16), 5)
    # the MILP bounds the residual by a 16-gon inscribed in the tolerance circle
    assert circle <= key <= inner
    assert tl.meta["optimality"] == "proven"
    # the certificate states that sandwich instead of plain optimality for the circle
    assert f"no command earlier in that order has a residual <= {tol * math.cos(math.pi / 16):.3g}" \
        in tl.meta["certificate"]


def test_tick_grid_failure_claims_only_what_the_milp_proved():
    """A proven-infeasible scan covers the inscribed 16-gon, not the whole tolerance circle."""
    tick, tol = 2e-3, 1e-3
    design = qc.design_saccade(PLANT, 0, 1, tick_s=tick, tolerance=tol, max_switches=3)
    assert not design.success
    inner = tol * math.cos(math.pi / 16)
    assert "every MILP program was proven infeasible" in design.message
    assert f"none has a residual <= {inner:.3g} levels" in design.message
    horizon = design.search["horizon_ticks"]
    assert _brute_tick(PLANT, 1, 0, 1, tick, horizon, inner, 3) == (None, None)


@pytest.mark.parametrize(("target", "objective", "levels"), [
    (1, "min_switches", "bounded"), (4, "min_switches", "bounded"), (8, "min_switches", "bounded"),
    (4, "min_time", "actuator"),
])
def test_10us_ticks_meet_the_default_tolerance(target, objective, levels):
    """Defect 3: at 10 µs the default 1e-6 level is met (it failed after a 10-s MILP before)."""
    tick = 1e-5
    continuous = qc.saccade(PLANT, 0, target, objective=objective, levels=levels)
    assert qc.residual(continuous.plant, round_to_ticks(continuous, tick)).amplitude > 1e-5
    design = qc.design_saccade(PLANT, 0, target, objective=objective, levels=levels, tick_s=tick)
    assert design.success, design.message
    tl = design.timeline
    assert qc.residual(tl.plant, tl).amplitude <= 1e-6  # the default tolerance
    np.testing.assert_allclose(tl.times / tick, np.rint(tl.times / tick), atol=1e-6)
    assert tl.times[0] == 0.0 and np.all(np.diff(np.rint(tl.times / tick)) >= 1)
    running = np.concatenate(([0], tl.levels))
    assert running.min() >= tl.min_level and running.max() <= tl.max_level
    assert tl.meta["optimality"] == "best_found" and not tl.meta["search"]["full_grid"]
    assert "trim" in tl.meta["search"]["method"] and "trim switches" in design.certificate
    # the trims keep the command close to the continuous optimum
    assert tl.end_time <= continuous.end_time + 0.010
    assert tl.n_switches <= continuous.n_switches + 2


@pytest.mark.parametrize(("target", "objective", "levels", "cap"), [
    (1, "min_switches", "bounded", None),
    pytest.param(16, "min_switches", "bounded", None, marks=pytest.mark.slow),
    pytest.param(1, "min_time", "actuator", None, marks=pytest.mark.slow),
    pytest.param(5, "min_time", "actuator", None, marks=pytest.mark.slow),
    (2, "min_switches", "bounded", 1),
])
def test_10us_ticks_with_the_driver_interval_meet_the_default_tolerance(target, objective,
                                                                       levels, cap):
    """Review 2, finding 2: with the thesis drivers' 0.9 ms interval the trims were split
    off next to their parents (closer than 0.9 ms), so min_switches failed at N = 1, 16,
    min_time at 12 of 16 moves, and cap 1 for 0 -> 2."""
    tick, interval = 1e-5, 0.9e-3
    design = qc.design_saccade(PLANT, 0, target, objective=objective, levels=levels,
                               tick_s=tick, min_interval_s=interval, max_units_per_instant=cap)
    assert design.success, design.message
    tl = design.timeline
    assert qc.residual(tl.plant, tl).amplitude <= 1e-6  # the default tolerance
    ticks = tl.times / tick
    np.testing.assert_allclose(ticks, np.rint(ticks), atol=1e-6)
    assert np.all(np.diff(np.rint(ticks)) >= 90)  # every interval >= 0.9 ms
    running = np.concatenate(([0], tl.levels))
    assert running.min() >= tl.min_level and running.max() <= tl.max_level
    if cap is not None:
        assert np.max(np.abs(tl.deltas)) <= cap
    continuous = qc.saccade(PLANT, 0, target, objective=objective, levels=levels,
                            min_interval_s=interval, max_units_per_instant=cap)
    assert tl.end_time <= continuous.end_time + 0.010
    assert tl.n_switches <= continuous.n_switches + 10


@pytest.mark.slow
def test_fine_tick_failure_names_the_closest_member_and_what_helps():
    """Review 2, finding 2: the failure said 'use a finer tick' although the limit was the
    trim heuristic; it now names the searched seeds, the closest residual and real levers."""
    design = qc.design_saccade(PLANT, 0, 1, tick_s=1e-4, min_interval_s=0.9e-3)
    assert not design.success
    message = design.message
    assert "was found in the searched space (the continuous optimum [1, -1, 1]" in message
    assert "then from the continuous optimum for a 2.7-ms minimum interval" in message
    assert "the trim search is a heuristic, what can help: tolerance >= " in message
    assert "a smaller min_interval_s" in message
    closest = float(message.split("tolerance >= ")[1].split(" levels")[0])
    assert 1e-6 < closest < 1e-3
    assert design.search["seeds_tried"] >= 2
    # the closest member's residual is a tolerance that is then met
    relaxed = qc.design_saccade(PLANT, 0, 1, tick_s=1e-4, min_interval_s=0.9e-3,
                                tolerance=closest * 1.0001)
    assert relaxed.success and relaxed.timeline.meta["residual_levels"] <= closest * 1.0001


@pytest.mark.slow
def test_tick_failure_says_what_was_searched():
    """Defect 3: the failure names the searched space instead of claiming non-existence."""
    design = qc.design_saccade(PLANT, 0, 4, tick_s=1e-4)  # 0.1 ms: rounding costs ~5e-3
    assert not design.success
    assert "was found in the searched space" in design.message
    assert "configurations" in design.message and "points" in design.message
    assert "no command on the 0.0001-s tick grid meets" not in design.message
    assert design.search["box_points"] > 0


def test_tick_designs_use_scipy_milp_with_deterministic_limits(monkeypatch):
    """Defect 2: node limits, never a wall-clock limit (results must not depend on speed)."""
    from qcontrol.synth.saccade import grid

    seen = []

    def recording(*args, **kwargs):
        seen.append(dict(kwargs["options"]))
        return grid_milp(*args, **kwargs)

    grid_milp = grid.milp
    monkeypatch.setattr(grid, "milp", recording)
    tl = qc.saccade(PLANT, 0, 4, tick_s=1e-3, tolerance=0.01)
    assert seen and all("time_limit" not in o and o["node_limit"] == grid.MILP_NODE_LIMIT
                        and o["disp"] is False for o in seen)
    assert tl.meta["optimality"] == "proven"


@pytest.mark.slow
def test_tick_milp_budget_is_deterministic_and_stated(monkeypatch):
    """Defect 2: when the deterministic work budget runs out the answer says so."""
    from qcontrol.synth.saccade import grid

    monkeypatch.setattr(grid, "MILP_WORK_BUDGET", 0)
    first = qc.design_saccade(PLANT, 0, 4, tick_s=1e-3, tolerance=0.01)
    again = qc.design_saccade(PLANT, 0, 4, tick_s=1e-3, tolerance=0.01)
    assert first.timeline == again.timeline
    assert first.optimality == "best_found" and "work budget of 0 nodes" in first.certificate
    assert qc.residual(PLANT, first.timeline).amplitude <= 0.01
    # with no incumbent either, the failure names the budget
    hopeless = qc.design_saccade(PLANT, 0, 4, tick_s=1e-3, tolerance=1e-6)
    assert not hopeless.success and "work budget of 0 nodes ran out" in hopeless.message
    # an unfinished scan is not a proof of non-existence
    assert "was found in the searched space" in hopeless.message
    assert "no command on the 0.001-s tick grid meets" not in hopeless.message


@pytest.mark.slow
def test_compare_output_has_no_solver_banner():
    """Defect 9: HiGHS printed its banner into ``qcontrol compare`` output."""
    import subprocess
    import sys

    from qcontrol.scenario import shipped_scenarios

    script = ("import sys\nfrom qcontrol.cli import main\n"
              f"sys.exit(main(['compare', {str(shipped_scenarios()['saccade_tick'])!r}]))\n")
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         check=True).stdout
    assert "tick-aware 1 ms" in out and "HiGHS" not in out and "Running" not in out


def test_round_to_ticks_validates_and_merges():
    tl = qc.Timeline(times=[0.0, 0.0004, 0.0011], deltas=[1, 1, 1])
    rounded = round_to_ticks(tl, 1e-3)
    assert rounded.times.tolist() == [0.0, 0.001] and rounded.deltas.tolist() == [2, 1]
    with pytest.raises(ValueError, match="tick=0.0 must be a finite number of seconds > 0"):
        round_to_ticks(tl, 0.0)


def test_rounded_design_does_not_keep_the_continuous_claims():
    """The naive export used to carry the continuous design's meta: residual 1e-15, proven."""
    continuous = qc.saccade(PLANT, 0, 4)
    rounded = round_to_ticks(continuous, 1e-3)
    exact = qc.residual(continuous.plant, rounded).amplitude
    assert exact > 0.02
    assert rounded.meta["residual_levels"] == exact
    assert rounded.meta["optimality"] == "none"
    assert rounded.meta["continuous_optimality"] == "proven"
    assert rounded.meta["last_switch_ms"] == pytest.approx(1e3 * rounded.end_time)
    assert list(rounded.meta["pattern"]) == rounded.deltas.tolist()
    assert "no residual bound" in rounded.meta["certificate"]


# ---------------------------------------------------------------------- shapers
def test_continuous_shapers_cancel_and_zvd_is_flat():
    k = math.exp(-PLANT.damping_ratio * math.pi / math.sqrt(1 - PLANT.damping_ratio**2))
    shaper = zv(PLANT, 0, 4)
    np.testing.assert_allclose(shaper.deltas, 4 * np.array([1, k]) / (1 + k))
    assert qc.residual(PLANT, shaper).amplitude < 1e-12
    robust = zvd(PLANT, 0, 4)
    assert qc.residual(PLANT, robust).amplitude < 1e-12
    assert relative_residual(PLANT, robust, 1.001) < 1e-4 < relative_residual(PLANT, shaper, 1.001)
    assert isinstance(shaper, Command) and not isinstance(shaper, qc.Timeline)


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
    worst = max_residual(PLANT, tl, band=0.1, reference="step")
    dense = max(relative_residual(PLANT, tl, f) for f in np.linspace(0.9, 1.1, 2001))
    assert worst >= dense - 1e-9 and worst == pytest.approx(dense, abs=1e-4)
    # the measure is the fraction of the move: a step's envelope 1/sqrt(1-zeta^2) more
    of_move = max_residual(PLANT, tl, band=0.1)
    assert of_move == pytest.approx(worst / math.sqrt(1 - PLANT.damping_ratio**2), rel=1e-6)
    amplitude = max(qc.residual(PLANT.replace(natural_frequency_hz=14.4 * f), tl).amplitude
                    for f in np.linspace(0.9, 1.1, 2001))
    assert of_move == pytest.approx(amplitude / 4, abs=1e-4)
    with pytest.raises(ValueError, match="parameter='mass' must be one of"):
        sensitivity(PLANT, tl, parameter="mass")
    with pytest.raises(ValueError, match="errors must be finite"):
        sensitivity(PLANT, tl, errors=[-1.0])
    with pytest.raises(ValueError, match="band=1.0 must be a relative error"):
        max_residual(PLANT, tl, band=1.0)


def test_sensitivity_interval_is_sorted_and_centred_on_zero():
    """Review 2, finding 6: unsorted errors gave (0.0, 0.05) instead of (0.0, 0.1), and a
    curve without 0 answered an interval 'around 0' anyway."""
    tl = qc.saccade(PLANT, 0, 4)
    curve = sensitivity(PLANT, tl, errors=[0.1, -0.1, 0.0, 0.05])
    assert curve.errors.tolist() == [-0.1, 0.0, 0.05, 0.1]
    assert curve.of_move[1] < 1e-12  # the nominal point moved with its error
    assert curve.within(0.09) == (0.0, 0.1)  # 9.8 % at -10 %, 8.4 % at +10 %
    with pytest.raises(ValueError, match=r"must include 0 \(the nominal model\)"):
        sensitivity(PLANT, tl, errors=[0.1, 0.2]).within(0.5)


def test_sensitivity_arguments_are_value_errors():
    """Review 2, finding 7: scalars, 2-D errors and float sample counts were TypeErrors."""
    tl = qc.saccade(PLANT, 0, 4)
    with pytest.raises(ValueError, match="errors=0.1 must be a 1-D sequence"):
        sensitivity(PLANT, tl, errors=0.1)
    with pytest.raises(ValueError, match=r"must be a 1-D sequence of relative errors \(got 2"):
        sensitivity(PLANT, tl, errors=[[0.1, 0.2]])
    with pytest.raises(ValueError, match="errors=.* must be a 1-D sequence"):
        sensitivity(PLANT, tl, errors=["fast"])
    with pytest.raises(ValueError, match="samples=3.5 must be an integer >= 3"):
        max_residual(PLANT, tl, samples=3.5)
    assert max_residual(PLANT, tl, samples=np.int64(201)) == max_residual(PLANT, tl)


def test_sensitivity_reduces_the_base_plant_to_the_move():
    """Defect 6: with the base plant a 0 -> 16 command was judged at 14.4 Hz, not 16.1 Hz."""
    tl = qc.saccade(PLANT, 0, 16)
    base = sensitivity(PLANT, tl, errors=[-0.1, 0.0, 0.1])
    design = sensitivity(tl.plant, tl, errors=[-0.1, 0.0, 0.1])
    assert base.of_move[1] < 1e-12  # zero residual at zero error, as designed
    np.testing.assert_allclose(base.of_move, design.of_move, atol=1e-15)
    assert max_residual(PLANT, tl) == pytest.approx(max_residual(tl.plant, tl), abs=1e-12)
    assert max_residual(PLANT, tl) < 0.15  # was 22 % when centred on 14.4 Hz
    # an independent check at +5 % of 16.1 Hz
    off = qc.residual(tl.plant.replace(natural_frequency_hz=16.1 * 1.05), tl).amplitude / 16
    assert sensitivity(PLANT, tl, errors=[0.05]).of_move[0] == pytest.approx(off, rel=1e-12)
    with pytest.raises(ValueError, match="net move is zero"):
        sensitivity(PLANT, qc.Timeline(times=[0.0, 0.01], deltas=[1, -1]))


def test_shapers_validate_their_levels():
    """Defect 7: out-of-range, fractional and zero moves were accepted."""
    from qcontrol.synth import get_method
    from qcontrol.synth.base import SaccadeTask

    for shaper in (um_zv, zv, zvd):
        with pytest.raises(ValueError, match="target_level=20 is outside the plant's level range"):
            shaper(PLANT, 0, 20)
        with pytest.raises(ValueError, match="target_level=2.5 must be an integer level"):
            shaper(PLANT, 0, 2.5)
        with pytest.raises(ValueError, match="start_level=3 equals target_level"):
            shaper(PLANT, 3, 3)
    with pytest.raises(ValueError, match="target_level=20 is outside"):
        get_method("um_zv")(PLANT, SaccadeTask(0, 20))
    tl = um_zv(PLANT, 2, 9)
    assert (tl.min_level, tl.max_level) == (PLANT.min_level, PLANT.max_level)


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
    assert "% of the move" in fig.axes[0].get_ylabel()


def test_sensitivity_figure_labels_each_normalisation():
    """Both units are labelled and plotted as named (move vs unshaped step: 1/sqrt(1-zeta^2))."""
    tl = qc.saccade(PLANT, 0, 4)
    errors = np.array([-0.1, 0.0, 0.1])
    curve = sensitivity(PLANT, tl, errors=errors)
    for reference, values in (("move", curve.of_move), ("step", curve.relative)):
        fig = sensitivity_figure(PLANT, [("msdsvs", tl)], errors=errors, reference=reference)
        np.testing.assert_allclose(fig.axes[0].get_lines()[0].get_ydata(), 100 * values)
        assert ("unshaped step" in fig.axes[0].get_ylabel()) == (reference == "step")
    np.testing.assert_allclose(curve.of_move[[0, 2]] / curve.relative[[0, 2]],
                               1 / math.sqrt(1 - PLANT.damping_ratio**2))
    with pytest.raises(ValueError, match="reference='rms' must be one of move, step"):
        sensitivity_figure(PLANT, [("msdsvs", tl)], reference="rms")


def test_figures_reduce_the_base_plant_to_the_move():
    """Defect 6: vector diagram and saccade figure used the base plant's 14.4 Hz for 0 -> 16."""
    from matplotlib.figure import Figure

    tl = qc.saccade(PLANT, 0, 16)
    assert abs(draw_vectors(Figure().subplots(), PLANT, tl)) < 1e-12
    fig = saccade_figure(PLANT, tl, horizon=0.2)
    angle = fig.axes[1].get_lines()[0]
    after = angle.get_xdata() > 1e3 * tl.end_time
    expected = qc.simulate(tl.plant, tl, angle.get_xdata()[after] / 1e3)
    np.testing.assert_allclose(angle.get_ydata()[after], expected, atol=1e-9)
