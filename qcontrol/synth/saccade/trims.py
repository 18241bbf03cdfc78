"""Fine-tick designs: the continuous optimum on integer ticks, closed by two unit *trims*.

On a fine grid (10 µs: thousands of ticks per period) the tick MILP of :mod:`.grid` is
too large, and rounding the continuous optimum leaves ``≈ |A| ωn e^{σt} tick/2`` per
switch — far above 1e-6 of a level.  Two real equations (eqs 62–63) can be met exactly by
two continuous instants, so the search here keeps every switch of the continuous optimum
on an integer tick (moved by up to ``±W`` ticks: the *box*) and adds or splits off two
**unit** switches (``±1`` level, the trims) whose instants are solved exactly
(vectorised Newton on ``α + u e^{sθ} + v e^{sT} = 0``) and then rounded.  A unit trim
rounded by at most one tick errs by only ``≈ |c| ωn tick`` whatever the move, and the box
gives a 2- or 3-dimensional family of exact solutions, so enough rounded members exist for
a tight tolerance; every member is checked exactly (:class:`.ticks.TickGrid`).

Trims (per configuration, two of them):

* split off a seed switch of the same sign (``A → A − σ`` plus ``σ``): same toggles;
* split off with the opposite sign (``A → A + σ`` plus ``−σ``): two more toggles;
* a new ``+1``/``−1`` pair near two seed switches: two more toggles;

optionally one more unit part of a seed switch is kept on its own tick (a third box
dimension).  The box radius grows in rounds; the search stops after the first round with
a member meeting the tolerance (fewest toggles first for ``min_switches``), or after a
fixed budget of points.  The result is the *best found*; everything is deterministic.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from qcontrol.synth.saccade.ticks import TickGrid

__all__ = ["MAX_MOVING", "POINT_BUDGET", "ROUNDS", "TrimConfig", "TrimResult", "trim_configs", "trim_search"]

ROUNDS = {2: (8, 16, 32, 64, 128), 3: (3, 6, 10, 16, 24), 4: (1, 2, 3, 4, 6)}
MAX_MOVING = 3  # box dimensions used for seeds with more than four fixed switches
POINT_BUDGET = 3_000_000  # box points solved per search (deterministic bound on the work)
_NEWTON = 6
_STEP_LIMIT_S = 4e-3  # largest Newton step on a trim instant (s)
_MARGIN = 8  # ticks beyond the minimum interval between a satellite and its parent
_GAUSS_NEWTON = 40


@dataclass(frozen=True)
class TrimConfig:
    """Fixed switches (amplitude, seed parent) and two unit trims (sign, seed parent).

    Examples
    --------
    >>> from qcontrol.synth.saccade.trims import TrimConfig
    >>> c = TrimConfig(0, (1, 1, 1), (0, 1, 2), ((1, 0), (1, 2)))
    >>> c.dims, c.moving, c.toggles
    (2, (1, 2), 5)
    >>> TrimConfig(0, (3, 1, -1, 2, 1, 1), tuple(range(6)), ((1, 0), (1, 3))).moving
    (2, 4, 5)
    """

    extra: int
    fixed: tuple[int, ...]
    parents: tuple[int, ...]
    trims: tuple[tuple[int, int], tuple[int, int]]

    @property
    def moving(self) -> tuple[int, ...]:
        """Fixed switches that move on the grid: all but the first, or — for seeds with more
        than :data:`MAX_MOVING` + 1 of them — the :data:`MAX_MOVING` with the fewest units
        (latest first among equals); the others stay on their rounded ticks."""
        others = range(1, len(self.fixed))
        if len(others) <= MAX_MOVING + 1:
            return tuple(others)
        chosen = sorted(others, key=lambda k: (abs(self.fixed[k]), -k))[:MAX_MOVING]
        return tuple(sorted(chosen))

    @property
    def dims(self) -> int:
        """Box dimensions: one per moving fixed switch."""
        return len(self.moving)

    @property
    def toggles(self) -> int:
        return sum(abs(a) for a in self.fixed) + 2


def _options(amplitude: int, whole: bool = False) -> list[tuple[int, int, int]]:
    """(reduced amplitude, trim sign, extra toggles) for one trim taken from a switch.

    With ``whole``, a unit switch may itself become the trim (reduced amplitude 0).
    """
    if amplitude == 0:
        return []
    sign = 1 if amplitude > 0 else -1
    out = [(amplitude + sign, -sign, 2)]
    if abs(amplitude) >= 2:
        out.insert(0, (amplitude - sign, sign, 0))
    elif whole:
        out.insert(0, (0, sign, 0))
    return out


def trim_configs(pattern: tuple[int, ...], cap: int | None, extras: tuple[int, ...],
                 whole: bool = False) -> list[TrimConfig]:
    """Every trim configuration of a seed pattern with ``extra`` toggles in ``extras``.

    ``whole``: unit switches of the seed may be the trims themselves (used with a minimum
    interval, where they already stand apart from their neighbours).

    Examples
    --------
    >>> from qcontrol.synth.saccade.trims import trim_configs
    >>> [(c.fixed, c.parents, c.trims) for c in trim_configs((3, 1, 2), None, (0,))][:2]
    [((1, 1, 2), (0, 1, 2), ((1, 0), (1, 0))), ((2, 1, 1), (0, 1, 2), ((1, 0), (1, 2)))]
    >>> len(trim_configs((2, 1, 1), None, (0,)))    # two same-sign trims need 2 spare units
    0
    >>> whole = trim_configs((2, 1, -1, 1, 1), None, (0,), whole=True)
    >>> [(c.fixed, c.parents, c.trims) for c in whole if len(c.parents) < 5][0]  # units 1, 4
    ((2, -1, 1), (0, 2, 3), ((1, 1), (1, 4)))
    """
    n0 = len(pattern)
    base: list[tuple[int, tuple[int, ...], tuple[tuple[int, int], tuple[int, int]]]] = []
    for i, j in itertools.combinations_with_replacement(range(n0), 2):
        for ri, si, ei in _options(pattern[i], whole):
            follow = _options(ri) if i == j else _options(pattern[j], whole)
            for rj, sj, ej in follow:
                fixed = list(pattern)
                fixed[i] = ri
                fixed[j] = rj
                trims = ((si, i), (sj, j)) if i != j else tuple(sorted(((si, i), (sj, j))))
                base.append((ei + ej, tuple(fixed), trims))
    for i, j in itertools.permutations(range(n0), 2):
        base.append((2, tuple(pattern), ((1, i), (-1, j))))
    configs = []
    for extra, full, trims in base:
        parents = tuple(k for k, a in enumerate(full) if a)  # whole-unit trims leave a 0
        fixed = tuple(full[k] for k in parents)
        if (extra not in extras or not fixed or len(parents) < n0 - (2 if whole else 0)
                or (cap is not None and max(map(abs, fixed)) > cap)):
            continue
        configs.append(TrimConfig(extra, fixed, parents, trims))
        for k, a in enumerate(fixed):  # one more unit part on its own tick: a third dimension
            if abs(a) >= 2:
                sign = 1 if a > 0 else -1
                split = list(fixed)
                split[k] = a - sign
                configs.append(TrimConfig(extra, tuple(split) + (sign,),
                                          parents + (parents[k],), trims))
    unique = sorted(set(configs), key=lambda c: (c.extra, c.dims, c.fixed, c.parents, c.trims))
    return [c for c in unique if c.dims in ROUNDS]


@dataclass(frozen=True)
class TrimResult:
    """Best member found: sorted ticks (first at 0) and amplitudes, and what was searched.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.synth.saccade.ticks import TickGrid
    >>> from qcontrol.synth.saccade.trims import trim_search
    >>> p = qc.Plant.thesis()
    >>> seed = qc.saccade(p, 0, 4)
    >>> out = trim_search(TickGrid.of(p, 1e-4), tuple(seed.times), tuple(seed.deltas.tolist()),
    ...                   objective="min_switches", tolerance=1e-3, lower=0, upper=4, cap=None,
    ...                   min_gap=1, horizon=707)
    >>> tl = qc.Timeline(times=[k * 1e-4 for k in out.ticks], deltas=out.amplitudes)
    >>> out.exhausted, out.residual <= 1e-3, bool(abs(qc.residual(p, tl).amplitude - out.residual) < 1e-12)
    (False, True, True)
    """

    ticks: tuple[int, ...] | None
    amplitudes: tuple[int, ...] | None
    residual: float
    configs: int
    points: int
    radius: int
    exhausted: bool
    closest: float = math.inf  # smallest residual of any admissible member (levels)


def _box(dims: int, radius: int, inner: int) -> np.ndarray:
    axis = np.arange(-radius, radius + 1)
    grid = np.stack(np.meshgrid(*([axis] * dims), indexing="ij"), axis=-1).reshape(-1, dims)
    return grid[np.abs(grid).max(axis=1) > inner]


def _newton(grid: TickGrid, alpha: np.ndarray, signs: tuple[int, int], x: np.ndarray,
            y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Solve ``α + u e^{sx} + v e^{sy} = 0`` for the trim instants ``x, y`` (s), vectorised."""
    s = grid.pole
    u, v = float(signs[0]), float(signs[1])
    for _ in range(_NEWTON):
        ex, ey = np.exp(s * x), np.exp(s * y)
        f = alpha + u * ex + v * ey  # eqs 62-63
        j1, j2 = u * s * ex, v * s * ey
        det = j1.real * j2.imag - j2.real * j1.imag
        with np.errstate(divide="ignore", invalid="ignore"):
            dx = -(f.real * j2.imag - j2.real * f.imag) / det
            dy = -(j1.real * f.imag - j1.imag * f.real) / det
        x = x + np.clip(np.nan_to_num(dx), -_STEP_LIMIT_S, _STEP_LIMIT_S)
        y = y + np.clip(np.nan_to_num(dy), -_STEP_LIMIT_S, _STEP_LIMIT_S)
    ex, ey = np.exp(s * x), np.exp(s * y)
    scale = np.abs(alpha) + np.abs(ex) + np.abs(ey)
    converged = np.abs(alpha + u * ex + v * ey) <= 1e-9 * scale
    return x, y, converged


