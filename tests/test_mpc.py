"""The constrained MPC peer (qcontrol.synth.mpc): the QP optimum against independent
solutions (scipy's bounded least squares; the cvxpy state-form problem; python-control's
LQR gain when the bounds are inactive), and the tracker's command properties."""

from __future__ import annotations

import control
import cvxpy as cp
import numpy as np
import pytest
from scipy.optimize import lsq_linear

import qcontrol as qc
from qcontrol.synth import get_method
from qcontrol.synth.bounds import SolverError
from qcontrol.synth.mpc import MpcProblem, mpc
from qcontrol.synth.mpc.tracker import _riccati, _zoh
from qcontrol.synth.pursuit import make_task
from qcontrol.synth.pwm import level_model

P3 = qc.Plant.thesis(order=3)


def _problem(bounds=(0.0, 1.0), horizon=30, weight=1e3):
    system = level_model(P3)
    a, b, c = (np.asarray(m, dtype=float) for m in (system.A, system.B, system.C))
    phi, gamma = _zoh(a, b, 1e-3)
    q = weight * (c.T @ c)
    return MpcProblem(phi, gamma, q, _riccati(phi, gamma, q, 1.0), 1.0, horizon, bounds), c


def _least_squares(qp, x0, x_ref, u_ref):
    """The same cost as one stacked least-squares problem with bounds (scipy, independent)."""
    rows, rhs = [], []
    n, N = qp.n, qp.horizon
    for j in range(N):
        weight = qp.terminal if j == N - 1 else qp.q_state
        values, vectors = np.linalg.eigh(weight)
        root = np.sqrt(np.clip(values, 0, None))[:, None] * vectors.T
        rows.append(root @ qp.forced[j * n:(j + 1) * n])
        rhs.append(root @ (x_ref[j] - qp.free[j * n:(j + 1) * n] @ x0))
    rows.append(np.sqrt(qp.weight_input) * np.eye(N))
    rhs.append(np.sqrt(qp.weight_input) * u_ref)
    fit = lsq_linear(np.vstack(rows), np.concatenate(rhs), bounds=qp.bounds, tol=1e-14,
                     method="bvls")
    return fit.x


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_qp_optimum_matches_scipy_and_cvxpy(seed):
    qp, c = _problem()
    rng = np.random.default_rng(seed)
    x0 = rng.normal(0.5, 0.5, 3) * np.array([1.0, 1.0, 30.0])
    x_ref = np.outer(np.linspace(0.2, 1.1, qp.horizon), [1.0, 1.0, 0.0])  # bound active near 1
    u_ref = np.linspace(0.2, 1.1, qp.horizon)
    u, status = qp.solve(x0, x_ref, u_ref)
    assert status == "Solved"
    assert np.all(u >= -1e-7) and np.all(u <= 1 + 1e-7)
    expected = _least_squares(qp, x0, x_ref, u_ref)
    assert np.max(np.abs(u - expected)) < 1e-5
    problem, var, (p_x0, p_xref, p_uref) = qp.cvxpy_problem()
    p_x0.value, p_xref.value, p_uref.value = x0, x_ref, u_ref
    problem.solve(solver=cp.CLARABEL)
    assert np.max(np.abs(var.value - u)) < 1e-5
    assert (np.abs(expected - 1) < 1e-9).any() or (np.abs(expected) < 1e-9).any()  # a bound binds


def test_without_active_bounds_the_first_move_is_the_lqr_feedback():
    qp, _ = _problem(bounds=(-1e3, 1e3))
    system = control.sample_system(level_model(P3), 1e-3, method="zoh")
    gain, _, _ = control.dlqr(system, qp.q_state, np.array([[1.0]]))
    x0 = np.array([0.3, 0.2, -4.0])
    u, _ = qp.solve(x0, np.zeros((qp.horizon, 3)), np.zeros(qp.horizon))
    assert u[0] == pytest.approx(float(-(gain @ x0).item()), rel=1e-6)


def test_tracker_command_is_on_the_sample_grid_within_the_increment_and_deterministic(capfd):
    task = make_task(P3, "half_sine", duration_s=0.15, amplitude=0.9)
    for quantizer in ("nearest", "sigma_delta"):
        first = get_method("mpc")(P3, task, quantizer=quantizer)
        again = get_method("mpc")(P3, task, quantizer=quantizer)
        assert np.array_equal(first.times, again.times)
        assert np.array_equal(first.deltas, again.deltas)
        assert set(np.unique(first.levels).tolist()) <= {0, 1}
        ticks = first.times / 1e-3
        assert np.allclose(ticks, np.round(ticks), atol=1e-9)  # one level per 1 ms sample
        timing = first.meta["solve_time_s"]
        assert 0 < timing["median"] <= timing["max"]
    out, _ = capfd.readouterr()
    assert out == ""


def test_sigma_delta_and_nearest_differ_and_track():
    task = make_task(P3, "ramp", duration_s=0.2)
    start = 0.0
    rms = {}
    for quantizer in ("nearest", "sigma_delta"):
        tl = mpc(P3, task.profile, quantizer=quantizer)
        rms[quantizer] = qc.metrics.rms_error(P3, tl, lambda t: start + task.profile(t), (0, 0.2))
    assert rms["nearest"] != rms["sigma_delta"]
    assert max(rms.values()) < 0.02  # it tracks a 0.64 deg ramp


def test_solver_failure_names_the_task_sample_and_status(monkeypatch):
    task = make_task(P3, "ramp", duration_s=0.05)
    monkeypatch.setattr(MpcProblem, "solve", lambda self, *a: (np.zeros(self.horizon),
                                                                 "MaxIterations"))
    with pytest.raises(SolverError, match=r"MPC sample 0 \(t = 0.0000 s\) for 'ramp 50 ms': "
                                          r"CLARABEL stopped with status MaxIterations"):
        get_method("mpc")(P3, task)


def test_options_are_declared_once():
    method = get_method("mpc")
    names = [o.name for o in method.options]
    assert names == ["sample_rate_hz", "horizon", "weight_position", "weight_input",
                     "quantizer", "settle_level"]
    with pytest.raises(ValueError, match="quantizer"):
        method.resolve_options({"quantizer": "pwm"}, where="methods[0]")
