"""The pursuit limit: a certified lower bound on the RMS error of every bounded command.

For a pursuit task (plant, profile, window, level bounds ``[lo, hi]``, start level) the
metric :func:`qcontrol.metrics.rms_error` samples the error ``θ(t_i) − θ_ref(t_i)`` at
the ``N`` midpoints ``t_i`` of the window (0.1 ms apart by default).  This module
computes a number ``L`` with

    ``rms_error(plant, command, reference, window) ≥ L``

for **every** command whose level stays in ``[lo, hi]`` — integer levels with arbitrary
switch instants, PWM at any resolution, or any measurable real-valued input — starting at
rest on the start level at ``t = 0`` (the pursuit task's definition).

Why it is a lower bound (the relaxation, exact up to a bounded remainder)
------------------------------------------------------------------------
Write the input as ``u = lo + w v`` (``w = hi − lo``, ``v(t) ∈ [0, 1]`` measurable) and
cut ``[0, t_last]`` into intervals ``I_k = [τ_k, τ_k + h_k]`` whose nodes include every
sample instant ``t_i``.  On ``I_k`` the input enters only through its *moments*
``a_k = ∫ v dσ`` and ``b_k = ∫ σ v dσ`` (``σ`` the time into the interval) plus a
remainder:

* the set of ``(a_k, b_k)`` reachable by ``v ∈ [0, 1]`` is **exactly**
  ``0 ≤ a_k ≤ h_k``, ``a_k²/2 ≤ b_k ≤ h_k a_k − a_k²/2`` (bathtub principle: for a given
  ``∫ v`` the first moment is smallest with ``v = 1`` at the start and largest with
  ``v = 1`` at the end, and everything between is reachable) — two rotated second-order
  cones per interval;
* interval ``k``'s contribution to the output at ``t_i`` is
  ``w ∫ g(L − σ) v(σ) dσ`` with ``g`` the impulse response of the level model and
  ``L = t_i − τ_k``; Taylor's theorem gives ``w [g(L) a_k − g'(L) b_k + R_ik]`` with
  ``|R_ik| ≤ h_k³/6 · max |g''|`` over the interval.  ``|g''(λ)|`` is bounded by the
  decaying envelope ``E(λ) = Σ_m |c_m| |p_m|² e^{Re(p_m) λ}`` of its modal sum (poles
  ``p_m``, residues ``c_m``), so ``|Σ_k R_ik| ≤ ε_i`` with
  ``ε_i = w/6 Σ_k h_k³ E(t_i − τ_k − h_k)`` (computed exactly by a recursion per mode).

``g(L) a − g'(L) b`` is what the state-space model ``x_{k+1} = e^{A h} x_k + lo Γ +
w e^{A h}(B a_k − A B b_k)`` gives at the nodes, so the convex program

    minimise ``(1/N) Σ_i (Ψ (C x_{k_i} + r_i) − θ_ref(t_i))²``
    over states ``x``, moments ``(a, b)`` in their exact sets, and ``|r_i| ≤ ε_i``

contains every admissible command (its true moments and true remainders are feasible),
so its optimum is ``≤`` the metric of every admissible command.  ``L`` is the square
root of the optimum less Clarabel's duality-gap tolerance (``1e-9`` absolute plus
relative, on an objective in milli-levels², so the dual value is at least that: a
lower bound on the optimum, not only the primal iterate's value), clipped at 0.  The
remainder is ``O(h²)``; the refinement study in ``docs/pursuit.md`` gives its size and
shows the bound converging.

What is assumed, stated: the linear angle map ``θ = Ψ · level`` (a measured level table
is refused); the plant at rest on ``start_level`` at ``t = 0``; the evaluation model(s)
of :meth:`Plant.for_command` (a command ends on some level ``L ∈ [lo, hi]`` and is
evaluated on ``plant.for_move(start, L)``: the limit is the smallest over those models).

Switch budget
-------------
A switch *count* is a cardinality constraint (non-convex).  Its convex relaxation is the
total variation: a command with at most ``n`` unit switches before ``t_last`` has
``TV(u) ≤ n``, and the interval averages ``ū_k = lo + w a_k / h_k`` of a stretch of equal
intervals satisfy ``Σ |ū_{k+1} − ū_k| ≤ TV(u)`` (average the pairs
``u(τ_k + θh), u(τ_{k+1} + θh)`` over ``θ``), so ``max_switches=n`` adds that
``ℓ1`` constraint and the bound stays valid.  It is weak by nature: a real-valued input
tracks a one-level profile with a total variation of a few levels, so only a budget
below that changes the bound (``docs/pursuit.md``).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np
from scipy import sparse
from scipy.linalg import expm

from qcontrol.plant import Plant, require_plant
from qcontrol.synth.base import PursuitTask, SolverError

__all__ = ["PursuitLimit", "SolverError", "pursuit_limit", "remainder_bound"]

#: Clarabel's gap and feasibility tolerances (absolute and relative)
_TOL = 1e-9
#: errors are scaled to milli-levels inside the program (Clarabel's tolerances are absolute
#: and relative; an objective of 1e-8 deg² would be below them)
_SCALE = 1e3


@dataclass(frozen=True)
class PursuitLimit:
    """Result of :func:`pursuit_limit`.

    Attributes
    ----------
    rms_deg : float
        The certified lower bound on the RMS error (degrees, the metric's units).
    relaxed_rms_deg : float
        RMS the model predicts for the optimal moments with their slack left out
        (``≥ rms_deg``; the two differ by the remainder's effect, ``O(h²)``).
    max_remainder_level : float
        Largest ``ε_i`` (levels) used, the certified slack.
    input_total_variation : float
        Total variation (levels) of the relaxed optimum's interval averages.
    grid_s : float
        Interval length between sample instants (the window's sample period / refinement).
    samples, intervals : int
        ``N`` sample instants of the metric and ``K`` intervals of the program.
    bounds : (int, int)
        The level bounds ``(lo, hi)``.
    max_switches : int or None
        The switch budget (its ``ℓ1`` relaxation), or None.
    models : tuple of str
        The evaluation models the minimum was taken over.
    status : str
        Clarabel's status.
    meta : mapping
        Solver facts (primal/dual objective, iterations).

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.synth.bounds import pursuit_limit
    >>> from qcontrol.synth.pursuit import make_task
    >>> p = qc.Plant.thesis()
    >>> limit = pursuit_limit(p, make_task(p, "half_sine", duration_s=0.03, amplitude=0.3))
    >>> limit.bounds, limit.samples, limit.intervals, limit.max_switches
    ((0, 1), 300, 300, None)
    """

    rms_deg: float
    relaxed_rms_deg: float
    max_remainder_level: float
    input_total_variation: float
    grid_s: float
    samples: int
    intervals: int
    bounds: tuple[int, int]
    max_switches: int | None
    models: tuple[str, ...]
    status: str
    meta: Any = field(default_factory=lambda: MappingProxyType({}))


def _window_samples(window: tuple[float, float], sample_period: float) -> np.ndarray:
    """The metric's sample instants (the midpoint rule of :func:`qcontrol.metrics.rms_error`)."""
    t0, t1 = window
    n = max(1, int(round((t1 - t0) / sample_period)))
    return t0 + (np.arange(n) + 0.5) * (t1 - t0) / n


def _nodes(samples: np.ndarray, refine: int) -> tuple[np.ndarray, np.ndarray]:
    """Grid nodes from 0 to the last sample (every sample a node) and each sample's node index."""
    lead = max(1, math.ceil(samples[0] / ((samples[1] - samples[0]) / refine)
                            - 1e-9)) if samples.size > 1 else refine
    pieces = [np.linspace(0.0, samples[0], lead + 1)]
    if samples.size > 1:
        steps = np.linspace(0.0, 1.0, refine + 1)[1:]
        gaps = np.diff(samples)
        pieces.append((samples[:-1, None] + gaps[:, None] * steps[None, :]).reshape(-1))
    nodes = np.concatenate(pieces)
    index = lead + refine * np.arange(samples.size)
    nodes[index] = samples  # exact sample instants
    return nodes, index


def _modes(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Poles ``p_m`` and residues ``c_m`` of ``g(t) = C e^{At} B = Σ c_m e^{p_m t}``."""
    poles, vectors = np.linalg.eig(a)
    left = np.linalg.inv(vectors)
    residues = (c @ vectors).reshape(-1) * (left @ b).reshape(-1)
    return poles, residues


def remainder_bound(plant: Plant, nodes: np.ndarray, index: np.ndarray, width: float) -> np.ndarray:
    """``ε_i``: the certified bound on the second-order Taylor remainder at each sample (levels).

    ``ε_i = w/6 Σ_{k < k_i} h_k³ E(t_i − τ_{k+1})`` with the envelope
    ``E(λ) = Σ_m |c_m| |p_m|² e^{Re(p_m) λ} ≥ |g''(λ)|`` (module docstring).

    Examples
    --------
    >>> import numpy as np, qcontrol as qc
    >>> from qcontrol.synth.bounds import remainder_bound
    >>> nodes = np.linspace(0.0, 0.1, 1001)
    >>> eps = remainder_bound(qc.Plant.thesis(order=3), nodes, np.array([500, 1000]), 1.0)
    >>> bool(0 < eps[0] < eps[1] < 1e-4)   # grows with the history, O(h^2) small
    True
    """
    from qcontrol.synth.pwm.lqr import level_model

    system = level_model(plant)
    a, b, c = (np.asarray(m, dtype=float) for m in (system.A, system.B, system.C))
    poles, residues = _modes(a, b, c)
    weight = np.abs(residues) * np.abs(poles) ** 2
    decay = poles.real
    steps = np.diff(nodes)
    accumulated = np.zeros(poles.size)  # Σ_k h_k³ e^{Re p (τ_j − τ_{k+1})} per mode
    at_node = np.zeros(nodes.size)
    for j, h in enumerate(steps.tolist()):
        accumulated = accumulated * np.exp(decay * h) + h**3
        at_node[j + 1] = float(weight @ accumulated)
    return width / 6.0 * at_node[index]


def _discretisation(a: np.ndarray, b: np.ndarray, h: float) -> tuple[np.ndarray, ...]:
    """``e^{Ah}``, ``Γ = ∫₀ʰ e^{As} ds B``, ``P = e^{Ah} B``, ``Q = e^{Ah} A B``."""
    n = a.shape[0]
    block = np.zeros((n + 1, n + 1))
    block[:n, :n], block[:n, n:] = a, b
    full = expm(block * h)
    phi, gamma = full[:n, :n], full[:n, n:]
    return phi, gamma, phi @ b, phi @ a @ b


def _solve_on_model(model: Plant, task: PursuitTask, samples: np.ndarray, nodes: np.ndarray,
                    index: np.ndarray, lo: int, hi: int, max_switches: int | None,
                    max_iterations: int) -> dict[str, Any]:
    import cvxpy as cp

    from qcontrol.synth.pwm.lqr import level_model

    system = level_model(model)
    a, b, c = (np.asarray(m, dtype=float) for m in (system.A, system.B, system.C))
    n = a.shape[0]
    width = float(hi - lo)
    steps = np.diff(nodes)
    count = steps.size
    keys = np.round(steps, 15)
    maps = {key: _discretisation(a, b, float(key)) for key in np.unique(keys).tolist()}
    # dynamics as one sparse equality: x_{k+1} − Φ_k x_k − w (P_k a_k − Q_k b_k) = lo Γ_k (+ Φ_0 x_0)
    rest = -np.linalg.solve(a, b).reshape(-1) * task.start_level  # at rest on the start level
    phis = np.stack([maps[key][0] for key in keys.tolist()])      # (K, n, n)
    gammas = np.stack([maps[key][1].reshape(-1) for key in keys.tolist()])
    p_vec = np.stack([maps[key][2].reshape(-1) for key in keys.tolist()])
    q_vec = np.stack([maps[key][3].reshape(-1) for key in keys.tolist()])
    rhs = lo * gammas
    rhs[0] += phis[0] @ rest
    k_idx, r_idx, s_idx = np.meshgrid(np.arange(1, count), np.arange(n), np.arange(n),
                                      indexing="ij")
    dynamics = (sparse.identity(count * n, format="csr") + sparse.csr_matrix(
        (-phis[1:].reshape(-1), ((k_idx * n + r_idx).reshape(-1),
                                 ((k_idx - 1) * n + s_idx).reshape(-1))),
        shape=(count * n, count * n)))
    column = np.repeat(np.arange(count), n)
    row = np.arange(count * n)
    # moments scaled to the unit interval: a_k = h_k α_k, b_k = h_k² β_k (well conditioned)
    h_rows = np.repeat(steps, n)
    pa_s = sparse.csr_matrix((width * h_rows * p_vec.reshape(-1), (row, column)),
                             shape=(count * n, count))
    qb_s = sparse.csr_matrix((-width * h_rows**2 * q_vec.reshape(-1), (row, column)),
                             shape=(count * n, count))
    rhs = rhs.reshape(-1)
    select = sparse.csr_matrix(  # ŷ_i = C x_{k_i} (node k_i is x_{k_i}, stored at k_i − 1)
        (np.tile(c.reshape(-1), samples.size),
         (np.repeat(np.arange(samples.size), n),
          ((index[:, None] - 1) * n + np.arange(n)[None, :]).reshape(-1))),
        shape=(samples.size, count * n))
    psi = model.degrees_per_level
    reference = task.start_level + np.asarray(task.profile(samples - 0.0), dtype=float) / psi
    epsilon = remainder_bound(model, nodes, index, width)

    x = cp.Variable(count * n)
    moment0 = cp.Variable(count)  # α_k = a_k / h_k: the interval average of v
    moment1 = cp.Variable(count)  # β_k = b_k / h_k²
    slack = cp.Variable(samples.size)
    error = _SCALE * (select @ x + slack - reference)
    constraints = [
        dynamics @ x == pa_s @ moment0 + qb_s @ moment1 + rhs,
        moment0 >= 0, moment0 <= 1,
        cp.square(moment0) / 2 <= moment1,                # α²/2 ≤ β: v = 1 at the start
        cp.square(moment0) / 2 <= moment0 - moment1,      # β ≤ α − α²/2: v = 1 at the end
        cp.abs(slack) <= epsilon,
    ]
    averages = lo + width * moment0
    if max_switches is not None:
        # ℓ1 relaxation of the switch budget on each stretch of equal intervals
        same = np.isclose(steps[1:], steps[:-1], rtol=1e-9, atol=0.0)
        pairs = np.flatnonzero(same)
        constraints.append(cp.sum(cp.abs(averages[pairs + 1] - averages[pairs])) <= max_switches)
    problem = cp.Problem(cp.Minimize(cp.sum_squares(error) / samples.size), constraints)
    try:
        with warnings.catch_warnings():  # an inaccurate solution is refused below, by name
            warnings.simplefilter("ignore", UserWarning)
            problem.solve(solver=cp.CLARABEL, verbose=False, max_iter=max_iterations,
                          tol_gap_abs=_TOL, tol_gap_rel=_TOL, tol_feas=_TOL)
        status = str(problem.status)
    except cp.error.SolverError as error:  # cvxpy raises when Clarabel returns no solution
        status = f"solver_error ({error})"
    if status != cp.OPTIMAL or x.value is None:
        raise SolverError(f"pursuit limit for {task.label!r}: CLARABEL stopped with status {status} "
                          "(no optimum)", solver="CLARABEL", status=status)
    primal = float(problem.value)
    # Clarabel stops with |primal − dual| ≤ tol_abs + tol_rel·|objective|: the dual value,
    # a lower bound on the optimum, is at least primal minus that
    dual = primal - (_TOL + _TOL * abs(primal))
    relaxed = float(np.sqrt(np.mean((select @ x.value - reference) ** 2)))
    values = lo + width * moment0.value
    return {
        "bound": dual,
        "primal": primal,
        "dual": dual,
        "relaxed_level": relaxed,
        "epsilon": float(np.max(epsilon)),
        "tv": float(np.abs(np.diff(np.concatenate(([task.start_level], values)))).sum()),
        "status": "Solved",
        "iterations": int(problem.solver_stats.num_iters or 0),
        "psi": psi,
    }


def pursuit_limit(
    plant: Plant,
    task: PursuitTask,
    *,
    bounds: tuple[int, int] | None = None,
    sample_period: float = 1e-4,
    refine: int = 1,
    max_switches: int | None = None,
    max_iterations: int = 200,
) -> PursuitLimit:
    """The lowest RMS error any command within ``bounds`` can reach on ``task`` (a lower bound).

    A convex program (SOCP) solved by Clarabel through cvxpy; see the module docstring
    for why its value bounds :func:`qcontrol.metrics.rms_error` of every command whose
    levels stay in ``bounds``, from any quantizer or switch instants.

    Parameters
    ----------
    plant : Plant
        The evaluation plant (second or third order, linear angle map).
    task : PursuitTask
        Profile, duration, window and start level.
    bounds : (int, int), optional
        Level bounds ``(lo, hi)``; default the task's increment (where every pursuit
        method keeps its levels, eq 47).
    sample_period : float
        The metric's sample period (``metrics.sample_period_s`` of a scenario).
    refine : int
        Intervals between two sample instants (the remainder shrinks as ``1/refine²``).
    max_switches : int, optional
        A switch budget over ``[0, t_last)`` by its ``ℓ1`` (total variation) relaxation.
    max_iterations : int
        Clarabel's iteration limit (reaching it is a :class:`SolverError`).

    Returns
    -------
    PursuitLimit

    Raises
    ------
    SolverError
        Clarabel did not reach an optimum (the message names the task and the status).

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.synth.bounds import pursuit_limit
    >>> from qcontrol.synth.pursuit import make_task
    >>> p3 = qc.Plant.thesis(order=3)
    >>> task = make_task(p3, "ramp", duration_s=0.05, amplitude=0.2)
    >>> limit = pursuit_limit(p3, task)
    >>> bool(0 < limit.rms_deg <= limit.relaxed_rms_deg), limit.status
    (True, 'Solved')
    """
    plant = require_plant(plant)
    if not isinstance(task, PursuitTask):
        raise TypeError(f"task={task!r:.60} must be a PursuitTask")
    if plant.level_angles_deg is not None:
        raise ValueError("plant.level_angles_deg is set: the pursuit limit assumes the linear "
                         "angle map degrees_per_level * level")
    if bounds is None:
        bounds = tuple(sorted((task.start_level, task.target_level)))
    lo, hi = (int(v) for v in bounds)
    if not lo <= task.start_level <= hi or lo >= hi:
        raise ValueError(f"bounds={bounds!r} must be (lo, hi) with lo < hi containing the "
                         f"start level {task.start_level}")
    if not (isinstance(refine, int) and refine >= 1):
        raise ValueError(f"refine={refine!r} must be an integer >= 1")
    if max_switches is not None and max_switches < 1:
        raise ValueError(f"max_switches={max_switches!r} must be >= 1 or None (a command without "
                         "switches holds the start level: evaluate it directly)")
    window = (task.window.start, task.window.end)
    samples = _window_samples(window, sample_period)
    nodes, index = _nodes(samples, refine)
    models: dict[str, Plant] = {}
    for level in range(lo, hi + 1):  # a command ending on `level` is evaluated on this model
        model = plant.for_move(task.start_level, level)
        models.setdefault(repr(model), model)
    results = [(model, _solve_on_model(model, task, samples, nodes, index, lo, hi,
                                       max_switches, max_iterations))
               for model in models.values()]
    model, best = min(results, key=lambda pair: pair[1]["bound"])
    psi = best["psi"]
    return PursuitLimit(
        rms_deg=psi * math.sqrt(max(best["bound"], 0.0)) / _SCALE,
        relaxed_rms_deg=psi * best["relaxed_level"],
        max_remainder_level=best["epsilon"],
        input_total_variation=best["tv"],
        grid_s=float((samples[1] - samples[0]) / refine) if samples.size > 1 else float(nodes[1]),
        samples=int(samples.size),
        intervals=int(nodes.size - 1),
        bounds=(lo, hi),
        max_switches=max_switches,
        models=tuple(m.describe() for m, _ in results),
        status=best["status"],
        meta=MappingProxyType({"primal_objective": best["primal"],
                               "dual_objective": best["dual"],
                               "iterations": best["iterations"],
                               "solver": "CLARABEL via cvxpy"}),
    )
