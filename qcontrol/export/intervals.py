"""The per-unit minimum switching interval (§4.1.2): which allocations can meet it.

The minimum switching interval (§4.1.2) is a per-unit rule, so the allocation decides
whether a command meets it.  :func:`interval_conflict` answers exactly whether *any*
allocation can.  A unit that has rested long enough stays eligible until it switches, so
which eligible units serve a switch never changes what is possible later: a command is
feasible iff at every switch enough units in the right state have rested, whatever was
chosen before.  It follows that ``fifo`` (always the best-rested unit) meets the interval
whenever any allocation does; a 0→1→0 pulse shorter than the interval, whose one unit must
switch ON and OFF again, is refused under every allocation.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from qcontrol.allocation import POLICIES, allocate
from qcontrol.timeline import Timeline

__all__ = ["IntervalConflict", "interval_conflict", "policies_meeting_interval"]


@dataclass(frozen=True)
class IntervalConflict:
    """A switch instant at which *no* allocation meets the minimum switching interval.

    At ``tick``, actuator ``actuator`` must switch ``needed`` units ON (``turn_on``) or
    OFF, but only ``ready`` units in that state have rested ``min_ticks``; the best
    candidate left last switched at ``blocking_tick`` (``width_ticks = tick −
    blocking_tick < min_ticks``: the too-short ON pulse, or OFF gap, it would make).
    Ticks are in the table's tick.

    Examples
    --------
    >>> from qcontrol.export.intervals import interval_conflict
    >>> c = interval_conflict([0, 65], [0, 0], [1, 0], units=16, min_ticks=90)   # 0 -> 1 -> 0 in 65 ticks
    >>> c.tick, c.blocking_tick, c.width_ticks, c.turn_on, c.needed, c.ready
    (65, 0, 65, False, 1, 0)
    """

    tick: int
    actuator: int
    turn_on: bool
    needed: int
    ready: int
    blocking_tick: int
    min_ticks: int

    @property
    def width_ticks(self) -> int:
        """Length of the too-short pulse (ON) or gap (OFF) in ticks."""
        return self.tick - self.blocking_tick


_NEVER = -(2**62)  # "has not switched yet": always rested long enough


def interval_conflict(
    tick: Sequence[int],
    actuator: Sequence[int],
    state: Sequence[int],
    *,
    units: int,
    initial_units: Sequence[tuple[int, int]] = (),
    min_ticks: int,
) -> IntervalConflict | None:
    """The first switch that no allocation can serve within ``min_ticks``, or ``None``.

    Only the rows' ticks, actuators and directions matter (which unit a row names is
    the allocation's choice, re-made here).  Every switch takes eligible units (last
    switch ≥ ``min_ticks`` ago); since an eligible unit stays eligible until it switches,
    the choice among them does not matter and the answer is exact (see the module
    docstring; tests/test_export.py checks it against an exhaustive search).

    Parameters
    ----------
    tick, actuator, state : sequence of int
        The rows (non-decreasing ticks; state 1 ON, 0 OFF).
    units : int
        Units per actuator.
    initial_units : sequence of (actuator, unit)
        Units ON before the first row (never switched: always eligible).
    min_ticks : int
        Minimum interval between two switches of one unit, in ticks (a unit never
        switches twice in one tick, even for 0).

    Examples
    --------
    >>> from qcontrol.export.intervals import interval_conflict
    >>> # 0 -> 1 at 0, 1 -> 2 at 100, 2 -> 1 at 150: the unit ON since 0 can be released
    >>> interval_conflict([0, 100, 150], [0, 0, 0], [1, 1, 0], units=16, min_ticks=90) is None
    True
    """
    gap = max(int(min_ticks), 1)
    pools = {(side, on): [] for side in (0, 1) for on in (True, False)}
    initially = {(int(a), int(u)) for a, u in initial_units}
    for side in (0, 1):
        for k in range(1, units + 1):
            pools[(side, (side, k) in initially)].append(_NEVER)
    rows = list(zip(tick, actuator, state, strict=True))
    i = 0
    while i < len(rows):
        t = int(rows[i][0])
        groups: dict[tuple[int, bool], int] = {}
        while i < len(rows) and int(rows[i][0]) == t:
            _, a, s = rows[i]
            groups[(int(a), bool(s))] = groups.get((int(a), bool(s)), 0) + 1
            i += 1
        for (side, turn_on), needed in sorted(groups.items(), key=lambda g: g[0][1]):  # OFFs first
            source = pools[(side, not turn_on)]  # units now in the other state
            source.sort()
            ready = [x for x in source if t - x >= gap]
            if len(ready) < needed:
                waiting = [x for x in source if t - x < gap]
                return IntervalConflict(t, side, turn_on, needed, len(ready),
                                        min(waiting) if waiting else t, int(min_ticks))
            for x in ready[:needed]:  # any eligible units: they all stay eligible until switched
                source.remove(x)
            pools[(side, turn_on)].extend([t] * needed)
    return None


def policies_meeting_interval(
    tick: Sequence[int],
    deltas: Sequence[int],
    *,
    initial_level: int,
    units: int,
    initial_units: Sequence[tuple[int, int]] | None = None,
    min_ticks: int,
) -> tuple[str, ...]:
    """Names of the registered :data:`POLICIES` whose allocation meets ``min_ticks``.

    ``tick`` are the (strictly increasing) event ticks and ``deltas`` their level changes.

    Examples
    --------
    >>> from qcontrol.export.intervals import policies_meeting_interval
    >>> policies_meeting_interval([0, 100, 150], [1, 1, -1], initial_level=0, units=16, min_ticks=90)
    ('fifo', 'least_used')
    """
    command = Timeline(times=np.asarray(tick, dtype=float), deltas=deltas, initial_level=initial_level,
                       min_level=-units, max_level=units)
    out = []
    for name, policy in POLICIES.items():
        try:
            usage = allocate(command, policy, units_per_actuator=units, initial_units=initial_units).usage
        except ValueError:
            continue
        if not usage.min_interval_s.size or float(usage.min_interval_s.min()) >= max(min_ticks, 1):
            out.append(name)
    return tuple(out)
