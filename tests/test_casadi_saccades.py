"""Settle-optimal and band-robust saccades on CasADi/IPOPT (issue 13, items 3 and 5).

Checked against independent computations: the settling time by dense sampling of the
exact response (1 µs grid) beside :func:`qcontrol.metrics.settling_time`; optimality by
perturbation (no feasible small move of the instants settles earlier / ends earlier
within the limit); the band-robust residual by a dense scan of perturbed plants with
:func:`qcontrol.residual`; and the solver contract (deterministic, silent, failures that
name the task and IPOPT's status).
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

import qcontrol as qc
from qcontrol.metrics import settling_time
from qcontrol.scenario import load_scenario
from qcontrol.synth.nlp import SolverError, solve_nlp
from qcontrol.synth.saccade.band import LIMIT_MARGIN, design_band_robust
from qcontrol.synth.saccade.settle import BAND_MARGIN, design_settle_saccade

P3 = qc.Plant.thesis(order=3)
P2 = qc.Plant.thesis()


def dense_settling(plant, timeline, band, *, step=1e-6, horizon=0.4):
    """Last instant the exact response is outside the band, on a 1 µs grid (independent
    of the metric's critical-point search)."""
    t = np.arange(0.0, horizon, step)
    levels = qc.Response(plant, timeline).levels(t)
    final = timeline.initial_level + int(timeline.deltas.sum())
    outside = np.flatnonzero(np.abs(levels - final) > band * abs(final - timeline.initial_level))
    return 0.0 if outside.size == 0 else float(t[outside[-1]] + step)


@pytest.fixture(scope="module")
def settle4():
    return design_settle_saccade(P3, 0, 4)


@pytest.mark.slow
def test_settle_optimal_beats_msdsvs_and_dense_sampling_agrees(settle4):
    d = settle4
    assert d.timeline.deltas.tolist() == [2, 1, 1]  # the seed's pattern is kept
    seed_settle = settling_time(P3, d.seed)
    assert d.seed_settling_time == pytest.approx(seed_settle)
    assert d.settling_time < seed_settle - 5e-3  # 57.19 ms -> 51.62 ms
    assert d.settling_time == pytest.approx(settling_time(P3, d.timeline), abs=1e-12)
    assert dense_settling(P3, d.timeline, 0.02) == pytest.approx(d.settling_time, abs=2e-6)
    assert dense_settling(P3, d.seed, 0.02) == pytest.approx(seed_settle, abs=2e-6)
    # bounds: every running level within the seed's (bounded: [0, 4])
    assert d.timeline.levels.min() >= 0 and d.timeline.levels.max() <= 4
    assert d.timeline.meta["solver"] == "casadi/ipopt"
    assert d.timeline.meta["lag_residual_levels"] == pytest.approx(
        qc.residual(P3, d.timeline).lag_amplitude)


@pytest.mark.slow
def test_settle_optimal_no_feasible_perturbation_settles_earlier(settle4):
    """KKT by perturbation: moving the free instants by up to ±20 µs (random and along each
    axis) never enters the optimised (tightened) band more than 10 µs earlier than the
    optimum does (the slack the tolerances leave; the optimum gains 5.6 ms on the seed)."""
    d = settle4
    # the tightened band of the NLP, widened by 5e-4 of it (still inside the 2 % band): the
    # optimum puts several peaks on the band, and between the 400 samples (and within
    # IPOPT's tolerance) they rise up to ~1e-4 above it
    band_deg = 0.02 * 4 * (1 - BAND_MARGIN) * (1 + 5e-4) * P3.degrees_per_level
    best = settling_time(P3, d.timeline, band_deg=band_deg)
    assert best == pytest.approx(d.settling_time, abs=1e-5)
    rng = np.random.default_rng(7)
    moves = [v * s for v in np.eye(2) for s in (-2e-5, -2e-6, 2e-6, 2e-5)]
    moves += list(rng.uniform(-2e-5, 2e-5, size=(40, 2)))
    for move in moves:
        times = d.timeline.times + np.r_[0.0, move]
        tl = qc.Timeline(times=times, deltas=d.timeline.deltas, min_level=0, max_level=4)
        assert settling_time(P3, tl, band_deg=band_deg) >= best - 1e-5, move


@pytest.mark.slow
def test_seed_is_not_a_local_optimum_so_the_perturbation_check_can_fail(settle4):
    """The same check on the MSDSVS seed finds an improving perturbation."""
    seed = settle4.seed
    band_deg = 0.02 * 4 * P3.degrees_per_level
    base = settling_time(P3, seed, band_deg=band_deg)
    rng = np.random.default_rng(7)
    better = 0
    for move in rng.uniform(-2e-4, 2e-4, size=(40, 2)):
        tl = qc.Timeline(times=seed.times + np.r_[0.0, move], deltas=seed.deltas)
        better += settling_time(P3, tl, band_deg=band_deg) < base - 1e-5
    assert better > 0


@pytest.mark.slow
def test_settle_optimal_respects_min_interval():
    d = design_settle_saccade(P3, 0, 4, objective="min_time", levels="actuator",
                              min_interval_s=0.9e-3)
    assert np.diff(d.timeline.times).min() >= 0.9e-3 - 1e-12
    assert d.settling_time < d.seed_settling_time
    assert d.timeline.levels.min() >= 0 and d.timeline.levels.max() <= 16


@pytest.mark.slow
@pytest.mark.parametrize("name", ["saccade_third_order.yaml", "saccade_2nd_on_3rd.yaml"])
def test_shipped_moves_settle_faster_than_msdsvs_on_the_third_order_plant(name):
    """Done-when: faster than MSDSVS's 50.7-57.2 ms on every shipped move, residual and
    bounds checked."""
    result = qc.run_scenario(load_scenario(f"scenarios/{name}"))
    reference = qc.run_scenario(load_scenario("scenarios/saccade_third_order.yaml"))
    for case, _ in result.scenario.cases:
        msdsvs = reference.get(case, "min_switches bounded").metrics["settling_time_ms"]
        for label, seed_label in (("settle-optimal min_switches", "min_switches bounded"),
                                  ("settle-optimal min_time", "min_time actuator")):
            r = result.get(case, label)
            assert r.success, r.error
            settle = r.metrics["settling_time_ms"]
            assert settle < min(msdsvs, reference.get(case, seed_label).metrics["settling_time_ms"])
            assert dense_settling(P3, r.command, 0.02) * 1e3 == pytest.approx(settle, abs=2e-3)
            assert r.command.levels.min() >= r.command.min_level
            assert r.command.levels.max() <= r.command.max_level
            assert qc.residual(P3, r.command).amplitude == pytest.approx(
                r.metrics["residual_vibration"], rel=1e-9)


def dense_worst_residual(plant, timeline, band=0.1, samples=4001):
    """Largest residual over the band, a fraction of the move, from a dense scan of
    perturbed plants (independent of max_residual's refinement)."""
    worst = 0.0
    for error in np.linspace(-band, band, samples):
        perturbed = plant.replace(natural_frequency_hz=plant.natural_frequency_hz * (1 + error),
                                  large_stroke_frequency_hz=None)
        worst = max(worst, qc.residual(perturbed, timeline).amplitude)
    return worst / abs(int(timeline.deltas.sum()))


@pytest.mark.slow
def test_band_robust_0_to_4_within_5_percent_45_ms_20_switches():
    d = design_band_robust(P2, 0, 4, limit_pct=5, max_switches=20)
    tl = d.timeline
    assert tl.n_switches <= 20 and tl.end_time <= 0.045
    assert dense_worst_residual(P2, tl) <= 0.05
    assert d.worst_residual == pytest.approx(dense_worst_residual(P2, tl), abs=1e-5)
    assert tl.levels.min() >= 0 and tl.levels.max() <= 4
    # it beats every other candidate that met the limit
    assert all(c.last_switch >= tl.end_time for c in d.candidates if c.feasible)


@pytest.mark.slow
def test_band_robust_no_feasible_perturbation_ends_earlier():
    """KKT by perturbation on the 6-toggle optimum: any small move that ends earlier
    breaks the (tightened) limit on the band samples."""
    d = design_band_robust(P2, 0, 4, max_switches=6)
    tl = d.timeline
    assert tl.deltas.tolist() == [2, 2, -1, 1]  # 1, 1, 2, -1, 1 with the first two merged
    limit = 0.05 * (1 - LIMIT_MARGIN)
    rng = np.random.default_rng(3)
    for move in rng.uniform(-1e-5, 1e-5, size=(60, tl.times.size - 1)):
        times = tl.times + np.r_[0.0, move]
        if not np.all(np.diff(times) > 0) or times[-1] >= tl.end_time:
            continue
        trial = qc.Timeline(times=times, deltas=tl.deltas, min_level=0, max_level=4)
        assert dense_worst_residual(P2, trial, samples=41) > limit - 1e-9, move


@pytest.mark.slow
def test_band_robust_failure_names_the_task_and_the_status():
    with pytest.raises(ValueError, match=r"band-robust saccade 0->4: no candidate pattern "
                                         r"within max_switches=4.*Infeasible_Problem_Detected"):
        design_band_robust(P2, 0, 4, max_switches=4)


def test_solver_error_names_task_and_status():
    import casadi as ca

    x = ca.SX.sym("x")
    with pytest.raises(SolverError, match=r"^my task: IPOPT stopped with status "
                                          r"'Infeasible_Problem_Detected'"):
        solve_nlp("my task", x, x, x, x0=np.zeros(1), lbx=np.zeros(1), ubx=np.ones(1),
                  lbg=np.array([2.0]), ubg=np.array([3.0]))


@pytest.mark.slow
def test_deterministic_and_silent(capfd):
    first = design_settle_saccade(P3, 0, 8)
    second = design_settle_saccade(P3, 0, 8)
    band = design_band_robust(P2, 0, 4, max_switches=6)
    again = design_band_robust(P2, 0, 4, max_switches=6)
    out, err = capfd.readouterr()
    assert out == "" and "Ipopt" not in err and "EXIT" not in err
    assert first.timeline.times.tobytes() == second.timeline.times.tobytes()
    assert band.timeline.times.tobytes() == again.timeline.times.tobytes()


@pytest.mark.slow
def test_registered_methods_reach_the_same_designs():
    from qcontrol.synth import get_method
    from qcontrol.synth.base import SaccadeTask

    tl = get_method("settle_optimal").design(P2, SaccadeTask(0, 4),
                                              get_method("settle_optimal").resolve_options(
                                                  {}, where="m"), evaluation_plant=P3)
    assert tl.times.tolist() == design_settle_saccade(P2, 0, 4, evaluation_plant=P3).timeline.times.tolist()
    assert tl.plant.order == 2 and settling_time(P3, tl) < settling_time(P3, qc.saccade(P2, 0, 4))
    with pytest.raises(ValueError, match="limit_pct"):
        get_method("band_robust").resolve_options({"limit_pct": -1}, where="m")


def test_import_qcontrol_does_not_load_casadi():
    code = "import sys, qcontrol; print('casadi' in sys.modules)"
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120)
    assert proc.stdout.strip() == "False", proc.stdout + proc.stderr


def test_settle_optimal_refuses_what_it_cannot_do():
    with pytest.raises(ValueError, match=r"tick_s=0.001 cannot be combined with the settle-optimal"):
        design_settle_saccade(P3, 0, 4, tick_s=1e-3)
    with pytest.raises(ValueError, match="start_level == target_level == 4"):
        design_settle_saccade(P3, 4, 4)
    with pytest.raises(ValueError, match="the MSDSVS seed failed"):
        design_settle_saccade(P3, 0, 4, horizon_s=0.01)
