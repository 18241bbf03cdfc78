"""Optimality of the saccade designs, checked against searches written independently here.

* ``min_switches``: a brute-force search over every integer pattern (itertools.product)
  whose switch instants are found by generic solvers from a dense grid of starting points
  (``scipy.optimize.root`` for three events, SLSQP minimising the last instant for four)
  — no closure reduction, no structure theory.
* ``min_time``: a linear program (cvxpy + HiGHS) over piecewise-constant level commands
  on a fine time grid, bisected on the horizon.  Grid commands are a subset of all
  commands, so the LP's time can never beat the true optimum; if ours were not optimal
  the LP would find a shorter one.
"""

from __future__ import annotations

import itertools
import json
import math
import subprocess
import sys

import cvxpy as cp
import numpy as np
import pytest
from scipy.optimize import minimize, root

import qcontrol as qc

PLANT = qc.Plant.thesis()


def _s(plant):
    return plant.decay_rate + 1j * plant.damped_frequency


def _r(plant, times, amplitudes):
    """Σ Aᵢ e^{(σ+jωd) tᵢ} written from scratch (eqs 62-63)."""
    return np.sum(np.asarray(amplitudes) * np.exp(_s(plant) * np.asarray(times)))


def _earliest_three(plant, pattern, horizon):
    best = math.inf
    grid = np.linspace(0.02, 0.98, 14) * horizon
    for t2, t3 in itertools.product(grid, grid):
        if t3 <= t2:
            continue

        def eq(x):
            v = _r(plant, [0.0, x[0], x[1]], pattern)
            return [v.real, v.imag]

        sol = root(eq, [t2, t3], method="hybr")
        x = sol.x
        if sol.success and 1e-7 < x[0] < x[1] - 1e-7 and x[1] <= horizon \
                and abs(_r(plant, [0.0, *x], pattern)) < 1e-9:
            best = min(best, x[1])
    return best


def _earliest_four(plant, pattern, horizon, gap=1e-6):
    best = math.inf
    grid = np.linspace(0.1, 0.9, 5) * horizon
    cons = [{"type": "eq", "fun": lambda x: _r(plant, [0.0, *x], pattern).real},
            {"type": "eq", "fun": lambda x: _r(plant, [0.0, *x], pattern).imag},
            {"type": "ineq", "fun": lambda x: np.array([x[0], x[1] - x[0], x[2] - x[1]]) - gap}]
    for start in itertools.product(grid, grid, grid):
        if not start[0] < start[1] < start[2]:
            continue
        sol = minimize(lambda x: x[2], start, constraints=cons, method="SLSQP",
                       bounds=[(0, horizon)] * 3, options={"ftol": 1e-13, "maxiter": 300})
        x = sol.x
        if (abs(_r(plant, [0.0, *x], pattern)) < 1e-8 and 0 < x[0] < x[1] < x[2] <= horizon
                and min(x[0], x[1] - x[0], x[2] - x[1]) >= gap * (1 - 1e-6)):
            best = min(best, x[2])
    return best


def _patterns(move, switches, events, lower, upper):
    """Every ``events``-step integer pattern of the move with ``switches`` toggles in range."""
    values = [a for a in range(-switches, switches + 1) if a]
    for pattern in itertools.product(values, repeat=events):
        levels = np.cumsum(pattern)
        if (sum(pattern) == move and sum(map(abs, pattern)) == switches
                and levels.min() >= lower and levels.max() <= upper):
            yield pattern


def brute_force(plant, move, lower, upper, horizon, max_events=4):
    """(fewest switches, earliest last switch among them) by brute force; levels relative."""
    for switches in range(abs(move), abs(move) + 7, 2):
        best = math.inf
        for events in range(1, min(switches, max_events) + 1):
            for pattern in _patterns(move, switches, events, lower, upper):
                if events == 3:
                    best = min(best, _earliest_three(plant, pattern, horizon))
                elif events == 4:
                    best = min(best, _earliest_four(plant, pattern, horizon))
                # one event never cancels; two need |A1/A2| = e^{σ m π/ωd} exactly: never
        if best < math.inf:
            return switches, best
    return None, math.inf


