"""Jointly optimised pursuit timings on IPOPT (``rms_solver="ipopt"``; issue 13, items 4–5).

The optimum is checked against an independent optimiser (scipy SLSQP on the analytic
gradient, same problem) and by perturbation: the objective, recomputed with the numpy
closed form (:func:`qcontrol.simulate`), grows under every small feasible move of the
instants.  Deterministic, silent, clear errors.
"""

from __future__ import annotations

import numpy as np
import pytest

import qcontrol as qc
from qcontrol.synth.pursuit import PursuitOptions, make_task
from qcontrol.synth.pursuit.design import design_task
from qcontrol.synth.pursuit.optimise import _samples, optimise_timings

P = qc.Plant.thesis()
P3 = qc.Plant.thesis(order=3)
WANT = qc.Timeline(times=[0.0, 0.01, 0.02, 0.027], deltas=[1, -1, 1, -1])


def mse(plant, times, reference):
    """The objective (0.5 ms midpoints) from the numpy closed form, independently."""
    samples = _samples((0.0, 0.06), 5e-4)
    tl = qc.Timeline(times=times, deltas=WANT.deltas)
    return float(np.mean((qc.simulate(plant, tl, samples) - reference(samples)) ** 2))


def test_ipopt_matches_slsqp_and_no_perturbation_improves():
    reference = lambda t: qc.simulate(P, WANT, t) + 0.02 * np.sin(60 * t)  # noqa: E731
    args = (P, np.array([0.0, 0.004, 0.018, 0.03]), WANT.deltas, 0, reference, (0.0, 0.06))
    ipopt = optimise_timings(*args, bounds=(0.0, 0.05), solver="ipopt")
    slsqp = optimise_timings(*args, bounds=(0.0, 0.05), solver="slsqp")
    assert ipopt.message == "Solve_Succeeded"
    assert ipopt.rms_after < 0.5 * ipopt.rms_before
    assert ipopt.rms_after == pytest.approx(slsqp.rms_after, abs=1e-9)
    np.testing.assert_allclose(ipopt.times, slsqp.times, atol=1e-6)
    best = mse(P, ipopt.times, reference)
    rng = np.random.default_rng(5)
    for move in [*np.vstack([np.eye(4), -np.eye(4)]) * 1e-6, *rng.uniform(-1e-5, 1e-5, (30, 4))]:
        times = np.clip(ipopt.times + move, 0.0, 0.05)
        if np.all(np.diff(times) > 0):
            assert mse(P, times, reference) >= best - 1e-15, move


def test_ipopt_is_deterministic_and_silent(capfd):
    reference = lambda t: qc.simulate(P3, WANT, t)  # noqa: E731
    args = (P3, np.array([0.0, 0.004, 0.018, 0.03]), WANT.deltas, 0, reference, (0.0, 0.06))
    first = optimise_timings(*args, bounds=(0.0, 0.05), solver="ipopt")
    second = optimise_timings(*args, bounds=(0.0, 0.05), solver="ipopt")
    out, err = capfd.readouterr()
    assert out == "" and "Ipopt" not in err
    assert first.times.tobytes() == second.times.tobytes()
    np.testing.assert_allclose(first.times, WANT.times, atol=1e-7)  # the exact answer


def test_solver_errors_are_clear():
    reference = lambda t: np.zeros_like(t)  # noqa: E731
    with pytest.raises(ValueError, match=r"solver='cg' must be one of 'slsqp', 'ipopt'"):
        optimise_timings(P, np.array([0.0, 0.01]), np.array([1, -1]), 0, reference,
                         (0.0, 0.05), bounds=(0.0, 0.05), solver="cg")
    table = P.replace(level_angles_deg=tuple(0.6407 * k for k in range(17)))
    with pytest.raises(ValueError, match="solver='ipopt' needs a linear angle map"):
        optimise_timings(table, np.array([0.0, 0.01]), np.array([1, -1]), 0, reference,
                         (0.0, 0.05), bounds=(0.0, 0.05), solver="ipopt")
    with pytest.raises(ValueError, match="rms_solver"):
        PursuitOptions(rms_solver="newton")


@pytest.mark.slow
def test_table13_test2_ipopt_reaches_the_slsqp_optimum_with_its_constraints():
    task = make_task(P3, "half_triangle", duration_s=0.36, pulses=20)
    designs = {s: design_task(P3, task, PursuitOptions(objective="rms", rms_solver=s,
                                                        min_on_time_s=0.9e-3))
               for s in ("slsqp", "ipopt")}
    meta = {s: d.timeline.meta for s, d in designs.items()}
    assert meta["ipopt"]["optimiser"] == "ipopt"
    assert meta["ipopt"]["rms_optimised_deg"] == pytest.approx(meta["slsqp"]["rms_optimised_deg"],
                                                               rel=1e-6)
    assert meta["ipopt"]["rms_optimised_deg"] < 0.3 * meta["ipopt"]["rms_targets_deg"]
    window = task.window
    rms = qc.metrics.rms_error(P3, designs["ipopt"].timeline,
                               lambda t: task.profile(t), window=(window.start, window.end))
    assert rms == pytest.approx(meta["ipopt"]["rms_optimised_deg"], rel=1e-9)


def test_slsqp_runs_its_products_on_one_blas_thread(monkeypatch):
    """SLSQP's many small products lose to BLAS thread hand-offs (7-10x on 2 cores): the
    optimiser holds BLAS at one thread while it runs, and gives the threads back after."""
    from threadpoolctl import threadpool_info, threadpool_limits

    import qcontrol.synth.pursuit.optimise as optimise

    seen = []
    real = optimise.minimize

    def spy(*args, **kwargs):
        seen.append({pool["num_threads"] for pool in threadpool_info() if pool["user_api"] == "blas"})
        return real(*args, **kwargs)

    monkeypatch.setattr(optimise, "minimize", spy)
    reference = lambda t: qc.simulate(P, WANT, t) + 0.02 * np.sin(60 * t)  # noqa: E731
    def blas_threads():
        return sorted(pool["num_threads"] for pool in threadpool_info() if pool["user_api"] == "blas")

    with threadpool_limits(limits=2, user_api="blas"):  # as outside the tests (conftest pins 1)
        before = blas_threads()
        optimise_timings(P, np.array([0.0, 0.004, 0.018, 0.03]), WANT.deltas, 0, reference,
                         (0.0, 0.06), bounds=(0.0, 0.05), solver="slsqp")
        after = blas_threads()
    assert 2 in before   # some BLAS did run on two threads, or the test shows nothing
    assert seen == [{1}] and after == before