def trim_search(grid: TickGrid, times: tuple[float, ...], pattern: tuple[int, ...], *,
                objective: str, tolerance: float, lower: int, upper: int, cap: int | None,
                min_gap: int, horizon: int, budget: int = POINT_BUDGET) -> TrimResult:
    """Best tick command near the continuous design ``(times, pattern)`` (see module doc).

    Levels ``lower``/``upper`` are relative to the start; ``min_gap`` is the smallest
    number of ticks between switches (≥ 1); ``horizon`` the latest last tick; ``budget``
    the most box points solved.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.synth.saccade.ticks import TickGrid
    >>> from qcontrol.synth.saccade.trims import trim_search
    >>> p = qc.Plant.thesis()
    >>> seed = qc.saccade(p, 0, 8)
    >>> out = trim_search(TickGrid.of(p, 1e-5), tuple(seed.times), tuple(seed.deltas.tolist()),
    ...                   objective="min_switches", tolerance=1e-6, lower=0, upper=8, cap=None,
    ...                   min_gap=1, horizon=7073)
    >>> sum(map(abs, out.amplitudes)), out.residual <= 1e-6
    (8, True)
    """
    seed_times = np.asarray(times, dtype=float)
    groups = ((0,), (2,)) if objective == "min_switches" else ((0, 2),)
    points = 0
    configs_seen = 0
    radius = 0
    closest = math.inf
    for extras in groups:
        configs = trim_configs(tuple(pattern), cap, extras, whole=min_gap > 1)
        configs_seen += len(configs)
        starts = [(config, layout) for config in configs
                  for layout in _layouts(grid, config, seed_times, min_gap, horizon)]
        for r in range(len(ROUNDS[2])):
            best_key, best = None, None
            for index, (config, layout) in enumerate(starts):
                width = ROUNDS[config.dims][r]
                radius = max(radius, width)
                inner = ROUNDS[config.dims][r - 1] if r else -1
                if inner >= horizon:
                    continue  # the whole shell lies beyond the horizon
                offsets = _box(config.dims, width, inner)
                if points + len(offsets) > budget:
                    return TrimResult(*(best or (None, None, math.inf)), configs_seen, points,
                                      radius, True, closest)
                points += len(offsets)
                found, near = _members(grid, config, layout, offsets, objective, tolerance,
                                       lower, upper, min_gap, horizon)
                closest = min(closest, near)
                if found is not None and (best_key is None or (found[0], index) < best_key):
                    best_key, best = (found[0], index), found[1]
            if best is not None:
                return TrimResult(*best, configs_seen, points, radius, False, closest)
    return TrimResult(None, None, math.inf, configs_seen, points, radius, False, closest)