@pytest.mark.parametrize(("move", "levels", "lower", "upper"), [
    (1, "bounded", 0, 1), (2, "bounded", 0, 2), (3, "bounded", 0, 3), (4, "bounded", 0, 4),
    (1, "actuator", 0, 5), (2, "actuator", 0, 5),
])
def test_min_switches_matches_an_independent_exhaustive_search(move, levels, lower, upper):
    # eq 64: Σ Aᵢ = move with the fewest switches (qcontrol.synth.saccade.search.fewest_switches)
    plant = PLANT.replace(max_level=upper) if levels == "actuator" else PLANT
    design = qc.design_saccade(plant, 0, move, objective="min_switches", levels=levels)
    tl = design.timeline
    horizon = 2 * math.pi / plant.damped_frequency
    switches, earliest = brute_force(plant, move, lower, upper, horizon)
    assert tl.n_switches == switches
    # ours may not be worse than anything the generic solvers found, and they find ours
    assert tl.end_time <= earliest + 1e-9
    assert tl.end_time == pytest.approx(earliest, abs=1e-7)
    assert design.optimality == "proven"


@pytest.mark.parametrize("zeta", [1e-4, 1e-3, 0.01])
def test_lightly_damped_plants_match_the_independent_search(zeta):
    """Review 2, finding 3: for small zeta T(theta) = ln|w|/kappa is so steep that the
    2 pi/1024 sign-change scan stepped over roots: zeta = 1e-4 gave [1, 2, 1] at 69.44 ms
    'proven' although (2, 1, 1) closes at 35.00 ms."""
    plant = qc.Plant.second_order(14.4, zeta, degrees_per_level=0.64)
    design = qc.design_saccade(plant, 0, 4)
    tl = design.timeline
    horizon = 2 * math.pi / plant.damped_frequency
    switches, earliest = brute_force(plant, 4, 0, 4, horizon)
    assert tl.n_switches == switches
    assert tl.end_time == pytest.approx(earliest, abs=1e-7)
    assert qc.residual(plant, tl).amplitude < 1e-9
    assert design.optimality == "proven"


def test_lightly_damped_min_time_is_not_beaten_by_a_linear_program():
    """Review 2, finding 3: at zeta = 1e-3 min_time (actuator) returned [8, -6, 2] at
    33.96 ms 'every structure searched' while an LP finds 18.8 ms."""
    plant = qc.Plant.second_order(14.4, 1e-3, degrees_per_level=0.64)
    tl = qc.saccade(plant, 0, 4, objective="min_time", levels="actuator")
    step = 5e-5
    t_lp = lp_min_time(plant, 4, 0, 16, step=step)
    assert t_lp >= tl.end_time - 1e-12
    assert t_lp <= tl.end_time + 3 * step
    assert tl.deltas.tolist() == [16, -16, 4] and tl.meta["optimality"] == "proven"


def test_capped_design_against_an_independent_search_with_switches_apart():
    """Cap 1, 0 -> 2: every unit pattern of 4 events solved by SLSQP with all switches at
    least the near-merge spacing (0.1 ms) apart: ours is no later (it may also use closer
    switches at interior stationary points), and no earlier than the unattained infimum."""
    design = qc.design_saccade(PLANT, 0, 2, max_units_per_instant=1)
    horizon = 2 * math.pi / PLANT.damped_frequency
    patterns = [p for p in itertools.product((1, -1), repeat=4)
                if sum(p) == 2 and min(np.cumsum(p)) >= 0 and max(np.cumsum(p)) <= 2]
    spaced = min(_earliest_four(PLANT, p, horizon, gap=1e-4) for p in patterns)
    assert design.timeline.end_time <= spaced + 1e-9
    assert design.timeline.end_time == pytest.approx(spaced, abs=1e-7)
    infimum = qc.saccade(PLANT, 0, 2).end_time  # (2, -1, 1): the merged limit, cap broken
    assert design.timeline.end_time > infimum


def brute_force_earliest(plant, move, lower, upper, horizon, max_switches, max_events=4):
    """Earliest last switch over every pattern with at most ``max_switches`` toggles."""
    best = math.inf
    for switches in range(abs(move), max_switches + 1, 2):
        for events in range(3, min(switches, max_events) + 1):
            for pattern in _patterns(move, switches, events, lower, upper):
                solve = _earliest_three if events == 3 else _earliest_four
                best = min(best, solve(plant, pattern, horizon))
    return best


