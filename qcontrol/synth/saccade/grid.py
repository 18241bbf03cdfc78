"""Tick-aware saccades: switches on the controller's grid ``k · tick``, residual bounded.

Rounding a continuous zero-vibration command to a coarse tick (1 ms) moves every switch
vector along the spiral of Fig 83 and the vectors no longer close; even at 10 µs the
error (``≈ |A| ωn e^{σt} tick/2`` per switch) is far above 1e-6 of a level.  Two designs:

**Coarse grids** (at most :data:`FULL_GRID_TICKS` ticks in the horizon): every tick is
searched with small mixed-integer programs (:func:`scipy.optimize.milp`, HiGHS).  For a
fixed toggle count ``S`` and last tick ``N`` the program is a feasibility problem in the
integers ``u_k, d_k ≥ 0`` (units switched up / down at tick ``k ≤ N``):

* ``Σ (u_k − d_k) = p1 − p0``, ``Σ (u_k + d_k) = S``, every partial sum within the level
  bounds (eq 47), ``u_k + d_k ≤ cap``, at most one switching tick in any window shorter
  than the minimum interval (binaries ``s_k``);
* switches at ticks 0 and ``N`` (``A₀ ≠ 0``, ``A_N ≠ 0`` through one binary each: a shift
  in time does not change the residual, so the first switch is at 0 without loss);
* residual at the last switch ``|c| e^{−σ t_N} |Σ A_k e^{(σ+jωd) t_k}| ≤ tolerance``
  (eqs 62–63): a constant bound on ``|R|`` for fixed ``N``, the circle replaced by an
  inscribed 16-gon (so the bound is guaranteed).

``min_switches`` scans ``(S, N)`` in lexicographic order, ``min_time`` scans ``N`` (with
``S ≤ max_switches``) and then minimises ``S`` at the first feasible ``N``.  The first
feasible problem is the optimum on the grid — *proven* when every earlier problem was
proven infeasible.  Each program stops at a fixed node limit and the whole scan at a fixed
work budget, never at a wall-clock limit, so the result does not depend on the machine.

**Fine grids** (e.g. 10 µs): the continuous optimum on integer ticks with two unit trim
switches solved exactly and rounded (:mod:`.trims`), *best found*.

Every result is re-verified with :func:`qcontrol.residual` by the caller.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Iterator
from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import Bounds, LinearConstraint, milp

from qcontrol.simulate import residual
from qcontrol.synth.saccade.request import Draft, SaccadeDesign, SaccadeRequest
from qcontrol.synth.saccade.ticks import TickGrid
from qcontrol.synth.saccade.time_optimal import bang_bang
from qcontrol.synth.saccade.trims import POINT_BUDGET, trim_search
from qcontrol.timeline import Timeline

__all__ = ["FULL_GRID_TICKS", "MILP_NODE_LIMIT", "MILP_WORK_BUDGET", "RESEED_BUDGET",
           "RESEED_FACTORS", "design_on_ticks"]

FULL_GRID_TICKS = 160
MILP_NODE_LIMIT = 1000  # branch-and-bound nodes per program (deterministic)
MILP_WORK_BUDGET = 4_000  # nodes per scan (a program stopped at its limit counts the limit)
_SIDES = 16
RESEED_FACTORS = (3.0, 2.0, 5.0)  # room (x the minimum interval) of fallback seeds, fine grids
RESEED_BUDGET = 2 * POINT_BUDGET  # box points over the first seed and every fallback seed
Reseed = Callable[[SaccadeRequest], "Draft | SaccadeDesign"]


@dataclass(frozen=True)
class _Program:
    """Outcome of one fixed-``(S, N)`` program."""

    status: str  # "feasible", "infeasible" or "limit"
    amplitudes: np.ndarray | None
    toggles: int
    work: int


def _program(request: SaccadeRequest, grid: TickGrid, last: int, *, toggles: int | None,
             top: int, tolerance: float, minimise: bool) -> _Program:
    """Ticks ``0..last``: exactly ``toggles`` (or at most ``top``) toggles, or the fewest."""
    n = last + 1
    lower = request.bounds[0] - request.start_level
    upper = request.bounds[1] - request.start_level
    cap = request.max_units_per_instant or (upper - lower)
    gap = int(math.ceil(request.min_interval_s / grid.tick - 1e-9))
    windows = gap > 1
    # variables: up[0..n), down[0..n), sign of A_0, sign of A_N, switch s[0..n) (windows)
    nv = 2 * n + 2 + (n if windows else 0)
    iu, idn, ib = 0, n, 2 * n
    rows: list[np.ndarray] = []
    lo: list[float] = []
    hi: list[float] = []

    def add(row: np.ndarray, low: float, high: float) -> None:
        rows.append(row)
        lo.append(low)
        hi.append(high)

    cumulative = np.tril(np.ones((n, n)))
    for k in range(n):  # eq 47: running level within the bounds
        row = np.zeros(nv)
        row[iu:iu + n] = cumulative[k]
        row[idn:idn + n] = -cumulative[k]
        add(row, lower, upper)
        if cap < 2 * (upper - lower):
            row = np.zeros(nv)
            row[iu + k] = row[idn + k] = 1.0
            add(row, -np.inf, cap)
    net = np.zeros(nv)
    net[iu:iu + n], net[idn:idn + n] = 1.0, -1.0
    add(net, request.move, request.move)
    count = np.zeros(nv)
    count[iu:iu + n] = count[idn:idn + n] = 1.0
    add(count, *((toggles, toggles) if toggles is not None else (abs(request.move), top)))
    big = cap + 1
    for k, b in ((0, ib), (last, ib + 1)):  # A_k != 0: A_k >= 1 - big*b, A_k <= -1 + big*(1-b)
        row = np.zeros(nv)
        row[iu + k], row[idn + k], row[b] = 1.0, -1.0, big
        add(row, 1.0, np.inf)
        add(row, -np.inf, big - 1.0)
    if windows:
        isw = 2 * n + 2
        for k in range(n):
            row = np.zeros(nv)
            row[iu + k] = row[idn + k] = 1.0
            row[isw + k] = -2.0 * cap
            add(row, -np.inf, 0.0)
            row = np.zeros(nv)
            row[isw + k:isw + min(k + gap, n)] = 1.0
            add(row, -np.inf, 1.0)
    phasor = grid.phasors(np.arange(n))
    radius = grid.bound(tolerance, last) * math.cos(math.pi / _SIDES)
    for m in range(_SIDES):  # residual inside the inscribed 16-gon (eqs 62-63)
        rot = (phasor * np.exp(-2j * math.pi * m / _SIDES)).real
        row = np.zeros(nv)
        row[iu:iu + n], row[idn:idn + n] = rot, -rot
        add(row, -np.inf, radius)
    upper_bounds = np.concatenate((np.full(2 * n, float(cap)), np.ones(nv - 2 * n)))
    cost = np.zeros(nv)
    if minimise:
        cost[iu:iu + 2 * n] = 1.0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = milp(cost, integrality=np.ones(nv), bounds=Bounds(np.zeros(nv), upper_bounds),
                      constraints=LinearConstraint(np.array(rows), lo, hi),
                      options={"disp": False, "node_limit": MILP_NODE_LIMIT,
                               "mip_rel_gap": 1e-9})
    nodes = getattr(result, "mip_node_count", None)
    work = int(nodes) if nodes else (1 if result.status in (0, 2) else MILP_NODE_LIMIT)
    if result.x is None:
        return _Program("infeasible" if result.status == 2 else "limit", None, 0, work)
    amplitudes = np.rint(result.x[iu:iu + n] - result.x[idn:idn + n]).astype(int)
    used = int(np.rint(np.sum(result.x[iu:iu + 2 * n])))
    proven = result.status == 0
    return _Program("feasible" if proven or not minimise else "limit", amplitudes, used, work)


def _inner(request: SaccadeRequest) -> float:
    """Radius of the inscribed 16-gon's inner circle: what the MILP's infeasibility covers."""
    return request.tolerance * math.cos(math.pi / _SIDES)


def _sandwich(request: SaccadeRequest) -> str:
    return (f"so no command earlier in that order has a residual <= {_inner(request):.3g} "
            f"levels; one between that and {request.tolerance:g} could be missed")


def _checked(request: SaccadeRequest, grid: TickGrid, last: int, **kwargs) -> _Program:
    """A program whose solution is re-verified exactly (tightened if the solver slipped)."""
    tolerance = request.tolerance
    work = 0
    for _ in range(4):
        program = _program(request, grid, last, tolerance=tolerance, **kwargs)
        work += program.work
        if program.amplitudes is None:
            return _Program(program.status, None, 0, work)
        keep = np.flatnonzero(program.amplitudes)
        draft = Timeline(times=keep * grid.tick, deltas=program.amplitudes[keep].tolist(),
                         initial_level=request.start_level, min_level=request.bounds[0],
                         max_level=request.bounds[1])
        if residual(request.plant, draft).amplitude <= request.tolerance:
            return _Program(program.status, program.amplitudes, program.toggles, work)
        tolerance *= 0.5
    return _Program("limit", None, 0, work)


def _scan(request: SaccadeRequest, grid: TickGrid, count: int, top: int,
          incumbent: tuple[int, int] | None):
    """First feasible program in the objective's order, up to an ``incumbent`` key.

    Returns ``(program or None, last tick, every earlier program proven infeasible, work,
    budget exhausted)``.  The key is ``(toggles, last tick)`` for ``min_switches`` and
    ``(last tick, toggles)`` for ``min_time``; programs at or after the incumbent's key are
    not solved (except the fewest-toggles program at the incumbent's last tick).
    """
    work = 0
    proven = True
    if request.objective == "min_switches":
        order = [(s, last) for s in range(abs(request.move), top + 1, 2)
                 for last in range(1, count + 1)
                 if incumbent is None or (s, last) < incumbent]
    else:
        order = [(None, last) for last in range(1, count + 1)
                 if incumbent is None or last < incumbent[0]]
        if incumbent is not None:
            order.append((None, incumbent[0]))
    for toggles, last in order:
        if work > MILP_WORK_BUDGET:
            return None, None, False, work, True
        program = _checked(request, grid, last, toggles=toggles, top=top, minimise=False)
        work += program.work
        if program.status == "limit":
            proven = False
        if program.amplitudes is None:
            continue
        if request.objective == "min_time":  # fewest toggles at the earliest last tick
            fewest = _checked(request, grid, last, toggles=None, top=top, minimise=True)
            work += fewest.work
            if fewest.amplitudes is not None:
                proven = proven and fewest.status == "feasible"
                program = fewest
            else:
                proven = False
        return program, last, proven, work, False
    return None, None, proven, work, False


def _trim(request: SaccadeRequest, grid: TickGrid, count: int, seed: Draft | SaccadeDesign,
          budget: int = POINT_BUDGET):
    """Trim search around the continuous seed (``None`` if there is no seed)."""
    if isinstance(seed, SaccadeDesign):
        return None
    limits = request.limits(horizon_periods=1.0)
    return trim_search(
        grid, seed.times, seed.pattern, objective=request.objective,
        tolerance=request.tolerance, lower=limits.lower, upper=limits.upper,
        cap=request.max_units_per_instant,
        min_gap=max(int(math.ceil(request.min_interval_s / grid.tick - 1e-9)), 1),
        horizon=count, budget=budget)


def _trim_scope(seed: Draft, result, name: str = "the continuous optimum") -> str:
    return (f"{name} {list(seed.pattern)} with its switches on integer ticks "
            f"moved by up to +-{result.radius} ticks and two unit trim switches (split off "
            "or added) solved exactly and rounded to the grid: "
            f"{result.configs} configurations, {result.points} points"
            + (", stopped at the point budget" if result.exhausted else ""))


def _on_full_grid(request: SaccadeRequest, grid: TickGrid, count: int,
                  seed: Draft | SaccadeDesign, search: dict) -> Draft | SaccadeDesign:
    top = request.limits(horizon_periods=1.0).max_switches
    trimmed = _trim(request, grid, count, seed)
    incumbent = None
    if trimmed is not None and trimmed.ticks is not None and sum(
            map(abs, trimmed.amplitudes)) <= top:
        toggles, last = sum(map(abs, trimmed.amplitudes)), trimmed.ticks[-1]
        incumbent = (toggles, last) if request.objective == "min_switches" else (last, toggles)
    program, last, proven, work, exhausted = _scan(request, grid, count, top, incumbent)
    search.update(method="tick MILP (scipy.optimize.milp, HiGHS) per toggle count and last "
                         "tick, started from a trim-search incumbent",
                  milp_node_limit=MILP_NODE_LIMIT, milp_work_budget=MILP_WORK_BUDGET,
                  milp_work=work, residual_polygon=f"inscribed {_SIDES}-gon",
                  incumbent=list(incumbent) if incumbent is not None else None)
    order = ("(toggles, last tick)" if request.objective == "min_switches"
             else "last tick, then toggles")
    space = f"every tick of the {count}-tick horizon, at most {top} toggles"
    if program is None and incumbent is not None:
        why = (f"the MILP work budget of {MILP_WORK_BUDGET} nodes ran out" if exhausted else
               "not every program was proven infeasible" if not proven else "")
        optimal = not why
        certificate = (
            f"{'optimal' if optimal else 'best found'} on the {grid.tick:g}-s tick grid "
            f"({space}): found by the trim search ({_trim_scope(seed, trimmed)}); the MILP "
            f"programs ordered by {order} before it were "
            + ("all proven infeasible with the residual inside the "
               f"{_SIDES}-gon inscribed in the tolerance circle ({_sandwich(request)})"
               if optimal else f"solved until {why}"))
        return Draft(tuple(float(k) * grid.tick for k in trimmed.ticks), trimmed.amplitudes,
                     "proven" if optimal else "best_found", certificate, search,
                     {"last_tick": int(trimmed.ticks[-1])})
    if program is None:
        trims = ("" if trimmed is None else f"; trim search: {_trim_scope(seed, trimmed)}")
        if proven and not exhausted:
            claim = (f"no command on the {grid.tick:g}-s tick grid with at most {top} toggles "
                     f"within {count} ticks has its residual inside the {_SIDES}-gon inscribed "
                     f"in the tolerance={request.tolerance:g}-level circle (every MILP program "
                     f"was proven infeasible, so none has a residual <= "
                     f"{_inner(request):.3g} levels")
        else:
            why = (f"the MILP work budget of {MILP_WORK_BUDGET} nodes ran out" if exhausted
                   else "some programs stopped at their node limit")
            claim = (f"no command on the {grid.tick:g}-s tick grid meeting tolerance="
                     f"{request.tolerance:g} levels with at most {top} toggles within {count} "
                     f"ticks was found in the searched space ({why}")
        return SaccadeDesign.failed(
            f"{claim}{trims}); raise tolerance or horizon_s, or use a finer tick", search)
    keep = np.flatnonzero(program.amplitudes)
    limit_note = (f" ({_sandwich(request)})" if proven else
                  f"; some programs stopped at the {MILP_NODE_LIMIT}-node limit, so earlier "
                  "candidates were not all excluded")
    certificate = (
        f"{'optimal' if proven else 'best found'} on the {grid.tick:g}-s tick grid ({space}): "
        f"the MILP programs in order of {order} were solved and this is the first feasible "
        f"one, with the residual at the last switch inside the {_SIDES}-gon inscribed in the "
        f"{request.tolerance:g}-level circle{limit_note}"
    )
    return Draft(tuple(float(t) for t in keep * grid.tick),
                 tuple(int(a) for a in program.amplitudes[keep]),
                 "proven" if proven else "best_found", certificate, search,
                 {"last_tick": int(last)})


def _roomier_seeds(request: SaccadeRequest, reseed: Reseed) -> Iterator[tuple[str, Draft]]:
    """Continuous seeds whose intervals are all ``f`` times the minimum, ``f`` in
    :data:`RESEED_FACTORS` (lazily; duplicates skipped).

    ``min_time``: the time-optimal bang-bang command of the widest level range, narrowed
    one level at a time towards the move, whose every interval is that long (narrower
    ranges give longer arcs).  ``min_switches``: the continuous design for a minimum
    interval that long.
    """
    limits = request.limits(horizon_periods=1.0)
    osc = request.oscillator
    seen: set[tuple[int, ...]] = set()
    for factor in RESEED_FACTORS:
        room = factor * request.min_interval_s
        label = ""
        draft: Draft | SaccadeDesign | None = None
        if request.objective == "min_time":
            inner = (min(0, request.move), max(0, request.move))
            for k in range(1, limits.upper - limits.lower + 1):
                lo, hi = min(limits.lower + k, inner[0]), max(limits.upper - k, inner[1])
                extremal = bang_bang(osc, request.move, lo, hi, horizon=limits.horizon)
                if extremal is None:
                    break
                roomy = replace(limits, min_interval=float(osc.angle(room)))
                if not extremal.candidate.violations(roomy):  # interval, cap, max_switches
                    draft = Draft.of(request, extremal.candidate, optimality="best_found",
                                     certificate="", search={})
                    label = (f"the time-optimal command for levels [{request.start_level + lo}, "
                             f"{request.start_level + hi}] (intervals >= {1e3 * room:g} ms)")
                    break
                if (lo, hi) == inner:
                    break
        else:
            draft = reseed(request.with_options(min_interval_s=room, tick_s=None))
            label = f"the continuous optimum for a {1e3 * room:g}-ms minimum interval"
        if not isinstance(draft, Draft):
            continue
        key = tuple(np.rint(np.asarray(draft.times) / request.tick_s).astype(int).tolist()
                    ) + draft.pattern
        if key not in seen:
            seen.add(key)
            yield label, draft


def _on_fine_grid(request: SaccadeRequest, grid: TickGrid, count: int,
                  seed: Draft | SaccadeDesign, search: dict, reseed: Reseed | None = None
                  ) -> Draft | SaccadeDesign:
    if isinstance(seed, SaccadeDesign):
        return SaccadeDesign.failed(
            f"tick_s={grid.tick:g}: the horizon spans {count} ticks, so the design starts from "
            f"the continuous optimum, and there is none ({seed.message})", search)
    result = _trim(request, grid, count, seed)
    scopes = [_trim_scope(seed, result)]
    closest = result.closest
    if result.ticks is None and request.min_interval_s > 0 and reseed is not None:
        # the seed's switches may sit so close (e.g. exactly the minimum interval apart)
        # that no trim fits next to them: seeds with longer intervals leave room
        spent = result.points
        for label, alternative in _roomier_seeds(request, reseed):
            if spent >= RESEED_BUDGET:
                scopes.append(f"fallback seeds stopped at their budget of {RESEED_BUDGET} "
                              "points in all")
                break
            trial = _trim(request, grid, count, alternative, RESEED_BUDGET - spent)
            spent += trial.points
            scopes.append(f"then from {label}: {_trim_scope(alternative, trial, 'the seed')}")
            closest = min(closest, trial.closest)
            if trial.ticks is not None:
                seed, result = alternative, trial
                break
    search.update(method="fine-tick trim search around the continuous optimum",
                  seed_pattern=list(seed.pattern), trim_configurations=result.configs,
                  box_points=result.points, box_radius_ticks=result.radius,
                  point_budget=POINT_BUDGET, reseed_budget=RESEED_BUDGET,
                  seeds_tried=len(scopes))
    scope = "; ".join(scopes)
    if result.ticks is None:
        error = grid.coefficient * abs(grid.pole) * grid.tick / 2  # |c| ωn tick/2
        near = (f"tolerance >= {closest:.2e} levels (met by the closest member found), "
                if math.isfinite(closest) else "")
        room = (f"a smaller min_interval_s (every trim needs {1e3 * request.min_interval_s:g} "
                "ms of room from its neighbours), " if request.min_interval_s > 0 else "")
        return SaccadeDesign.failed(
            f"no command on the {grid.tick:g}-s tick grid meeting tolerance="
            f"{request.tolerance:g} levels was found in the searched space ({scope}); the "
            f"trim search is a heuristic, what can help: {near}{room}a longer horizon_s, or a "
            f"finer tick (a half-tick error on one unit switch costs up to {error:.1e} levels "
            "here)", search)
    rule = ("the fewest toggles, then the earliest last switch" if request.objective ==
            "min_switches" else "the earliest last switch, then the fewest toggles")
    certificate = (f"best found on the {grid.tick:g}-s tick grid: {scope}; {rule} among the "
                   f"members of the first box radius with one meeting the tolerance "
                   f"{request.tolerance:g} levels")
    return Draft(tuple(float(k) * grid.tick for k in result.ticks), result.amplitudes,
                 "best_found", certificate, search, {"last_tick": int(result.ticks[-1])})


def design_on_ticks(request: SaccadeRequest, seed: Draft | SaccadeDesign,
                    reseed: Reseed | None = None) -> Draft | SaccadeDesign:
    """Tick-grid design for a validated request with ``tick_s`` set (see module doc).

    ``seed`` is the continuous design of the same request (used on fine grids);
    ``reseed`` designs continuous seeds for other requests: on a fine grid with a minimum
    interval, if no trim around ``seed`` meets the tolerance, seeds whose intervals are
    :data:`RESEED_FACTORS` times the minimum are tried in turn.

    Examples
    --------
    >>> import qcontrol as qc
    >>> p = qc.Plant.thesis()
    >>> d = qc.design_saccade(p, 0, 4, tick_s=1e-3, tolerance=0.02)
    >>> d.optimality, bool(qc.residual(p, d.timeline).amplitude <= 0.02)
    ('proven', True)
    >>> bool(all(abs(t / 1e-3 - round(t / 1e-3)) < 1e-9 for t in d.timeline.times))
    True
    """
    grid = TickGrid.of(request.plant, request.tick_s)
    limits = request.limits(horizon_periods=1.0)
    horizon_s = float(request.oscillator.time(limits.horizon))
    count = int(math.floor(horizon_s / grid.tick + 1e-9))
    search = request.search_summary(limits)
    search.update(tick_s=grid.tick, horizon_ticks=count, full_grid=count <= FULL_GRID_TICKS)
    if count < 2:
        return SaccadeDesign.failed(f"tick_s={grid.tick:g} leaves {count} tick(s) in the "
                                    f"{1e3 * horizon_s:.1f}-ms horizon; use a finer tick", search)
    if count <= FULL_GRID_TICKS:
        return _on_full_grid(request, grid, count, seed, search)
    return _on_fine_grid(request, grid, count, seed, search, reseed)