@dataclass(frozen=True)
class _Layout:
    """Where one configuration starts: its fixed instants and the trims' Newton starts (s)."""

    fixed: np.ndarray
    x0: float
    y0: float


def _layouts(grid: TickGrid, config: TrimConfig, seed_times: np.ndarray, min_gap: int,
             horizon: int) -> list[_Layout]:
    """Starting layouts of ``config`` around the seed.

    Without a minimum interval (``min_gap <= 1``) every part starts at its parent's
    instant (the trims a tick or two away).  With one, parts at their parents' instants
    would break it, so every *satellite* (the two trims and a third-dimension part) is
    placed ``g = min_gap + _MARGIN`` ticks before or after its parent (every sign
    combination) and the whole command is re-solved to zero residual by a minimum-norm
    Gauss–Newton iteration (the first switch held at 0): a continuous zero-vibration
    command whose intervals are all at least the minimum, around which the box is searched.
    """
    tick = grid.tick
    (su, pu), (sv, pv) = config.trims
    parents = list(config.parents)
    if min_gap <= 1:
        return [_Layout(seed_times[parents], float(seed_times[pu]),
                        float(seed_times[pv] + (2 * tick if pu == pv else 0.0)))]
    amplitudes = np.asarray(config.fixed + (su, sv), dtype=float)
    owners = parents + [pu, pv]
    # satellites: parts split off a switch that stays (a repeated parent); a trim that is a
    # whole unit switch of the seed keeps its own instant
    satellites = [k for k, owner in enumerate(owners) if owner in owners[:k]]
    gap = (min_gap + _MARGIN) * tick
    found: list[_Layout] = []
    seen: set[tuple[int, ...]] = set()
    for signs in itertools.product((1, -1), repeat=len(satellites)):
        times = seed_times[owners].astype(float)
        used: dict[tuple[int, int], int] = {}
        for k, sign in zip(satellites, signs, strict=True):
            step = used.get((owners[k], sign), 0) + 1
            used[(owners[k], sign)] = step
            times[k] += sign * step * gap
        times = _closed(grid, amplitudes, times)
        if times is None:
            continue
        order = np.sort(times)
        if np.min(np.diff(order)) < (min_gap - 0.5) * tick or order[-1] - order[0] > horizon * tick:
            continue
        key = tuple(np.rint(times / tick).astype(int).tolist())
        if key in seen:
            continue
        seen.add(key)
        fixed = times[:len(config.fixed)]
        found.append(_Layout(fixed, float(times[-2]), float(times[-1])))
    return found