@pytest.mark.slow
def test_min_time_respects_max_switches_and_matches_an_independent_search():
    """Review 2, finding 1: min_time returned the bang-bang command whatever max_switches
    said (36 toggles for max_switches=12) and called it proven."""
    for levels, top in (("actuator", 12), ("pair", 40), ("bounded", 4)):
        design = qc.design_saccade(PLANT, 0, 4, objective="min_time", levels=levels,
                                   max_switches=top)
        assert design.success and design.timeline.n_switches <= top
        assert "is a lower bound" in design.certificate
        assert f"exceed max_switches={top}" in design.certificate
    # 0 -> 1 on levels 0..4 with at most 5 toggles: the bang-bang (4, -4, 1) needs 9
    plant = PLANT.replace(max_level=4)
    design = qc.design_saccade(plant, 0, 1, objective="min_time", levels="actuator",
                               max_switches=5)
    horizon = 2 * math.pi / plant.damped_frequency
    earliest = brute_force_earliest(plant, 1, 0, 4, horizon, 5)
    assert design.timeline.n_switches <= 5
    assert design.timeline.end_time == pytest.approx(earliest, abs=1e-7)
    assert design.optimality == "proven"  # exhaustive within the toggle bound
    unbounded = qc.saccade(plant, 0, 1, objective="min_time", levels="actuator")
    assert unbounded.n_switches == 9 and unbounded.end_time < design.timeline.end_time


def _lp_feasible(plant, move, lower, upper, horizon, step):
    k = int(round(horizon / step))
    u = cp.Variable(k)
    edges = np.arange(k + 1) * step
    e = np.exp(_s(plant) * edges)
    # jumps of a piecewise-constant command u_0..u_{k-1}, starting at 0, ending at `move`
    r_re = e[0].real * u[0] + (e[1:k].real @ (u[1:] - u[:-1])) + e[k].real * (move - u[k - 1])
    r_im = e[0].imag * u[0] + (e[1:k].imag @ (u[1:] - u[:-1])) + e[k].imag * (move - u[k - 1])
    prob = cp.Problem(cp.Minimize(0), [u >= lower, u <= upper, r_re == 0, r_im == 0])
    prob.solve(solver=cp.HIGHS)
    return prob.status == "optimal"


def lp_min_time(plant, move, lower, upper, step=5e-5, top=0.05):
    lo, hi = 0, int(round(top / step))
    while hi - lo > 1:  # feasibility is monotone in the horizon
        mid = (lo + hi) // 2
        lo, hi = (lo, mid) if _lp_feasible(plant, move, lower, upper, mid * step, step) else (mid, hi)
    return hi * step


@pytest.mark.parametrize(("move", "levels"), [(1, "actuator"), (6, "actuator"),
                                              (3, "bounded"), (4, "pair"), (14, "actuator")])
def test_min_time_is_not_beaten_by_a_linear_program(move, levels):
    tl = qc.saccade(PLANT, 0, move, objective="min_time", levels=levels)
    lower, upper = tl.min_level, tl.max_level
    step = 5e-5
    t_lp = lp_min_time(tl.plant, move, lower, upper, step=step)
    assert t_lp >= tl.end_time - 1e-12  # the LP (a subset of commands) cannot do better
    assert t_lp <= tl.end_time + 3 * step  # and it gets close: ours is the optimum
    assert tl.meta["optimality"] == "proven"


def test_min_time_bang_bang_structure():
    tl = qc.saccade(PLANT, 0, 5, objective="min_time", levels="actuator")
    assert tl.levels.tolist() == [16, 0, 5]  # full stroke, let go, target (antagonist-free)
    tl = qc.saccade(PLANT, 0, 5, objective="min_time", levels="pair")
    assert tl.levels.tolist() == [16, -16, 5]  # antagonist braking
    assert max(np.diff(tl.times)) <= math.pi / tl.plant.damped_frequency + 1e-12


@pytest.mark.slow
def test_designs_are_deterministic_in_process_and_across_processes():
    calls = [dict(target_level=7), dict(target_level=2, levels="actuator"),
             dict(target_level=9, objective="min_time", levels="pair"),
             dict(target_level=4, robust="zvd"), dict(target_level=2, max_units_per_instant=1),
             dict(target_level=4, tick_s=1e-3, tolerance=0.01),
             dict(target_level=5, tick_s=1e-5), dict(target_level=3, tick_s=1e-5,
                                                       objective="min_time", levels="actuator")]
    here = [qc.saccade(PLANT, 0, **kw) for kw in calls]
    again = [qc.saccade(PLANT, 0, **kw) for kw in calls]
    assert all(a == b for a, b in zip(here, again, strict=True))
    script = (
        "import json, qcontrol as qc\n"
        f"calls = {calls!r}\n"
        "print(json.dumps([qc.saccade(qc.Plant.thesis(), 0, **kw).to_json() for kw in calls]))\n"
    )
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         check=True).stdout
    assert json.loads(out) == [tl.to_json() for tl in here]
