"""The pursuit limit (qcontrol.synth.bounds): a certified lower bound on the RMS error.

Checked against: every method of the shipped Table 13 / Fig 73 scenarios (slow), random
quantized commands, an independent SLSQP solution of a tiny instance built from the
impulse response (not the sparse state recursion), real ZOH commands found by bounded
least squares (the bound is tight, not vacuous), refinement, and the switch budget.
"""

from __future__ import annotations

import cvxpy as cp
import numpy as np
import pytest
from scipy.linalg import expm
from scipy.optimize import minimize

import qcontrol as qc
from qcontrol.synth.bounds import SolverError, pursuit_limit
from qcontrol.synth.pursuit import make_task
from qcontrol.synth.pwm import level_model

P3 = qc.Plant.thesis(order=3)


def _rms(plant, timeline, task, sample_period=1e-4):
    start = float(plant.angle_of_level(task.start_level))
    return qc.metrics.rms_error(plant, timeline, lambda t: start + task.profile(t),
                                (task.window.start, task.window.end),
                                sample_period=sample_period)


@pytest.fixture(scope="module")
def short_task():
    return make_task(P3, "half_sine", duration_s=0.08, amplitude=1.0)


@pytest.fixture(scope="module")
def short_limit(short_task):
    return pursuit_limit(P3, short_task)


def test_random_quantized_commands_are_never_below_the_limit(short_task, short_limit):
    rng = np.random.default_rng(7)
    for _ in range(30):
        count = int(rng.integers(1, 40))
        times = np.sort(rng.uniform(0.0, short_task.duration, count))
        levels = np.arange(1, count + 1) % 2  # 0 -> 1 -> 0 ... at arbitrary instants
        deltas = np.diff(np.concatenate(([0], levels)))
        tl = qc.Timeline(times=times, deltas=deltas, initial_level=0)
        assert _rms(P3, tl, short_task) >= short_limit.rms_deg


def test_the_methods_on_a_short_task_are_above_the_limit(short_task, short_limit):
    from qcontrol.synth import get_method

    for name, options in (("pwm_lqr", {}), ("mpc", {}), ("mpc", {"quantizer": "sigma_delta"}),
                          ("pwm_open_loop", {"pulses": 3}), ("pursuit", {"pulses": 3}),
                          ("pursuit", {"pulses": 3, "objective": "rms"})):
        tl = get_method(name)(P3, short_task, **options)
        assert _rms(P3, tl, short_task) >= short_limit.rms_deg, (name, options)


@pytest.mark.slow
def test_bound_is_tight_a_real_zoh_command_comes_within_a_thousandth(short_task, short_limit):
    """Piecewise-constant inputs on a 50 µs grid, optimised by scipy's L-BFGS-B on the
    dense response matrix built from the ZOH step response (independent of the SOCP's
    moments, remainder and solver): an achievable real-valued command, so its RMS is >=
    the bound; and it comes within 0.1 % of it (the bound is tight, not vacuous)."""
    system = level_model(P3)
    a, b, c = (np.asarray(m, dtype=float) for m in (system.A, system.B, system.C))
    samples = (np.arange(800) + 0.5) * 1e-4
    h = 5e-5  # the samples (odd multiples of 50 µs) are on the grid
    count = int(round(samples[-1] / h))
    block = np.zeros((4, 4))
    block[:3, :3], block[:3, 3:] = a, b
    full = expm(block * h)
    phi, gamma = full[:3, :3], full[:3, 3]
    response = np.zeros(count + 1)  # step response y(j h) of a unit ZOH input
    x = np.zeros(3)
    for j in range(count):
        x = phi @ x + gamma
        response[j + 1] = (c @ x).item()
    steps = np.round(samples / h).astype(int)
    matrix = np.zeros((samples.size, count))
    for i, s in enumerate(steps):  # input k held on [k h, (k+1) h)
        k = np.arange(s)
        matrix[i, :s] = response[s - k] - response[s - k - 1]
    target = np.asarray(short_task.profile(samples)) / P3.degrees_per_level

    def cost(u):
        residual = matrix @ u - target
        return residual @ residual, 2.0 * matrix.T @ residual

    fit = minimize(cost, np.full(count, 0.5), jac=True, method="L-BFGS-B",
                   bounds=[(0.0, 1.0)] * count,
                   options={"maxiter": 20000, "ftol": 1e-15, "gtol": 1e-12})
    achievable = P3.degrees_per_level * np.sqrt(np.mean((matrix @ fit.x - target) ** 2))
    assert achievable >= short_limit.rms_deg
    assert achievable <= 1.001 * short_limit.rms_deg


