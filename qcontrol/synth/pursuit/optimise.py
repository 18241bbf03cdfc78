"""Beyond the thesis: all switch instants of a tracking command optimised jointly.

Algorithm 1 places each OFF instant greedily so that the response *hits* the next
target (eq 59 at ``t_on,j+1``); between targets the error is free.  Here the switch
*pattern* (the sequence of level changes, so eq 47's bounds) is kept and every instant
is moved together to minimise the mean squared error over the exposure window

``J(t) = (1/N) Σ_s (θ(t_s; t) − θ_d(t_s))²``

on the *evaluation* model (the full third-order plant if that is what is given, so no
lag compensation is needed).  Samples ``t_s`` are the midpoints used by
:func:`qcontrol.metrics.rms_error`.  The gradient is exact: a switch ``Aᵢ`` at ``tᵢ``
moves the response by ``∂θ(t)/∂tᵢ = −Aᵢ Ψ g(t − tᵢ)``, ``g`` the unit impulse response
(derivative of the step response of :meth:`Plant.modes`).  Ordering ``tᵢ ≤ tᵢ₊₁`` and
the bounds are linear constraints for :func:`scipy.optimize.minimize` (SLSQP), warm
started from Algorithm 1.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize
from threadpoolctl import threadpool_limits

from qcontrol.plant import Plant
from qcontrol.simulate import Response

__all__ = ["SOLVERS", "RmsOptimum", "optimise_timings", "snap_coincident"]

#: the optimisers of :func:`optimise_timings`
SOLVERS = ("slsqp", "ipopt")

_MS = 1e-3  # decision variables in milliseconds (well scaled for SLSQP)


@dataclass(frozen=True)
class RmsOptimum:
    """Result of :func:`optimise_timings`.

    ``times`` are the optimised instants (the warm start if the optimiser did not
    improve); ``rms_before`` / ``rms_after`` the RMS errors (degrees) of the warm start
    and of ``times``; ``success`` and ``message`` come from the optimiser.

    Examples
    --------
    >>> import numpy as np
    >>> from qcontrol.synth.pursuit.optimise import RmsOptimum
    >>> res = RmsOptimum(np.array([0.0, 0.0102]), rms_before=0.04, rms_after=0.01, success=True,
    ...                  message="Optimization terminated successfully", iterations=12)
    >>> round(res.gain, 6)          # 1 - 0.01/0.04: three quarters of the RMS error removed
    0.75
    """

    times: np.ndarray
    rms_before: float
    rms_after: float
    success: bool
    message: str
    iterations: int

    @property
    def gain(self) -> float:
        """Relative RMS reduction ``1 − after/before`` (0 if nothing improved)."""
        return 1.0 - self.rms_after / self.rms_before if self.rms_before > 0 else 0.0


class _Step:
    """Stand-in command ``(times, deltas, initial_level)`` for :class:`Response`."""

    def __init__(self, times: np.ndarray, deltas: np.ndarray, initial_level: int) -> None:
        self.times = times
        self.deltas = deltas
        self.initial_level = initial_level


def _samples(window: tuple[float, float], sample_period: float) -> np.ndarray:
    t0, t1 = window
    n = max(1, int(round((t1 - t0) / sample_period)))
    return t0 + (np.arange(n) + 0.5) * (t1 - t0) / n  # the midpoints of metrics.rms_error


def optimise_timings(
    plant: Plant,
    times: np.ndarray,
    deltas: np.ndarray,
    initial_level: int,
    reference: Callable[[np.ndarray], np.ndarray],
    window: tuple[float, float],
    *,
    bounds: tuple[float, float],
    min_on_time: float = 0.0,
    hold_levels: Sequence[int] | None = None,
    closing_switch: float | None = None,
    sample_period: float = 5e-4,
    report_period: float = 1e-4,
    max_iterations: int = 400,
    solver: str = "slsqp",
) -> RmsOptimum:
    """Minimise the RMS tracking error over ``window`` by moving all switch instants.

    Parameters
    ----------
    plant : Plant
        Evaluation model (any order; its level table, if any, is honoured).
    times, deltas : ndarray
        Warm start (Algorithm 1) and the switch pattern that is kept.
    initial_level : int
        Level before the first switch.
    reference : callable
        Desired absolute angle ``t -> degrees``.
    window : (float, float)
        RMS window (the exposure).
    bounds : (float, float)
        Every instant stays in ``[lo, hi]``; instants keep their order.
    min_on_time : float
        Every stay on a level of ``hold_levels`` (between consecutive instants) lasts at
        least this long (s), as in the warm start.
    hold_levels : sequence of int, optional
        Levels whose stays one unit serves alone
        (:func:`~qcontrol.synth.pursuit.tracking.constrained_sides`); default: the level
        of larger ``|level|`` reached (the unit's ON level).
    closing_switch : float, optional
        A switch that follows the pattern at this instant (the tail's ON): a final stay
        on a ``hold_levels`` level then also lasts ``min_on_time`` (the last instant
        stays ``min_on_time`` before it).
    sample_period : float
        Sampling of the objective (0.5 ms: well below the 11–16 Hz dynamics, and 5x
        cheaper per iteration than the metric's 0.1 ms).
    report_period : float
        Sampling of the reported ``rms_before`` / ``rms_after`` (that of
        :func:`qcontrol.metrics.rms_error`).
    solver : {"slsqp", "ipopt"}
        :func:`scipy.optimize.minimize` (SLSQP, the analytic gradient above) or IPOPT
        through CasADi (:mod:`qcontrol.synth.nlp`: the closed form written symbolically,
        exact gradient and Hessian; needs a linear angle map ``Θ = Ψ p``).  Same problem,
        same constraints, same warm start.

    Examples
    --------
    >>> import numpy as np, qcontrol as qc
    >>> from qcontrol.synth.pursuit.optimise import optimise_timings
    >>> p = qc.Plant.thesis()
    >>> want = qc.Timeline(times=[0.0, 0.01], deltas=[1, -1])
    >>> ref = lambda t: qc.simulate(p, want, t)
    >>> res = optimise_timings(p, np.array([0.0, 0.004]), np.array([1, -1]), 0, ref,
    ...                        (0.0, 0.05), bounds=(0.0, 0.05))
    >>> bool(res.rms_after < 1e-6 < res.rms_before), np.round(res.times, 6).tolist()
    (True, [0.0, 0.01])
    """
    if solver not in SOLVERS:
        raise ValueError(f"{solver=} must be one of {', '.join(map(repr, SOLVERS))}")
    times = np.asarray(times, dtype=float)
    deltas = np.asarray(deltas, dtype=float)
    samples = _samples(window, sample_period)
    desired = np.asarray(reference(samples), dtype=float)
    fine = _samples(window, report_period)
    fine_desired = np.asarray(reference(fine), dtype=float)
    modes = plant.modes()
    lo, hi = bounds

    def errors(t: np.ndarray) -> tuple[np.ndarray, Response]:
        response = Response(plant, _Step(t, deltas, initial_level))
        return response.angle(samples) - desired, response

    def rms(t: np.ndarray) -> float:
        response = Response(plant, _Step(t, deltas, initial_level))
        return float(np.sqrt(np.mean((response.angle(fine) - fine_desired) ** 2)))

    def objective(u: np.ndarray) -> tuple[float, np.ndarray]:
        t = np.sort(u * _MS)  # SLSQP may step marginally out of order; the pattern is kept
        error, response = errors(t)
        lag = samples[:, None] - t[None, :]
        after = lag > 0
        safe = np.where(after, lag, 0.0)
        impulse = np.zeros_like(lag)
        for mode in modes:
            impulse += (mode.coefficient * mode.pole * np.exp(mode.pole * safe)).real
        impulse = np.where(after, impulse, 0.0)  # g(t − tᵢ), unit impulse response
        slope = plant.angle_slope(response.levels(samples))
        sensitivity = -(slope * error)[:, None] * impulse * deltas[None, :]
        value = float(np.mean(error**2))
        gradient = 2.0 * sensitivity.mean(axis=0) * _MS
        return value / scale, gradient / scale

    start_error, _ = errors(times)
    scale = max(float(np.mean(start_error**2)), 1e-24)
    rms_before = rms(times)
    n = times.size
    order = np.zeros((max(n - 1, 0), n))
    order[np.arange(n - 1), np.arange(n - 1)] = -1.0
    order[np.arange(n - 1), np.arange(1, n)] = 1.0
    levels = np.rint(initial_level + np.cumsum(deltas)).astype(int)
    if hold_levels is None:
        hold_levels = [max(set(levels.tolist()) | {initial_level}, key=abs)]  # the ON level
    held = np.isin(levels, list(hold_levels))
    floor = np.where(held[:-1], min_on_time / _MS, 0.0)
    constraints = ([{"type": "ineq", "fun": lambda u: order @ u - floor, "jac": lambda u: order}]
                   if n > 1 else [])
    upper = np.full(n, hi)
    if closing_switch is not None and n and held[-1]:  # the final stay ends at closing_switch
        upper[-1] = min(hi, closing_switch - min_on_time)
    if solver == "ipopt":
        best, status, iterations = _ipopt(plant, times, deltas, initial_level, samples, desired,
                                          scale, (lo, upper), floor, max_iterations)
        rms_after = rms(best)
        if not rms_after <= rms_before:
            best, rms_after = times, rms_before
        return RmsOptimum(best, rms_before, rms_after, True, status, iterations)
    # one BLAS thread: SLSQP's many small products lose to thread hand-offs; with OpenBLAS's
    # default two threads this design took 4.0-6.7 s instead of 0.44-0.59 s on 2 cores
    with threadpool_limits(limits=1, user_api="blas"):
        result = minimize(
            objective,
            np.clip(times, lo, upper) / _MS,
            jac=True,
            method="SLSQP",
            bounds=[(lo / _MS, u / _MS) for u in upper.tolist()],
            constraints=constraints,
            options={"maxiter": max_iterations, "ftol": 1e-12},
        )
    best = np.clip(np.sort(result.x * _MS), lo, upper)
    rms_after = rms(best)
    if not rms_after <= rms_before:  # never return something worse than the warm start
        best, rms_after = times, rms_before
    return RmsOptimum(best, rms_before, rms_after, bool(result.success), str(result.message),
                      int(result.nit))


def _ipopt(plant: Plant, times: np.ndarray, deltas: np.ndarray, initial_level: int,
           samples: np.ndarray, desired: np.ndarray, scale: float,
           bounds: tuple[float, np.ndarray], floor: np.ndarray, max_iterations: int
           ) -> tuple[np.ndarray, str, int]:
    """The same problem on IPOPT: instants in ms, ``J/scale``, ordering with floors."""
    import casadi as ca

    from qcontrol.synth.nlp import solve_nlp, step_response_expression

    if plant.level_angles_deg is not None:
        raise ValueError("solver='ipopt' needs a linear angle map (Θ = Ψ p, eq 36); this "
                         "plant has a level-angle table: use solver='slsqp'")
    n = times.size
    lo, upper = bounds
    u = ca.MX.sym("u", n)  # instants in milliseconds
    lags = ca.DM(samples) @ ca.DM.ones(1, n) - ca.DM.ones(samples.size, 1) @ (u * _MS).T
    level = float(initial_level) + step_response_expression(plant, lags) @ ca.DM(deltas)
    error = plant.degrees_per_level * level - ca.DM(desired)
    objective = ca.sumsqr(error) / samples.size / scale
    gaps = u[1:] - u[:-1] if n > 1 else ca.MX(0, 1)
    solution = solve_nlp(
        f"jointly optimised pursuit timings ({n} instants)", u, objective, gaps,
        x0=np.clip(times, lo, upper) / _MS, lbx=np.full(n, lo / _MS), ubx=upper / _MS,
        lbg=np.asarray(floor, dtype=float), ubg=np.full(max(n - 1, 0), np.inf),
        options={"ipopt.max_iter": max_iterations, "ipopt.tol": 1e-12})
    return np.clip(np.sort(solution.x * _MS), lo, upper), solution.status, solution.iterations


def snap_coincident(times: np.ndarray, tolerance: float = 1e-9) -> np.ndarray:
    """Put instants closer than ``tolerance`` on the same value (they then merge).

    Examples
    --------
    >>> import numpy as np
    >>> from qcontrol.synth.pursuit.optimise import snap_coincident
    >>> snap_coincident(np.array([0.0, 0.01, 0.01 + 1e-12, 0.02])).tolist()
    [0.0, 0.01, 0.01, 0.02]
    """
    out = np.asarray(times, dtype=float).copy()
    for i in range(1, out.size):
        if out[i] - out[i - 1] < tolerance:
            out[i] = out[i - 1]
    return out
