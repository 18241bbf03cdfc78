"""The drivers' minimum switching interval inside Algorithm 1 (§4.1.2, ``min_on_time_s``).

A unit of the thesis's drivers switches every 0.9 ms at the fastest.  Within one increment
only some stays are served by a single unit (:func:`constrained_sides`); those must last
the interval, so an OFF instant that would make one shorter is moved to the admissible
instant with the smallest target error (:func:`limit_off_instant`), or the design stops
with :class:`IntervalLimitError`.  Algorithm 1 itself is :mod:`.tracking`.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

__all__ = [
    "INTERVAL_TOLERANCE",
    "IntervalLimitError",
    "admissible_off",
    "constrained_sides",
    "last_switch",
    "limit_off_instant",
    "on_durations",
    "on_side",
]

#: level: largest target miss accepted when the drivers' limit moves an OFF instant (the
#: 0.9 ms limit costs at most 0.02 level on Table 13 and on random increments)
INTERVAL_TOLERANCE = 0.05


class IntervalLimitError(ValueError):
    """The drivers' switching limit moves primitive ``j``'s OFF instant too far from eq 59.

    With ``min_interval`` (``min_on_time_s``) the root of eq 59 may make a stay shorter
    than the limit; the OFF instant then moves to the admissible instant nearest the
    target.  When that misses the target by more than ``interval_tolerance`` the command
    would be useless, so this is raised instead.

    Attributes
    ----------
    primitive : int
        ``j`` (1-based).
    time : float
        The target instant ``t_on,j+1`` (s).
    miss : float
        Achieved minus target position at ``time`` (levels, signed).
    t_off : float
        The admissible OFF instant nearest the target (s).
    min_interval, tolerance : float
        The limit (s) and the accepted miss (levels).

    Examples
    --------
    >>> from qcontrol.synth.pursuit.on_time import IntervalLimitError
    >>> error = IntervalLimitError(3, 0.0556, -0.2, 0.0389, 0.01, 0.05, 0.6407)
    >>> error.primitive, round(error.miss * error.degrees_per_level, 5)
    (3, -0.12814)
    """

    def __init__(self, primitive: int, time: float, miss: float, t_off: float,
                 min_interval: float, tolerance: float, degrees_per_level: float) -> None:
        self.primitive = primitive
        self.time = time
        self.miss = miss
        self.t_off = t_off
        self.min_interval = min_interval
        self.tolerance = tolerance
        self.degrees_per_level = degrees_per_level
        super().__init__(
            f"primitive j={primitive} (target at t={time * 1e3:.3f} ms): with min_on_time_s="
            f"{min_interval:g} s the admissible OFF instant nearest the target "
            f"({t_off * 1e3:.3f} ms) misses it by {miss:+.4f} level "
            f"({miss * degrees_per_level:+.4f} deg), more than interval_tolerance="
            f"{tolerance:g} level; use fewer pulses (longer primitives, wider pulses), a "
            f"smaller min_on_time_s, or interval_tolerance >= {abs(miss):.4g} to accept it")


def last_switch(switches: dict[float, int], before: float) -> float:
    """Latest instant ``< before`` at which the merged command really switches.

    Examples
    --------
    >>> from qcontrol.synth.pursuit.on_time import last_switch
    >>> last_switch({0.0: 1, 0.01: 0, 0.02: -1}, 0.015)   # 0.01 cancelled: no real switch
    0.0
    """
    real = [t for t, d in switches.items() if d != 0 and t < before]
    return max(real) if real else -math.inf


def on_side(start_level: int, direction: int) -> int:
    """Normalised level (0 = ``Θ_k``, 1 = ``Θ_k+1``) at which the increment's unit is ON.

    The unit is ON on the side of larger ``|level|`` (0 → 1: at 1; 1 → 0: at 0 in the
    normalised coordinate; the antagonist's −1 → 0: at 0).

    Examples
    --------
    >>> from qcontrol.synth.pursuit.on_time import on_side
    >>> on_side(0, 1), on_side(1, -1), on_side(-1, 1), on_side(0, -1)
    (1, 0, 0, 1)
    """
    return 1 if abs(start_level + direction) > abs(start_level) else 0


def constrained_sides(start_level: int, direction: int, units_per_actuator: int
                      ) -> tuple[int, ...]:
    """Normalised levels (0 = ``Θ_k``, 1 = ``Θ_k+1``) whose stays one unit serves alone.

    The increment toggles one unit of the actuator on the side of its outer level
    (``|level|`` larger: the positive actuator for ``k ↔ k+1 ≥ 1``, the antagonist for
    ``−k ↔ −k−1``).  At the outer level ``|outer|`` of its units are ON, at the inner one
    ``units − |inner|`` are OFF.  Leaving a level toggles one of those candidates; if
    there is only one, it is the unit that has just switched to get there, so every
    stay on that level is a gap between two switches of one unit and must last the
    drivers' minimum interval:

    * the outer level of ``0 ↔ ±1`` (one unit ON);
    * the inner level of ``±(n−1) ↔ ±n`` (one unit OFF), ``n = units_per_actuator``;
    * both for a one-unit actuator.

    If neither side is single-unit, the outer (ON) side is constrained; the other side
    is then always served by a unit that rested through a constrained stay (a
    first-on-first-off allocation picks it), so one constrained side suffices.

    Examples
    --------
    >>> from qcontrol.synth.pursuit.on_time import constrained_sides
    >>> constrained_sides(0, 1, 16), constrained_sides(1, -1, 16), constrained_sides(4, 1, 16)
    ((1,), (0,), (1,))
    >>> constrained_sides(15, 1, 16), constrained_sides(16, -1, 16), constrained_sides(-15, -1, 16)
    ((0,), (1,), (0,))
    >>> constrained_sides(0, 1, 1)
    (0, 1)
    """
    outer_side = on_side(start_level, direction)
    inner = min(abs(start_level), abs(start_level + direction))
    sides = set()
    if inner + 1 == 1:  # one unit ON at the outer level: it must switch OFF again
        sides.add(outer_side)
    if units_per_actuator - inner == 1:  # one unit OFF at the inner level: it must switch ON
        sides.add(1 - outer_side)
    return tuple(sorted(sides or {outer_side}))


def on_durations(times: np.ndarray | list[float], deltas: np.ndarray | list[int], *,
                 on_level: int = 1) -> np.ndarray:
    """How long the level sits on the side ``on_level`` each time it gets there (s).

    Within one increment the normalised level alternates between 0 (``Θ_k``) and 1
    (``Θ_k+1``), starting at 0.  On a side of :func:`constrained_sides` every stay is
    the time between two switches of one unit, whatever the allocation (on the ON side
    :func:`on_side` of ``0 ↔ ±1`` the unit's ON time); stays on the other side can be
    served by a *different* unit each time under a wear-levelling allocation.  A stay
    still open at the last switch (or before the first) is not included.

    Examples
    --------
    >>> from qcontrol.synth.pursuit.on_time import on_durations
    >>> on_durations([0.0, 0.002, 0.01, 0.0105, 0.03], [1, -1, 1, -1, 1]).tolist()
    [0.002, 0.0005]
    """
    times = np.asarray(times, dtype=float)
    levels = np.cumsum(np.asarray(deltas))
    stays = np.flatnonzero(levels[:-1] == on_level)
    return times[stays + 1] - times[stays]


def admissible_off(switches: dict[float, int], start: float, a_on: int, a_off: int, end: float,
                next_on: int, interval: float, sides: tuple[int, ...]
                ) -> Callable[[float], bool]:
    """Whether an OFF instant keeps every stay on the ``sides`` ``interval`` long.

    Examples
    --------
    >>> from qcontrol.synth.pursuit.on_time import admissible_off
    >>> ok = admissible_off({}, 0.0, 1, -1, 0.02, 0, 0.005, (1,))   # a pulse from t = 0
    >>> ok(0.002), ok(0.006)
    (False, True)
    """

    def check(t_off: float) -> bool:
        trial = dict(switches)
        if a_on:
            trial[start] = trial.get(start, 0) + a_on
        trial[t_off] = trial.get(t_off, 0) + a_off
        real = sorted((t, d) for t, d in trial.items() if d != 0)
        if not real:
            return True
        times = [t for t, _ in real]
        deltas = [d for _, d in real]
        if next_on:  # the next primitive steps at `end`: it closes the current stay
            if times[-1] == end:
                times, deltas = times[:-1], deltas[:-1]  # ... or cancels this step
            else:
                times, deltas = times + [end], deltas + [next_on]
        return all(bool(np.all(on_durations(times, deltas, on_level=side) >= interval - 1e-12))
                   for side in sides)

    return check


def limit_off_instant(t_off: float, miss: Callable[[float], float], switches: dict[float, int], *,
                      primitive: int, start: float, end: float, steps: tuple[int, int, int],
                      min_interval: float, sides: tuple[int, ...], interval_tolerance: float,
                      degrees_per_level: float) -> float | None:
    """The OFF instant that keeps the drivers' minimum interval, or ``None`` if ``t_off``
    already does.

    ``miss(t)`` is the target error of an OFF at ``t``; ``steps`` are the primitive's ON
    and OFF steps and the next primitive's ON step.  The moved instant is the admissible
    candidate with the smallest miss; beyond ``interval_tolerance`` an
    :class:`IntervalLimitError` is raised.

    Examples
    --------
    >>> from qcontrol.synth.pursuit.on_time import limit_off_instant
    >>> kw = dict(primitive=1, start=0.0, end=0.02, steps=(1, -1, 0), min_interval=0.005,
    ...           sides=(1,), interval_tolerance=0.5, degrees_per_level=0.6407)
    >>> limit_off_instant(0.002, lambda t: t - 0.003, {}, **kw)   # too short a pulse: to 5 ms
    0.005
    >>> limit_off_instant(0.008, lambda t: t - 0.003, {}, **kw) is None
    True
    """
    a_on, a_off, next_on = steps
    admissible = admissible_off(switches, start, a_on, a_off, end, next_on, min_interval, sides)
    if admissible(t_off):
        return None
    candidates = [t for t in (start, end, start + min_interval, end - min_interval,
                              last_switch(switches, start) + min_interval)
                  if start <= t <= end and admissible(t)]
    if not candidates:
        raise ValueError(
            f"primitive j={primitive}: no OFF instant in [{start * 1e3:.3f}, "
            f"{end * 1e3:.3f}] ms keeps every stay on the single-unit side(s) "
            f"{sides} for {min_interval=} s; use fewer pulses")
    moved = min(candidates, key=lambda t: (abs(miss(t)), t))
    missed = miss(moved)
    if abs(missed) > interval_tolerance:
        raise IntervalLimitError(primitive, end, missed, moved, min_interval, interval_tolerance,
                                 degrees_per_level)
    return moved