@pytest.mark.slow
def test_refinement_converges_from_below(short_task, short_limit):
    finer = pursuit_limit(P3, short_task, refine=2)
    assert short_limit.rms_deg <= finer.rms_deg <= finer.relaxed_rms_deg
    assert finer.max_remainder_level == pytest.approx(short_limit.max_remainder_level / 4, rel=0.02)
    assert finer.relaxed_rms_deg == pytest.approx(short_limit.relaxed_rms_deg, rel=1e-4)


def test_tiny_instance_matches_an_independent_slsqp_solution():
    """3 samples, 3 intervals (5, 10, 10 ms): the same relaxation written with the impulse
    response ``g(L) a − g'(L) b`` (expm, not the sparse state recursion) and the remainder
    as a direct sum (not the per-mode recursion), solved by SCS and by SLSQP."""
    plant = qc.Plant.thesis()
    task = make_task(plant, "ramp", duration_s=0.03, amplitude=0.8)
    limit = pursuit_limit(plant, task, sample_period=0.01)
    system = level_model(plant)
    a, b, c = (np.asarray(m, dtype=float) for m in (system.A, system.B, system.C))
    nodes = np.array([0.0, 0.005, 0.015, 0.025])
    samples = nodes[1:]
    h = np.diff(nodes)

    def g(t, order=0):
        return (c @ np.linalg.matrix_power(a, order) @ expm(a * t) @ b).item()

    poles, vectors = np.linalg.eig(a)
    residues = (c @ vectors).ravel() * (np.linalg.inv(vectors) @ b).ravel()
    def envelope(lam):  # ≥ |g''(lam)|
        return float(np.sum(np.abs(residues) * np.abs(poles) ** 2 * np.exp(poles.real * lam)))

    eps = np.array([sum(h[k] ** 3 / 6 * envelope(t - nodes[k + 1]) for k in range(i + 1))
                    for i, t in enumerate(samples)])
    ref = np.asarray(task.profile(samples)) / plant.degrees_per_level
    weights = np.array([[[g(t - nodes[k]) * h[k], -g(t - nodes[k], 1) * h[k] ** 2]
                         if k <= i else [0.0, 0.0] for k in range(3)]
                        for i, t in enumerate(samples)])

    def objective(z):
        y = weights[:, :, 0] @ z[:3] + weights[:, :, 1] @ z[3:6]
        return 1e6 * np.mean((y + z[6:] - ref) ** 2)

    # the same relaxation written independently, solved by SCS (first-order, not Clarabel)
    alpha, beta, slack = cp.Variable(3), cp.Variable(3), cp.Variable(3)
    small = cp.Problem(cp.Minimize(1e6 * cp.sum_squares(weights[:, :, 0] @ alpha
                                                        + weights[:, :, 1] @ beta + slack - ref) / 3),
                       [alpha >= 0, alpha <= 1, cp.square(alpha) / 2 <= beta,
                        cp.square(alpha) / 2 <= alpha - beta, cp.abs(slack) <= eps])
    small.solve(solver=cp.SCS, eps=1e-10, max_iters=200000)
    independent = plant.degrees_per_level * np.sqrt(small.value) / 1e3
    assert limit.intervals == 3 and limit.samples == 3
    assert limit.max_remainder_level == pytest.approx(float(eps.max()), rel=1e-9)
    assert limit.rms_deg == pytest.approx(independent, rel=1e-6)
    # and a local solver from several starts (SLSQP) lands there too, to its tolerance
    cons = [{"type": "ineq", "fun": lambda z: z[3:6] - z[:3] ** 2 / 2},
            {"type": "ineq", "fun": lambda z: z[:3] - z[:3] ** 2 / 2 - z[3:6]}]
    bounds = [(0, 1)] * 3 + [(0, 0.5)] * 3 + [(-e, e) for e in eps]
    rng = np.random.default_rng(0)
    best = min((minimize(objective, np.r_[rng.uniform(0, 1, 3), rng.uniform(0, 0.5, 3), np.zeros(3)],
                         method="SLSQP", bounds=bounds, constraints=cons,
                         options={"ftol": 1e-14, "maxiter": 1000}) for _ in range(5)),
               key=lambda res: res.fun)
    assert plant.degrees_per_level * np.sqrt(best.fun) / 1e3 == pytest.approx(limit.rms_deg, rel=1e-3)


