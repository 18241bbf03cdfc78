"""Tick-aware saccades: switches on the controller's grid ``k · tick``, residual bounded.

Rounding a continuous zero-vibration command to a coarse tick (1 ms) moves every switch
vector along the spiral of Fig 83 and the vectors no longer close; even at 10 µs the
error (``≈ |A| ωn e^{σt} tick/2`` per switch) is far above 1e-6 of a level.  Designing
*on* the grid instead is a small mixed-integer linear program (cvxpy + HiGHS):

* integers ``u_k, d_k ≥ 0`` (units switched up / down at tick ``k``), binaries ``s_k``
  (a switch at ``k``: ``s_k ≤ u_k + d_k ≤ 2·cap·s_k``) and ``y_k`` (``k`` is at or before
  the last switch: ``y_k ≥ s_k``, ``y_k ≥ y_{k+1}``, ``y_k ≤ Σ_{j≥k} s_j``);
* ``Σ (u_k − d_k) = p1 − p0``, every partial sum within the level bounds (eq 47),
  ``u_k + d_k ≤ cap · s_k``, at most one switch in any window shorter than the minimum
  interval;
* residual: ``|c| e^{−σ t_N} |Σ A_k e^{(σ+jωd) t_k}| ≤ tolerance`` (eqs 62–63) where
  ``t_N`` is the last switch — linear because the right-hand side
  ``tolerance e^{σ t_N}/|c| = Σ_N (y_N − y_{N+1}) tolerance e^{σ t_N}/|c|`` is linear in
  ``y``; the circle is replaced by an inscribed 16-gon (so the bound is guaranteed);
* lexicographic objective, two solves: ``min Σ(u+d)`` then the earliest last switch
  (``min_switches``), or the reverse (``min_time``).

If the horizon spans at most ``400`` ticks the whole grid is used and the MILP optimum
is *proven* on the grid.  On finer grids the continuous optimum with one switch split in
two (:mod:`.splits`) is tried first, then the MILP restricted to windows of ticks around
the continuous optimum's switches (both *best found*).  Every result is re-verified with
:func:`qcontrol.residual`.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from qcontrol.simulate import residual
from qcontrol.synth.saccade.design import (
    SaccadeDesign,
    SaccadeRequest,
    _nominal,
    _search_meta,
    finish_times,
)
from qcontrol.synth.saccade.splits import MAX_GAP_TICKS, split_search
from qcontrol.timeline import Timeline

__all__ = ["FULL_GRID_TICKS", "MILP_TIME_LIMIT_S", "WINDOW_TICKS", "design_on_ticks", "round_to_ticks"]

FULL_GRID_TICKS = 400
WINDOW_TICKS = 12
MILP_TIME_LIMIT_S = 10.0
_SIDES = 16


def round_to_ticks(timeline: Timeline, tick: float) -> Timeline:
    """Naive quantization: every switch moved to the nearest tick (coinciding ones merged).

    This is what exporting a continuous design to a ``tick``-period controller does;
    compare its residual with a tick-aware design (:func:`design_on_ticks`).

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.synth.saccade.grid import round_to_ticks
    >>> p = qc.Plant.thesis()
    >>> tl = qc.saccade(p, 0, 4)
    >>> rounded = round_to_ticks(tl, 1e-3)
    >>> [round(t, 6) for t in rounded.times.tolist()]
    [0.0, 0.021, 0.043]
    >>> qc.residual(p, rounded).amplitude > 0.02   # levels: rounding broke the cancellation
    True
    """
    if not (math.isfinite(tick) and tick > 0):
        raise ValueError(f"{tick=} must be a positive number of seconds")
    ticks = np.rint(np.asarray(timeline.times) / tick)
    return Timeline.from_steps(ticks * tick, timeline.deltas.tolist(),
                               initial_level=timeline.initial_level,
                               min_level=timeline.min_level, max_level=timeline.max_level,
                               exposures=timeline.exposures, plant=timeline.plant,
                               meta={**dict(timeline.meta), "rounded_to_tick_s": tick})


def _ticks(request: SaccadeRequest, horizon_s: float) -> tuple[np.ndarray, Timeline | None]:
    """Grid ticks of the MILP, and the continuous seed design (``None`` on a full grid)."""
    tick = request.tick
    count = int(math.floor(horizon_s / tick + 1e-9))
    if count <= FULL_GRID_TICKS:
        return np.arange(count + 1), None
    seed = _nominal(request)
    if not seed.success:
        raise ValueError(f"tick={tick!r} s: the horizon spans {count} ticks and no continuous "
                         f"design exists to centre a window on ({seed.message})")
    centres = np.rint(np.asarray(seed.timeline.times) / tick).astype(int)
    near = {int(c + w) for c in centres for w in range(-WINDOW_TICKS, WINDOW_TICKS + 1)}
    return np.array(sorted(k for k in near if 0 <= k <= count)), seed.timeline


def _solve(request: SaccadeRequest, ticks: np.ndarray, tolerance: float):
    import cvxpy as cp

    osc = request.oscillator
    lower, upper = request.bounds[0] - request.start_level, request.bounds[1] - request.start_level
    cap = request.max_units_per_instant or (upper - lower)
    n = ticks.size
    t = ticks * request.tick
    coefficient = next(abs(m.coefficient) for m in request.plant.modes() if m.oscillatory)
    phasor = np.exp((osc.decay_rate + 1j * osc.damped_frequency) * t)  # eqs 62-63

    up = cp.Variable(n, integer=True)
    down = cp.Variable(n, integer=True)
    switch = cp.Variable(n, boolean=True)
    before = cp.Variable(n, boolean=True)
    a = up - down
    level = cp.cumsum(a)
    later = np.triu(np.ones((n, n)))  # later[k, j] = 1 for j >= k
    # switch_k = 1 iff units toggle at tick k (no empty "switch" may stretch the last-switch
    # time and with it the residual bound below)
    constraints = [up >= 0, down >= 0, up <= cap * switch, down <= cap * switch,
                   switch <= up + down,
                   level >= lower, level <= upper, cp.sum(a) == request.move,
                   before >= switch, before <= later @ switch]
    if n > 1:
        constraints.append(before[1:] <= before[:-1])
    last = cp.hstack([before[:-1] - before[1:], before[-1:]]) if n > 1 else before
    bound = (tolerance * np.cos(np.pi / _SIDES) / coefficient) * (np.exp(osc.decay_rate * t) @ last)
    for m in range(_SIDES):
        rot = phasor * np.exp(-2j * np.pi * m / _SIDES)
        constraints.append(rot.real @ a <= bound)
    if request.min_interval > 0:
        for k in range(n):
            inside = np.flatnonzero((t >= t[k]) & (t < t[k] + request.min_interval - 1e-12))
            if inside.size > 1:
                constraints.append(cp.sum(switch[inside]) <= 1)
    toggles = cp.sum(up + down)
    duration = cp.sum(before)
    stages = ((toggles, duration) if request.objective == "min_switches"
              else (duration, toggles))
    proven = True
    bound_first: list = []
    for objective in stages:
        problem = cp.Problem(cp.Minimize(objective), constraints + bound_first)
        with warnings.catch_warnings():  # accuracy is re-verified exactly by the caller
            warnings.filterwarnings("ignore", message="Solution may be inaccurate")
            problem.solve(solver=cp.HIGHS, time_limit=MILP_TIME_LIMIT_S, output_flag=False)
        if problem.status not in ("optimal", "optimal_inaccurate"):
            if (a.value is None or problem.status != "user_limit"
                    or round(float(np.sum(a.value))) != request.move):
                return None, problem.status
            proven = False  # time limit: the incumbent is feasible but not proven optimal
        bound_first = [objective <= round(float(objective.value))]
    amplitudes = np.rint(a.value).astype(int)
    keep = np.flatnonzero(amplitudes != 0)
    return (t[keep], amplitudes[keep]), "optimal" if proven else "time limit"


def design_on_ticks(request: SaccadeRequest) -> SaccadeDesign:
    """Tick-grid MILP design for a validated request with ``tick`` set (see module doc).

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.synth.saccade.design import SaccadeRequest
    >>> from qcontrol.synth.saccade.grid import design_on_ticks
    >>> p = qc.Plant.thesis()
    >>> d = design_on_ticks(SaccadeRequest.build(p, 0, 4, tick=1e-3, tolerance=0.02))
    >>> d.optimality, bool(qc.residual(p, d.timeline).amplitude <= 0.02)
    ('proven', True)
    >>> bool(all(abs(t / 1e-3 - round(t / 1e-3)) < 1e-9 for t in d.timeline.times))
    True
    """
    if request.robust != "none":
        raise ValueError(f"robust={request.robust!r} cannot be combined with tick: the tick "
                         "grid design bounds the residual on the nominal model only")
    osc = request.oscillator
    limits = request.limits(horizon_periods=1.0, max_switches=abs(request.move) + 8)
    horizon_s = float(osc.time(limits.horizon))
    ticks, seed = _ticks(request, horizon_s)
    full = seed is None
    search = _search_meta(request, limits, None)
    search.update(tick_s=request.tick, grid_ticks=int(ticks.size), full_grid=full,
                  milp="cvxpy + HiGHS, residual circle as an inscribed 16-gon")
    if seed is not None:
        split = split_search(request, seed)
        if split is not None:
            search.update(method="split search (one switch of the continuous optimum split "
                                 f"in two, up to {MAX_GAP_TICKS} ticks apart)")
            certificate = (
                f"best found on the {request.tick:g}-s tick grid: the continuous optimum with "
                "one switch split into two instants (same toggles), every split gap up to "
                f"{MAX_GAP_TICKS} ticks solved exactly and rounded to the grid; residual at "
                f"most {request.tolerance:g} levels"
            )
            return finish_times(request, split[0] * request.tick, split[1],
                                optimality="best_found", certificate=certificate,
                                search=search)
    tolerance = request.tolerance
    status = "optimal"
    for _ in range(4):  # tighten if the solver's feasibility tolerance let the bound slip
        solution, status = _solve(request, ticks, tolerance)
        if solution is None:
            why = (f"the MILP stopped at its {MILP_TIME_LIMIT_S:g}-s time limit without one"
                   if status == "user_limit" else f"MILP status: {status}")
            return SaccadeDesign(None, False,
                                 f"no command on the {request.tick:g}-s tick grid meets "
                                 f"tolerance={request.tolerance:g} levels within "
                                 f"{1e3 * horizon_s:.1f} ms ({why}); raise tolerance or "
                                 "horizon, or use a finer tick", "none", "", search)
        times, amplitudes = solution
        draft = Timeline(times=times, deltas=amplitudes.tolist(),
                         initial_level=request.start_level, min_level=request.bounds[0],
                         max_level=request.bounds[1])
        if residual(request.plant, draft).amplitude <= request.tolerance:
            break
        tolerance *= 0.5
    scope = ("every tick of the horizon" if full else
             f"windows of +-{WINDOW_TICKS} ticks around the continuous optimum's switches")
    proven = full and status == "optimal"
    solved = ("MILP solved to optimality" if status == "optimal" else
              f"MILP stopped at its {MILP_TIME_LIMIT_S:g}-s time limit (incumbent kept)")
    certificate = (
        f"{'optimal' if proven else 'best found'} on the {request.tick:g}-s tick grid ({scope}): "
        f"{solved} for {request.objective} with the residual bounded by "
        f"{request.tolerance:g} levels (16-gon inside the circle) at the last switch"
    )
    return finish_times(request, times, amplitudes, optimality="proven" if proven else "best_found",
                        certificate=certificate, search=search)
