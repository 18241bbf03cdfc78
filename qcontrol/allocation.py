"""Unit allocation: which PZT unit of which actuator switches at each level change.

A :class:`~qcontrol.Timeline` only fixes the *net level* ``p(t)``; the hardware has two
cellular actuators of ``units_per_actuator`` (16) ON/OFF units each (§6.1), placed
antagonistically.  The convention used everywhere in qcontrol (the Timeline's, DESIGN.md):

* actuator ``0`` ("positive side") makes positive levels: at level ``p > 0`` exactly
  ``p`` of its units are ON and none of actuator ``1``;
* actuator ``1`` (the antagonist) makes negative levels: at ``p < 0`` exactly ``|p|`` of
  its units are ON and none of actuator ``0``;
* the two are never co-activated, so a move through zero first releases one side, then
  activates the other; units are numbered ``1..units_per_actuator``.

*Which* units are ON is free, and that is what a policy decides.  The fixed order of the
thesis (unit ``k`` ON iff ``|p| >= k``) hammers unit 1 with every small move; since
switching fatigues the 170 µm brass layers (§6.1, §6.3), the wear-levelling policies
spread the toggles and the ON time over all units:

``fixed``      ON: lowest-numbered OFF unit; OFF: highest-numbered ON unit (LIFO)
``fifo``       first-on-first-off: ON: the unit that has rested longest; OFF: the unit
               that has been ON longest (a queue, so every unit takes its turn)
``least_used`` ON: the OFF unit with the fewest switches so far (then least ON time);
               OFF: the ON unit with the most accumulated ON time (then most switches)

Policies are small stateless strategies (:class:`AllocationPolicy`); :func:`allocate`
applies one to a command and returns the transitions and the per-unit usage.

Allocation is a pure function of the command, so it sits at the bottom of the package:
metrics and plots count unit toggles with the same policies the export uses
(:func:`unit_switch_times`), and :mod:`qcontrol.export.intervals` checks the minimum
switching interval against them.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, Protocol

import numpy as np

__all__ = [
    "POLICIES",
    "Allocation",
    "AllocationPolicy",
    "FirstOnFirstOff",
    "FixedOrder",
    "LeastUsed",
    "UnitState",
    "UnitUsage",
    "allocate",
    "fixed_initial_units",
    "get_policy",
    "unit_switch_times",
    "unit_usage",
]


@dataclass
class UnitState:
    """Bookkeeping of one actuator's units while a command is allocated (mutable scratch).

    Arrays are indexed by ``unit - 1``.  ``last_switch`` is ``-inf`` for a unit that has
    not switched yet; ``on_since`` is meaningful only for ON units.
    """

    on: np.ndarray
    switches: np.ndarray
    on_time: np.ndarray
    on_since: np.ndarray
    last_switch: np.ndarray

    @classmethod
    def start(cls, units: int, initially_on: Sequence[int], t0: float) -> UnitState:
        """Fresh bookkeeping: ``initially_on`` (1-based units) ON since ``t0``, none switched.

        Examples
        --------
        >>> from qcontrol.allocation import UnitState
        >>> s = UnitState.start(4, [1, 2], 0.0)
        >>> s.on.tolist(), s.switches.tolist(), s.last_switch.tolist()
        ([True, True, False, False], [0, 0, 0, 0], [-inf, -inf, -inf, -inf])
        """
        on = np.zeros(units, dtype=bool)
        on[np.asarray(list(initially_on), dtype=int) - 1] = True
        return cls(
            on=on,
            switches=np.zeros(units, dtype=np.int64),
            on_time=np.zeros(units),
            on_since=np.full(units, t0),
            last_switch=np.full(units, -math.inf),
        )

    def total_on_time(self, t: float) -> np.ndarray:
        """ON time of every unit up to ``t`` (including a current ON stretch).

        Examples
        --------
        >>> from qcontrol.allocation import UnitState
        >>> s = UnitState.start(3, [1], 0.0)
        >>> s.toggle(1, 0.1)                   # unit 2 ON at 0.1 s
        >>> s.total_on_time(0.5).round(9).tolist()
        [0.5, 0.4, 0.0]
        """
        return self.on_time + np.where(self.on, t - self.on_since, 0.0)

    def toggle(self, index: int, t: float) -> None:
        """Switch unit ``index + 1`` at ``t`` (updates ON time, counts, last switch).

        Examples
        --------
        >>> from qcontrol.allocation import UnitState
        >>> s = UnitState.start(2, [1], 0.0)
        >>> s.toggle(0, 0.25)                  # unit 1 OFF after 0.25 s ON
        >>> s.on.tolist(), s.on_time.tolist(), s.switches.tolist(), s.last_switch.tolist()
        ([False, False], [0.25, 0.0], [1, 0], [0.25, -inf])
        """
        if self.on[index]:
            self.on_time[index] += t - self.on_since[index]
        else:
            self.on_since[index] = t
        self.on[index] = not self.on[index]
        self.switches[index] += 1
        self.last_switch[index] = t


class AllocationPolicy(Protocol):
    """Strategy choosing the unit to switch: returns a 0-based index into ``state``."""

    name: str

    def choose_on(self, state: UnitState, t: float) -> int:
        """Index of the OFF unit to turn ON at time ``t``.

        Examples
        --------
        >>> from qcontrol.allocation import POLICIES, UnitState
        >>> state = UnitState.start(4, [1], 0.0)      # unit 1 ON, units 2-4 OFF
        >>> state.toggle(1, 0.1); state.toggle(1, 0.2)   # unit 2 made a pulse
        >>> {name: policy.choose_on(state, 0.5) for name, policy in POLICIES.items()}   # 0-based
        {'fixed': 1, 'fifo': 2, 'least_used': 2}
        """
        ...

    def choose_off(self, state: UnitState, t: float) -> int:
        """Index of the ON unit to turn OFF at time ``t``.

        Examples
        --------
        >>> from qcontrol.allocation import POLICIES, UnitState
        >>> state = UnitState.start(4, [1, 2], 0.0)
        >>> state.toggle(1, 0.1); state.toggle(1, 0.2)   # unit 2 OFF, then ON again at 0.2 s
        >>> {name: policy.choose_off(state, 0.5) for name, policy in POLICIES.items()}   # 0-based
        {'fixed': 1, 'fifo': 0, 'least_used': 0}
        """
        ...


def _first_by(keys: Sequence[np.ndarray], candidates: np.ndarray) -> int:
    """Candidate index with the lexicographically smallest keys (ties: lowest index)."""
    order = np.lexsort(tuple(k[candidates] for k in reversed(keys)))
    return int(candidates[order[0]])


@dataclass(frozen=True)
class FixedOrder:
    """The thesis's fixed order: unit ``k`` is ON iff ``|level| >= k``.

    Examples
    --------
    >>> import numpy as np
    >>> from qcontrol.allocation import FixedOrder, UnitState
    >>> s = UnitState.start(4, [1, 2], 0.0)
    >>> FixedOrder().choose_on(s, 0.0), FixedOrder().choose_off(s, 0.0)
    (2, 1)
    """

    name: str = "fixed"

    def choose_on(self, state: UnitState, t: float) -> int:
        """The lowest-numbered OFF unit (index ``unit - 1``).

        Examples
        --------
        >>> from qcontrol.allocation import FixedOrder, UnitState
        >>> state = UnitState.start(4, [1, 3], 0.0)
        >>> FixedOrder().choose_on(state, 0.0)   # unit 2 (index 1): the lowest OFF unit
        1
        """
        return int(np.flatnonzero(~state.on)[0])

    def choose_off(self, state: UnitState, t: float) -> int:
        """The highest-numbered ON unit (last in, first out).

        Examples
        --------
        >>> from qcontrol.allocation import FixedOrder, UnitState
        >>> state = UnitState.start(4, [1, 3], 0.0)
        >>> FixedOrder().choose_off(state, 0.0)  # unit 3 (index 2): the highest ON unit
        2
        """
        return int(np.flatnonzero(state.on)[-1])


@dataclass(frozen=True)
class FirstOnFirstOff:
    """Queue order: turn ON the unit that has rested longest, OFF the one ON longest.

    Examples
    --------
    >>> from qcontrol.allocation import FirstOnFirstOff, UnitState
    >>> s = UnitState.start(3, [], 0.0)
    >>> s.toggle(0, 0.0); s.toggle(0, 0.01)   # unit 1 was used: unit 2 is next
    >>> FirstOnFirstOff().choose_on(s, 0.02)
    1
    """

    name: str = "fifo"

    def choose_on(self, state: UnitState, t: float) -> int:
        """The OFF unit that has rested longest (earliest last switch; ties: lowest).

        Examples
        --------
        >>> from qcontrol.allocation import FirstOnFirstOff, UnitState
        >>> state = UnitState.start(3, [], 0.0)
        >>> state.toggle(1, 0.0); state.toggle(1, 0.01)   # unit 2 pulsed; units 1 and 3 never switched
        >>> FirstOnFirstOff().choose_on(state, 0.02)
        0
        """
        index = np.arange(state.on.size)
        return _first_by((state.last_switch, index), np.flatnonzero(~state.on))

    def choose_off(self, state: UnitState, t: float) -> int:
        """The ON unit that has been ON longest (earliest ON; ties: lowest).

        Examples
        --------
        >>> from qcontrol.allocation import FirstOnFirstOff, UnitState
        >>> state = UnitState.start(3, [2], 0.0)
        >>> state.toggle(0, 0.01)                 # unit 1 ON at 10 ms; unit 2 ON since 0
        >>> FirstOnFirstOff().choose_off(state, 0.02)
        1
        """
        index = np.arange(state.on.size)
        return _first_by((state.on_since, index), np.flatnonzero(state.on))


@dataclass(frozen=True)
class LeastUsed:
    """Even the wear: ON the least-switched unit, OFF the unit with the most ON time.

    Examples
    --------
    >>> from qcontrol.allocation import LeastUsed, UnitState
    >>> s = UnitState.start(3, [1, 2], 0.0)
    >>> s.toggle(0, 0.5)                  # unit 1 OFF after 0.5 s ON
    >>> LeastUsed().choose_on(s, 1.0)     # unit 3 has never switched
    2
    >>> LeastUsed().choose_off(s, 1.0)    # unit 2 has been ON for 1 s
    1
    """

    name: str = "least_used"

    def choose_on(self, state: UnitState, t: float) -> int:
        """The OFF unit with the fewest switches so far (then least ON time; lowest).

        Examples
        --------
        >>> from qcontrol.allocation import LeastUsed, UnitState
        >>> state = UnitState.start(3, [], 0.0)
        >>> state.toggle(0, 0.0); state.toggle(0, 0.01); state.toggle(1, 0.02); state.toggle(1, 0.03)
        >>> LeastUsed().choose_on(state, 0.04)    # unit 3 has never switched
        2
        """
        index = np.arange(state.on.size)
        return _first_by((state.switches, state.total_on_time(t), index), np.flatnonzero(~state.on))

    def choose_off(self, state: UnitState, t: float) -> int:
        """The ON unit with the most accumulated ON time (then most switches; lowest).

        Examples
        --------
        >>> from qcontrol.allocation import LeastUsed, UnitState
        >>> state = UnitState.start(3, [1, 2], 0.0)
        >>> state.toggle(0, 0.1); state.toggle(0, 0.3)   # unit 1 was OFF for 0.2 s
        >>> LeastUsed().choose_off(state, 0.5)            # unit 2: ON for 0.5 s against 0.3 s
        1
        """
        index = np.arange(state.on.size)
        keys = (-state.total_on_time(t), -state.switches, index)
        return _first_by(keys, np.flatnonzero(state.on))


#: the registered policies by name (read-only)
POLICIES: Mapping[str, AllocationPolicy] = MappingProxyType(
    {p.name: p for p in (FixedOrder(), FirstOnFirstOff(), LeastUsed())}
)


def get_policy(policy: str | AllocationPolicy) -> AllocationPolicy:
    """The policy called ``policy`` (or ``policy`` itself if it is a strategy object).

    Examples
    --------
    >>> from qcontrol.allocation import get_policy
    >>> get_policy("fifo").name
    'fifo'
    """
    if isinstance(policy, str):
        if policy not in POLICIES:
            raise ValueError(f"{policy=} is not an allocation policy; choose one of {', '.join(POLICIES)}")
        return POLICIES[policy]
    if not (hasattr(policy, "choose_on") and hasattr(policy, "choose_off") and hasattr(policy, "name")):
        raise ValueError(f"{policy=} must be a policy name or have name, choose_on and choose_off")
    return policy


def fixed_initial_units(initial_level: int) -> tuple[tuple[int, int], ...]:
    """The ``(actuator, unit)`` pairs ON at ``initial_level`` in the fixed order.

    Examples
    --------
    >>> from qcontrol.allocation import fixed_initial_units
    >>> fixed_initial_units(2), fixed_initial_units(-1), fixed_initial_units(0)
    (((0, 1), (0, 2)), ((1, 1),), ())
    """
    actuator = 0 if initial_level > 0 else 1
    return tuple((actuator, k) for k in range(1, abs(int(initial_level)) + 1))


@dataclass(frozen=True)
class UnitUsage:
    """Per-unit wear of a command: switch counts, ON time, shortest toggle interval.

    Arrays have shape ``(2, units_per_actuator)``: row 0 is the positive-side actuator,
    row 1 the antagonist; column ``k - 1`` is unit ``k``.

    Attributes
    ----------
    switch_counts : ndarray of int
        Toggles of each unit.
    on_time_s : ndarray of float
        Time each unit spent ON between the start and ``horizon_s``.
    min_interval_s : ndarray of float
        Shortest gap between two consecutive toggles of each unit (inf if < 2 toggles).
    horizon_s : float
        End of the ON-time accounting (default: the last transition).
    """

    switch_counts: np.ndarray
    on_time_s: np.ndarray
    min_interval_s: np.ndarray
    horizon_s: float

    @property
    def max_switches(self) -> int:
        """Toggles of the most-switched unit (what fatigue is driven by)."""
        return int(self.switch_counts.max()) if self.switch_counts.size else 0

    @property
    def total_switches(self) -> int:
        """All toggles (``Timeline.n_switches``, independent of the policy)."""
        return int(self.switch_counts.sum())

    @property
    def max_on_time_s(self) -> float:
        """ON time of the unit that was ON longest."""
        return float(self.on_time_s.max()) if self.on_time_s.size else 0.0

    def to_text(self) -> str:
        """Table of the units that switched or were ON (one line per actuator).

        Examples
        --------
        >>> import qcontrol as qc
        >>> from qcontrol.export import allocate
        >>> print(allocate(qc.Timeline(times=[0.0, 0.01], deltas=[2, -1])).usage.to_text())
        actuator 0 switches: 1:1 2:2
        actuator 0 ON time [ms]: 1:10.000 2:10.000
        """
        lines = []
        for actuator in range(self.switch_counts.shape[0]):
            used = np.flatnonzero((self.switch_counts[actuator] > 0) | (self.on_time_s[actuator] > 0))
            if used.size == 0:
                continue
            counts = " ".join(f"{k + 1}:{self.switch_counts[actuator, k]}" for k in used)
            on = " ".join(f"{k + 1}:{self.on_time_s[actuator, k] * 1e3:.3f}" for k in used)
            lines += [f"actuator {actuator} switches: {counts}", f"actuator {actuator} ON time [ms]: {on}"]
        return "\n".join(lines) if lines else "no unit switched or was ON"


@dataclass(frozen=True)
class Allocation:
    """Per-unit transitions of a command under one policy (row order = execution order).

    Attributes
    ----------
    time : ndarray of float
        Instant of each transition (s); several rows share the instant of one event.
    actuator, unit, state, level : ndarray of int
        Actuator (0 positive side, 1 antagonist), unit (1-based), new state (1 ON,
        0 OFF), and the net level after the row.
    event : ndarray of int
        Index of the command event each row belongs to.
    initial_units : tuple of (actuator, unit)
        Units ON before the first row.
    policy : str
        Name of the policy used.
    usage : UnitUsage
        Switch counts, ON time and shortest intervals per unit.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.export import allocate
    >>> a = allocate(qc.Timeline(times=[0.0, 0.01], deltas=[2, -1]), "fifo")
    >>> a.n_rows, a.unit.tolist(), a.state.tolist(), a.level.tolist(), a.event.tolist()
    (3, [1, 2, 1], [1, 1, 0], [1, 2, 1], [0, 0, 1])
    """

    time: np.ndarray
    actuator: np.ndarray
    unit: np.ndarray
    state: np.ndarray
    level: np.ndarray
    event: np.ndarray
    initial_units: tuple[tuple[int, int], ...]
    policy: str
    usage: UnitUsage

    @property
    def n_rows(self) -> int:
        """Number of unit transitions."""
        return int(self.time.size)


def _steps(before: int, after: int) -> list[tuple[int, bool]]:
    """(actuator, turn_on) of each single-unit step from ``before`` to ``after``.

    The level moves monotonically, releasing one side before the other is activated.
    """
    out = []
    level = before
    while level != after:
        if after > level:
            out.append((1, False) if level < 0 else (0, True))
            level += 1
        else:
            out.append((0, False) if level > 0 else (1, True))
            level -= 1
    return out


def allocate(
    command,
    policy: str | AllocationPolicy = "fixed",
    *,
    times: np.ndarray | Sequence[float] | None = None,
    units_per_actuator: int | None = None,
    initial_units: Sequence[tuple[int, int]] | None = None,
    horizon: float | None = None,
) -> Allocation:
    """Turn a command's level changes into per-unit ON/OFF transitions.

    Parameters
    ----------
    command : Timeline
        The command (``times``, integer ``deltas``, ``initial_level``).
    policy : str or AllocationPolicy
        ``"fixed"`` (thesis order), ``"fifo"`` (first-on-first-off) or
        ``"least_used"``; or a strategy object.
    times : array_like, optional
        Instants to use instead of ``command.times`` (e.g. tick-snapped ones).
    units_per_actuator : int, optional
        Units per actuator (default: the command's plant's, else 16).
    initial_units : sequence of (actuator, unit), optional
        Units ON before the first event (default: the fixed-order set of the initial
        level); their number must match the initial level.
    horizon : float, optional
        End of the ON-time accounting (default: the last event).

    Returns
    -------
    Allocation

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.export import allocate
    >>> tl = qc.Timeline(times=[0.0, 0.01, 0.02, 0.03], deltas=[1, -1, 1, -1])
    >>> allocate(tl, "fixed").unit.tolist(), allocate(tl, "fifo").unit.tolist()
    ([1, 1, 1, 1], [1, 1, 2, 2])
    """
    pol = get_policy(policy)
    event_times = np.asarray(command.times if times is None else times, dtype=float)
    deltas = np.asarray(command.deltas)
    if event_times.shape != deltas.shape:
        raise ValueError(f"times has {event_times.size} entries but the command has {deltas.size} events")
    if units_per_actuator is None:
        plant = getattr(command, "plant", None)
        units_per_actuator = plant.units_per_actuator if plant is not None else 16
    units = int(units_per_actuator)
    p0 = int(command.initial_level)
    start = fixed_initial_units(p0) if initial_units is None else tuple(
        (int(a), int(u)) for a, u in initial_units
    )
    _check_initial(start, p0, units)
    t0 = float(event_times[0]) if event_times.size else 0.0
    states = [
        UnitState.start(units, [u for a, u in start if a == side], t0) for side in (0, 1)
    ]
    rows: list[tuple[float, int, int, int, int, int]] = []
    level = p0
    for i, (t, delta) in enumerate(zip(event_times.tolist(), deltas.tolist(), strict=True)):
        for side, turn_on in _steps(level, level + int(delta)):
            state = states[side]
            if turn_on and state.on.all() or not turn_on and not state.on.any():
                raise ValueError(
                    f"event {i} at t={t!r} s needs more than {units} units on actuator {side}"
                )
            index = pol.choose_on(state, t) if turn_on else pol.choose_off(state, t)
            if bool(state.on[index]) == turn_on:
                raise ValueError(f"policy {pol.name!r} chose unit {index + 1}, which is already "
                                 f"{'ON' if turn_on else 'OFF'}")
            state.toggle(index, t)
            level += 1 if (side == 0) == turn_on else -1
            rows.append((t, side, index + 1, int(turn_on), level, i))
    end = float(event_times[-1]) if event_times.size else t0
    horizon_s = end if horizon is None else float(horizon)
    columns = list(zip(*rows, strict=True)) if rows else [()] * 6
    time = np.asarray(columns[0], dtype=float)
    actuator = np.asarray(columns[1], dtype=np.int64)
    unit = np.asarray(columns[2], dtype=np.int64)
    usage = unit_usage(time, actuator, unit, units=units, initial_units=start,
                       start=t0, horizon=horizon_s)
    return Allocation(
        time=time,
        actuator=actuator,
        unit=unit,
        state=np.asarray(columns[3], dtype=np.int64),
        level=np.asarray(columns[4], dtype=np.int64),
        event=np.asarray(columns[5], dtype=np.int64),
        initial_units=start,
        policy=pol.name,
        usage=usage,
    )


def _check_initial(start: tuple[tuple[int, int], ...], level: int, units: int) -> None:
    if abs(level) > units:
        raise ValueError(f"initial_level={level} needs more than units_per_actuator={units} units")
    if len(set(start)) != len(start):
        raise ValueError(f"initial_units={start!r} lists a unit twice")
    for actuator, unit in start:
        if actuator not in (0, 1) or not 1 <= unit <= units:
            raise ValueError(f"initial_units entry {(actuator, unit)!r} must be (0 or 1, 1..{units})")
    on = [sum(1 for a, _ in start if a == side) for side in (0, 1)]
    expected = [max(level, 0), max(-level, 0)]
    if on != expected:
        raise ValueError(
            f"initial_units={start!r} has {on[0]} ON on actuator 0 and {on[1]} on actuator 1; "
            f"initial level {level} needs {expected[0]} and {expected[1]}"
        )


def unit_usage(
    time: np.ndarray,
    actuator: np.ndarray,
    unit: np.ndarray,
    *,
    units: int,
    initial_units: Sequence[tuple[int, int]] = (),
    start: float = 0.0,
    horizon: float | None = None,
) -> UnitUsage:
    """Switch counts, ON time and shortest toggle interval of every unit from transitions.

    Rows toggle the named unit; ``initial_units`` are ON at ``start``.

    Examples
    --------
    >>> import numpy as np
    >>> from qcontrol.allocation import unit_usage
    >>> u = unit_usage(np.array([0.0, 0.004]), np.array([0, 0]), np.array([1, 1]), units=2)
    >>> u.switch_counts.tolist(), u.on_time_s.tolist(), float(u.min_interval_s[0, 0])
    ([[2, 0], [0, 0]], [[0.004, 0.0], [0.0, 0.0]], 0.004)
    """
    time = np.asarray(time, dtype=float)
    horizon_s = (float(time[-1]) if time.size else start) if horizon is None else float(horizon)
    counts = np.zeros((2, units), dtype=np.int64)
    on_time = np.zeros((2, units))
    min_gap = np.full((2, units), math.inf)
    for side in (0, 1):
        for k in range(1, units + 1):
            mine = time[(actuator == side) & (unit == k)]
            counts[side, k - 1] = mine.size
            if mine.size > 1:
                min_gap[side, k - 1] = float(np.diff(mine).min())
            # ON stretches alternate with OFF ones, starting from the initial state
            edges = np.concatenate(([start], np.minimum(mine, horizon_s), [horizon_s]))
            spans = np.clip(np.diff(edges), 0.0, None)
            first_on = 0 if (side, k) in set(map(tuple, initial_units)) else 1
            on_time[side, k - 1] = float(spans[first_on::2].sum())
    return UnitUsage(counts, on_time, min_gap, horizon_s)


def unit_switch_times(command: Any, policy: str | AllocationPolicy = "fixed"
                      ) -> dict[tuple[int, int], np.ndarray]:
    """Toggle instants of every unit that toggles, under ``policy``: the one per-unit
    bookkeeping of the package (metrics, plots and export all count with it).

    Keys are ``(actuator, unit)``: actuator 0 makes positive levels, 1 the antagonist;
    units are 1-based.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.allocation import unit_switch_times
    >>> tl = qc.Timeline(times=[0.0, 0.01, 0.02], deltas=[2, -1, 1])
    >>> {k: v.tolist() for k, v in unit_switch_times(tl).items()}
    {(0, 1): [0.0], (0, 2): [0.0, 0.01, 0.02]}
    >>> {k: v.tolist() for k, v in unit_switch_times(tl, "fifo").items()}
    {(0, 1): [0.0, 0.01], (0, 2): [0.0], (0, 3): [0.02]}
    """
    rows = allocate(command, policy)
    out: dict[tuple[int, int], list[float]] = {}
    for t, side, unit in zip(rows.time.tolist(), rows.actuator.tolist(), rows.unit.tolist(),
                             strict=True):
        out.setdefault((side, unit), []).append(t)
    return {key: np.asarray(out[key]) for key in sorted(out)}