@pytest.mark.slow
def test_switch_budget_is_a_valid_and_tighter_bound(short_task, short_limit):
    one = pursuit_limit(P3, short_task, max_switches=1)
    two = pursuit_limit(P3, short_task, max_switches=2)
    assert short_limit.rms_deg < two.rms_deg < one.rms_deg
    hold = qc.Timeline(times=[], deltas=[], initial_level=0)               # 0 switches
    step = qc.Timeline(times=[0.01], deltas=[1], initial_level=0)          # 1 switch
    pulse = qc.Timeline(times=[0.0, 0.05], deltas=[1, -1], initial_level=0)  # 2 switches
    assert _rms(P3, hold, short_task) >= one.rms_deg
    assert _rms(P3, step, short_task) >= one.rms_deg
    assert _rms(P3, pulse, short_task) >= two.rms_deg
    # a budget at least the relaxed optimum's total variation changes nothing
    loose = pursuit_limit(P3, short_task, max_switches=int(np.ceil(short_limit.input_total_variation)) + 1)
    assert loose.rms_deg == pytest.approx(short_limit.rms_deg, rel=1e-4)


def test_solver_failure_names_the_task_and_the_status(short_task):
    with pytest.raises(SolverError, match=r"pursuit limit for 'half_sine 80 ms': CLARABEL "
                                          r"stopped with status \S+"):
        pursuit_limit(P3, short_task, max_iterations=1)


def test_deterministic_and_silent(short_task, short_limit, capfd):
    again = pursuit_limit(P3, short_task)
    assert again.rms_deg == short_limit.rms_deg
    out, _ = capfd.readouterr()
    assert out == ""


def test_refuses_level_tables_bad_bounds_and_an_empty_budget(short_task):
    table = P3.replace(level_angles_deg=tuple(0.6407 * k for k in range(17)))
    with pytest.raises(ValueError, match="level_angles_deg"):
        pursuit_limit(table, short_task)
    with pytest.raises(ValueError, match=r"bounds=\(1, 1\)"):
        pursuit_limit(P3, short_task, bounds=(1, 1))
    with pytest.raises(ValueError, match="max_switches=0 must be >= 1"):
        pursuit_limit(P3, short_task, max_switches=0)


def test_wider_bounds_give_a_lower_limit(short_task, short_limit):
    wide = pursuit_limit(P3, short_task, bounds=(0, 2))
    assert wide.rms_deg < short_limit.rms_deg


@pytest.mark.slow
@pytest.mark.parametrize("name", ["table13_test1", "table13_test2", "table13_test3",
                                  "table13_test4", "fig73_slow_ramp"])
def test_limit_is_below_every_method_of_the_shipped_scenarios(name):
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "scenarios" / f"{name}.yaml"
    result = qc.run_scenario(qc.load_scenario(path))
    (entry,) = result.limits
    assert entry.success
    methods = [r for r in result.results if r.success]
    assert {r.method_name for r in methods} >= {"pursuit", "pwm_lqr", "mpc"}
    for r in methods:
        assert r.metrics["rms_error_deg"] >= entry.limit.rms_deg, r.method
        assert r.metrics["rms_over_limit"] >= 1.0
        assert r.metrics["rms_over_limit"] == pytest.approx(
            r.metrics["rms_error_deg"] / entry.limit.rms_deg)
    text = result.to_text()
    assert "limit: any command in the level bounds" in text and "RMS / limit" in text
    mpc_rows = [r for r in methods if r.method_name == "mpc"]
    assert all(r.metrics["solve_ms_per_sample"] > 0 for r in mpc_rows)