def _closed(grid: TickGrid, amplitudes: np.ndarray, times: np.ndarray) -> np.ndarray | None:
    """Nearest zero-residual instants (eqs 62–63) by minimum-norm Gauss–Newton, ``t₀`` held."""
    s = grid.pole
    t = times.copy()
    for _ in range(_GAUSS_NEWTON):
        e = amplitudes * np.exp(s * t)
        f = e.sum()  # eqs 62-63
        scale = np.abs(e).sum()
        if abs(f) <= 1e-12 * scale:
            return t
        d = s * e[1:]  # ∂R/∂tᵢ for i >= 1
        jac = np.stack((d.real, d.imag))
        step = -np.linalg.pinv(jac) @ np.array([f.real, f.imag])
        t[1:] += np.clip(step, -_STEP_LIMIT_S, _STEP_LIMIT_S)
    e = amplitudes * np.exp(s * t)
    return t if abs(e.sum()) <= 1e-12 * np.abs(e).sum() else None


def _members(grid: TickGrid, config: TrimConfig, layout: _Layout, offsets: np.ndarray,
             objective: str, tolerance: float, lower: int, upper: int, min_gap: int,
             horizon: int):
    """The best rounded member of one configuration over one shell of the box."""
    start_ticks = np.rint(layout.fixed / grid.tick).astype(np.int64)
    fixed_ticks = np.repeat(start_ticks[None, :], len(offsets), axis=0)
    fixed_ticks[:, list(config.moving)] += offsets
    # element-wise sum, not BLAS: the same result whatever the thread count
    alpha = np.sum(grid.phasors(fixed_ticks) * np.asarray(config.fixed, dtype=float), axis=1)
    (su, _), (sv, _) = config.trims
    x0 = np.full(len(offsets), layout.x0)
    y0 = np.full(len(offsets), layout.y0)
    x, y, ok = _newton(grid, alpha, (su, sv), x0, y0)
    rows = np.flatnonzero(ok & (np.abs(x) < horizon * grid.tick) & (np.abs(y) < horizon * grid.tick))
    if rows.size == 0:
        return None, math.inf
    amplitudes = np.asarray(config.fixed + (su, sv), dtype=float)
    kx = np.floor(x[rows] / grid.tick).astype(np.int64)
    ky = np.floor(y[rows] / grid.tick).astype(np.int64)
    best = None
    closest = math.inf
    for dx, dy in itertools.product((0, 1), repeat=2):
        ticks = np.concatenate((fixed_ticks[rows], (kx + dx)[:, None], (ky + dy)[:, None]), axis=1)
        order = np.argsort(ticks, axis=1, kind="stable")
        ticks = np.take_along_axis(ticks, order, axis=1)
        ticks -= ticks[:, :1]  # the residual at the last switch is shift-invariant
        amps = amplitudes[order]
        levels = np.cumsum(amps, axis=1)
        good = (np.all(np.diff(ticks, axis=1) >= min_gap, axis=1) & (ticks[:, -1] <= horizon)
                & (levels.min(axis=1) >= lower) & (levels.max(axis=1) <= upper))
        rows_ok = np.flatnonzero(good)
        if rows_ok.size == 0:
            continue
        value = grid.residual(ticks[rows_ok], amps[rows_ok])
        closest = min(closest, float(value.min()))
        for h in np.flatnonzero(value <= tolerance):
            row = rows_ok[h]
            last = int(ticks[row, -1])
            toggles = int(np.abs(amps[row]).sum())
            key = ((toggles, last) if objective == "min_switches" else (last, toggles)) + (
                float(value[h]), tuple(int(k) for k in ticks[row]))
            if best is None or key < best[0]:
                best = (key, (tuple(int(k) for k in ticks[row]),
                              tuple(int(a) for a in amps[row]), float(value[h])))
    return best, closest
