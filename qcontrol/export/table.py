"""The switching table: one row per unit transition, the value every format is a view of.

Columns (DESIGN.md): ``tick, time_s, actuator, unit, state, level``

* ``tick``     controller tick of the transition (``time_s = tick · tick_s``)
* ``actuator`` 0 = positive-side actuator, 1 = antagonist (see :mod:`.allocation`)
* ``unit``     1..units_per_actuator
* ``state``    1 = switch ON, 0 = switch OFF
* ``level``    the commanded net level *after* that row

Rows of one tick are executed in table order and move the level monotonically from the
level before the tick to the level after it (never co-activating the two actuators).
The table is validated on construction exactly as the device validates an upload, so a
table object, a file read back and an accepted upload obey the same rules.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from qcontrol.allocation import (
    AllocationPolicy,
    UnitUsage,
    allocate,
    fixed_initial_units,
    get_policy,
    unit_usage,
)
from qcontrol.durations import DEFAULT_MIN_INTERVAL_S
from qcontrol.export.intervals import interval_conflict, policies_meeting_interval
from qcontrol.export.quantize import (
    DEFAULT_TICK_S,
    parse_interval,
    parse_tick,
    shown_seconds,
    snap_ticks,
    tick_times,
)
from qcontrol.export.wire import pack_header, pack_rows, table_crc
from qcontrol.plant import Plant
from qcontrol.ticks import timeline_from_ticks
from qcontrol.timeline import Exposure, Timeline, exposure_windows, json_data

__all__ = [
    "COLUMNS",
    "DEFAULT_MIN_INTERVAL_S",
    "TABLE_FORMAT",
    "SwitchingTable",
    "build_table",
    "timeline_hash",
]

TABLE_FORMAT = "qcontrol.switching_table/1"
COLUMNS = ("tick", "time_s", "actuator", "unit", "state", "level")


def timeline_hash(timeline: Timeline) -> str:
    """SHA-256 of the timeline's canonical JSON (sorted keys, no spaces): its identity.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.export import timeline_hash
    >>> len(timeline_hash(qc.Timeline.step(0, 4)))
    64
    """
    text = json.dumps(timeline.to_dict(), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _column(name: str, values: Any, dtype: type) -> np.ndarray:
    try:
        raw = np.asarray(values)
        if raw.size and raw.dtype.kind not in "iu":
            as_float = raw.astype(float)
            if not np.all(np.isfinite(as_float)) or not np.all(as_float == np.round(as_float)):
                raise ValueError
        out = np.asarray(values, dtype=dtype).reshape(-1)
    except (TypeError, ValueError, OverflowError):
        raise ValueError(f"column {name!r} must hold integers, got {values!r}") from None
    out.setflags(write=False)
    return out


def _json_plain(value: Any) -> Any:
    if isinstance(value, Mapping):
        return {k: _json_plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_plain(v) for v in value]
    return value


@dataclass(frozen=True, eq=False)
class SwitchingTable:
    """Immutable, validated switching table (see the module docstring for the columns).

    Build one with :func:`build_table` (or :meth:`from_timeline`); formats read and write
    it (:mod:`qcontrol.export.formats`).  ``time_s`` is derived: ``tick · tick_s``.

    Parameters
    ----------
    tick, actuator, unit, state, level : array_like of int
        The rows.
    tick_s : float
        Tick period in seconds (default 10 µs, the thesis's 100 kHz controller).
    initial_level, min_level, max_level : int
        Level before the first row and the bounds every row must respect.
    units_per_actuator : int
        Units per actuator (16).
    initial_units : sequence of (actuator, unit)
        Units ON before the first row (default: fixed order of ``initial_level``).
    min_interval_s : float
        Shortest allowed gap between two toggles of one unit (0 disables the check).
    policy : str
        Allocation policy that produced the rows.
    plant : Plant or None
        Design plant of the source timeline.
    source_sha256 : str
        :func:`timeline_hash` of the source timeline ("" if none).
    exposures : tuple of Exposure
        Camera windows of the source timeline (not quantized).
    timeline_meta : mapping
        Metadata of the source timeline (so :meth:`to_timeline` reproduces it).

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.export import build_table
    >>> table = build_table(qc.Timeline(times=[0.0, 0.012], deltas=[3, 1]))
    >>> table.n_rows, table.tick.tolist(), table.level.tolist()
    (4, [0, 0, 0, 1200], [1, 2, 3, 4])
    >>> table.to_timeline() == qc.Timeline(times=[0.0, 0.012], deltas=[3, 1])
    True
    """

    tick: np.ndarray
    actuator: np.ndarray
    unit: np.ndarray
    state: np.ndarray
    level: np.ndarray
    tick_s: float = DEFAULT_TICK_S
    initial_level: int = 0
    min_level: int = 0
    max_level: int = 16
    units_per_actuator: int = 16
    initial_units: tuple[tuple[int, int], ...] | None = None
    min_interval_s: float = 0.0
    policy: str = "fixed"
    plant: Plant | None = None
    source_sha256: str = ""
    exposures: tuple[Exposure, ...] = ()
    timeline_meta: Mapping[str, Any] = field(default_factory=lambda: MappingProxyType({}))

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        for name, dtype in (("tick", np.int64), ("actuator", np.int64), ("unit", np.int64),
                            ("state", np.int64), ("level", np.int64)):
            set_(self, name, _column(name, getattr(self, name), dtype))
        sizes = {name: getattr(self, name).size for name in ("tick", "actuator", "unit", "state", "level")}
        if len(set(sizes.values())) != 1:
            raise ValueError(f"columns must have equal lengths, got {sizes}")
        tick_s = float(self.tick_s)
        if not (math.isfinite(tick_s) and tick_s > 0):
            raise ValueError(f"tick_s={self.tick_s!r} must be a positive period in seconds")
        set_(self, "tick_s", tick_s)
        for name in ("initial_level", "min_level", "max_level", "units_per_actuator"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
                raise ValueError(f"{name}={value!r} must be an integer")
            set_(self, name, int(value))
        if self.units_per_actuator < 1:
            raise ValueError(f"units_per_actuator={self.units_per_actuator} must be >= 1")
        if not self.min_level <= self.initial_level <= self.max_level:
            raise ValueError(f"initial_level={self.initial_level} is outside [{self.min_level}, "
                             f"{self.max_level}]")
        interval = float(self.min_interval_s)
        if not (math.isfinite(interval) and interval >= 0):
            raise ValueError(f"min_interval_s={self.min_interval_s!r} must be >= 0")
        set_(self, "min_interval_s", interval)
        start = (fixed_initial_units(self.initial_level) if self.initial_units is None
                 else tuple(sorted((int(a), int(u)) for a, u in self.initial_units)))
        set_(self, "initial_units", start)
        if self.plant is not None and not isinstance(self.plant, Plant):
            raise ValueError(f"plant must be a qcontrol.Plant or None, got {self.plant!r}")
        set_(self, "exposures", exposure_windows(self.exposures))
        set_(self, "timeline_meta", json_data(dict(self.timeline_meta), "timeline_meta"))
        if not isinstance(self.policy, str) or not self.policy:
            raise ValueError(f"policy={self.policy!r} must be a non-empty name")
        if not isinstance(self.source_sha256, str):
            raise ValueError(f"source_sha256={self.source_sha256!r} must be a string")
        self._check_rows()

    # ------------------------------------------------------------------ validation
    def _check_rows(self) -> None:
        """Replay the rows: the checks firmware makes before it accepts a table."""
        units = self.units_per_actuator
        ticks = self.tick.tolist()
        on = [[False] * (units + 1) for _ in range(2)]
        for a, u in self.initial_units:
            if a not in (0, 1) or not 1 <= u <= units:
                raise ValueError(f"initial_units entry {(a, u)!r} must be (0 or 1, 1..{units})")
            on[a][u] = True
        if sum(on[0]) - sum(on[1]) != self.initial_level or (any(on[0]) and any(on[1])):
            raise ValueError(f"initial_units={self.initial_units!r} do not make initial_level="
                             f"{self.initial_level} on one actuator")
        last_toggle: dict[tuple[int, int], int] = {}
        level = self.initial_level
        direction = 0
        for i, (t, a, u, s, lv) in enumerate(zip(ticks, self.actuator.tolist(), self.unit.tolist(),
                                                 self.state.tolist(), self.level.tolist(), strict=True)):
            where = self._where(i, t, a, u)
            if not 0 <= t < 2**32:
                raise ValueError(f"{where}: tick must be in [0, 2**32)")
            if i and t < ticks[i - 1]:
                raise ValueError(f"{where}: ticks must not decrease (previous row is at tick {ticks[i - 1]})")
            if i == 0 or t != ticks[i - 1]:
                direction = 0
            if a not in (0, 1):
                raise ValueError(f"{where}: actuator must be 0 (positive side) or 1 (antagonist)")
            if not 1 <= u <= units:
                raise ValueError(f"{where}: unit must be in 1..{units}")
            if s not in (0, 1):
                raise ValueError(f"{where}: state must be 1 (ON) or 0 (OFF), got {s}")
            if on[a][u] == bool(s):
                raise ValueError(f"{where}: the unit is already {'ON' if s else 'OFF'}")
            if last_toggle.get((a, u)) == t:
                raise ValueError(f"{where}: the unit toggles twice in one tick")
            if s and any(on[1 - a][1:]):
                raise ValueError(f"{where}: switching ON while the other actuator has units ON "
                                 "(the pair is never co-activated)")
            on[a][u] = bool(s)
            last_toggle[(a, u)] = t
            step = 1 if (a == 0) == bool(s) else -1
            if direction and step != direction:
                raise ValueError(f"{where}: rows of tick {t} move the level both up and down")
            direction = step
            level += step
            if lv != level:
                raise ValueError(f"{where}: level column says {lv} but the units give {level}")
            if not self.min_level <= level <= self.max_level:
                raise ValueError(f"{where}: level {level} is outside the bounds "
                                 f"[{self.min_level}, {self.max_level}]")
        self.check_unit_interval(self.min_interval_ticks)

    def _where(self, i: int, t: int, a: int, u: int) -> str:
        return f"row {i} (tick {t}, t={self._time(t)} s, actuator {a}, unit {u})"

    def _time(self, tick: int) -> str:
        return repr(float(tick_times([tick], self.tick_s)[0]))

    def check_unit_interval(self, min_ticks: int, *, rule: str = "the minimum switching interval") -> None:
        """Refuse (``ValueError``) a unit toggling less than ``min_ticks`` ticks after its
        previous toggle, saying whether another allocation policy can help.

        If no allocation can meet the interval (:func:`~qcontrol.export.intervals.interval_conflict`,
        e.g. a 0→1→0 pulse shorter than it), the message says so and points to designing
        with a minimum pulse width; otherwise it names the policies that meet it.

        Examples
        --------
        >>> import qcontrol as qc
        >>> from qcontrol.export import build_table
        >>> pulse = qc.Timeline(times=[0.0, 0.5e-3], deltas=[1, -1])
        >>> table = build_table(pulse, min_interval_s=None)
        >>> table.check_unit_interval(90)
        Traceback (most recent call last):
        ...
        ValueError: row 1 (tick 50, t=0.0005 s, actuator 0, unit 1): toggles 0.5 ms after its previous
        toggle at t=0.0 s (an ON pulse 0.5 ms wide), below the minimum switching interval 0.9 ms (90
        ticks); no allocation policy can fix this: at t=0.0005 s actuator 0 must switch 1 unit OFF and
        none has rested 0.9 ms since its last switch (the best-rested one would make an ON pulse of 0.5
        ms, from t=0.0 s to t=0.0005 s). Design the command with a minimum pulse width, e.g.
        qc.pursuit(..., min_on_time_s=0.0009), or lower the minimum interval (min_interval_s,
        --min-interval) if the hardware allows
        """
        if min_ticks <= 0:
            return
        last: dict[tuple[int, int], tuple[int, int]] = {}
        rows = zip(self.tick.tolist(), self.actuator.tolist(), self.unit.tolist(), self.state.tolist(),
                   strict=True)
        for i, (t, a, u, s) in enumerate(rows):
            previous = last.get((a, u))
            last[(a, u)] = (t, s)
            if previous is None or t - previous[0] >= min_ticks:
                continue
            width = (t - previous[0]) * self.tick_s * 1e3
            kind = "an ON pulse" if previous[1] else "an OFF gap"
            raise ValueError(
                f"{self._where(i, t, a, u)}: toggles {width:.6g} ms after its previous toggle at "
                f"t={self._time(previous[0])} s ({kind} {width:.6g} ms wide), below {rule} "
                f"{min_ticks * self.tick_s * 1e3:.6g} ms ({min_ticks} ticks); "
                f"{self._interval_advice(min_ticks)}")

    def _interval_advice(self, min_ticks: int) -> str:
        conflict = interval_conflict(self.tick.tolist(), self.actuator.tolist(), self.state.tolist(),
                                     units=self.units_per_actuator, initial_units=self.initial_units,
                                     min_ticks=min_ticks)
        interval_ms = f"{min_ticks * self.tick_s * 1e3:.6g}"
        if conflict is not None:
            side = "ON" if conflict.turn_on else "OFF"
            units = f"{conflict.needed} unit" + ("s" if conflict.needed > 1 else "")
            rested = "none has" if conflict.ready == 0 else \
                f"only {conflict.ready} {'has' if conflict.ready == 1 else 'have'}"
            width_ms = f"{conflict.width_ticks * self.tick_s * 1e3:.6g}"
            pulse = "ON pulse" if not conflict.turn_on else "OFF gap"
            text = (f"no allocation policy can fix this: at t={self._time(conflict.tick)} s actuator "
                    f"{conflict.actuator} must switch {units} {side} and {rested} rested {interval_ms} ms "
                    f"since its last switch (the best-rested one would make an {pulse} of {width_ms} ms, from "
                    f"t={self._time(conflict.blocking_tick)} s to t={self._time(conflict.tick)} s). ")
            if conflict.turn_on:
                return text + ("Separate the switches, or lower the minimum interval (min_interval_s, "
                               "--min-interval) if the hardware allows")
            seconds = float(f"{min_ticks * self.tick_s:.12g}")
            # the pursuit design option that keeps every ON stay of a unit this long (qcontrol.synth.pursuit)
            return text + (f"Design the command with a minimum pulse width, e.g. qc.pursuit(..., "
                           f"min_on_time_s={seconds!r}), or lower the minimum interval (min_interval_s, "
                           "--min-interval) if the hardware allows")
        timeline = self.to_timeline()
        events = np.rint(timeline.times / self.tick_s).astype(np.int64)
        fits = policies_meeting_interval(events, timeline.deltas, initial_level=self.initial_level,
                                         units=self.units_per_actuator, initial_units=self.initial_units,
                                         min_ticks=min_ticks)
        # some allocation meets it, so 'fifo' does (it always takes the best-rested unit)
        others = [repr(name) for name in fits if name != "fifo"]
        also = f" (also {', '.join(others)})" if others else ""
        return (f"the allocation policy 'fifo'{also} spreads the toggles over other units and meets it: "
                "policy='fifo', --policy fifo")

    # ------------------------------------------------------------------ constructors
    @classmethod
    def from_timeline(cls, timeline: Timeline, **options: Any) -> SwitchingTable:
        """Same as :func:`build_table` (``SwitchingTable.from_timeline(tl, tick_s=...)``).

        Examples
        --------
        >>> import qcontrol as qc
        >>> from qcontrol.export import SwitchingTable, build_table
        >>> tl = qc.Timeline(times=[0.0, 0.002], deltas=[1, 1])
        >>> SwitchingTable.from_timeline(tl, policy="fifo") == build_table(tl, policy="fifo")
        True
        """
        return build_table(timeline, **options)

    def replace(self, **changes: Any) -> SwitchingTable:
        """Copy with fields changed (validated again).

        Examples
        --------
        >>> import qcontrol as qc
        >>> from qcontrol.export import build_table
        >>> table = build_table(qc.Timeline(times=[0.0, 0.0005], deltas=[1, -1]), min_interval_s=None)
        >>> table.replace(min_interval_s=0.9e-3)   # doctest: +ELLIPSIS
        Traceback (most recent call last):
        ...
        ValueError: row 1 (tick 50, t=0.0005 s, actuator 0, unit 1): toggles 0.5 ms after its previous ...
        """
        fields = {name: getattr(self, name) for name in self.__dataclass_fields__}
        fields.update(changes)
        return SwitchingTable(**fields)

    # ------------------------------------------------------------------ queries
    @property
    def n_rows(self) -> int:
        """Number of unit transitions."""
        return int(self.tick.size)

    @property
    def time_s(self) -> np.ndarray:
        """Instant of every row, ``tick · tick_s`` (seconds; exact decimal, see
        :func:`~qcontrol.export.quantize.tick_times`)."""
        return tick_times(self.tick, self.tick_s)

    @property
    def final_level(self) -> int:
        """Level after the last row."""
        return int(self.level[-1]) if self.n_rows else self.initial_level

    @property
    def min_interval_ticks(self) -> int:
        """``min_interval_s`` in whole ticks (rounded up; a float-rounding slack of 1e-9)."""
        return int(math.ceil(self.min_interval_s / self.tick_s - 1e-9)) if self.min_interval_s else 0

    @property
    def tick_ns(self) -> int:
        """Tick period in whole nanoseconds (the binary/device form); refuses fractions."""
        ns = self.tick_s * 1e9
        if abs(ns - round(ns)) > 1e-6 * max(1.0, ns) or round(ns) < 1 or round(ns) >= 2**32:
            raise ValueError(f"tick_s={self.tick_s!r} is not a whole number of nanoseconds "
                             "(< 2**32); the binary table and the device need one")
        return int(round(ns))

    def final_units(self) -> tuple[tuple[int, int], ...]:
        """``(actuator, unit)`` pairs ON after the last row (start of a follow-up table).

        Examples
        --------
        >>> import qcontrol as qc
        >>> from qcontrol.export import build_table
        >>> build_table(qc.Timeline(times=[0.0, 0.01], deltas=[3, -1])).final_units()
        ((0, 1), (0, 2))
        """
        on = set(self.initial_units)
        for a, u, s in zip(self.actuator.tolist(), self.unit.tolist(), self.state.tolist(), strict=True):
            (on.add if s else on.discard)((a, u))
        return tuple(sorted(on))

    def usage(self, horizon: float | None = None) -> UnitUsage:
        """Per-unit switch counts, ON time (to ``horizon``, default last row) and gaps.

        Examples
        --------
        >>> import qcontrol as qc
        >>> from qcontrol.export import build_table
        >>> u = build_table(qc.Timeline(times=[0.0, 0.01], deltas=[2, -1])).usage()
        >>> u.switch_counts[0, :3].tolist()
        [1, 2, 0]
        """
        start = float(self.time_s[0]) if self.n_rows else 0.0
        return unit_usage(self.time_s, self.actuator, self.unit, units=self.units_per_actuator,
                          initial_units=self.initial_units, start=start, horizon=horizon)

    def to_timeline(self) -> Timeline:
        """The (tick-quantized) Timeline this table executes, with the source's fields.

        Rows of one tick become one event; the level bounds, plant, exposures and
        metadata come from the table, so ``build_table(tl).to_timeline()`` equals ``tl``
        with its switch instants snapped to the tick.

        Examples
        --------
        >>> import qcontrol as qc
        >>> from qcontrol.export import build_table
        >>> tl = qc.Timeline(times=[0.0, 0.0123456], deltas=[3, 1])
        >>> back = build_table(tl, tick_s="1ms").to_timeline()
        >>> back.times.tolist(), back.deltas.tolist()
        ([0.0, 0.012], [3, 1])
        """
        return timeline_from_ticks(self.tick, self.level, self.tick_s,
                                   initial_level=self.initial_level, min_level=self.min_level,
                                   max_level=self.max_level, exposures=self.exposures,
                                   plant=self.plant, meta=self.timeline_meta)

    def rows(self) -> list[tuple[int, float, int, int, int, int]]:
        """The rows as ``(tick, time_s, actuator, unit, state, level)`` tuples.

        Examples
        --------
        >>> import qcontrol as qc
        >>> from qcontrol.export import build_table
        >>> build_table(qc.Timeline(times=[0.02089], deltas=[1])).rows()
        [(2089, 0.02089, 0, 1, 1, 1)]
        """
        return list(zip(self.tick.tolist(), self.time_s.tolist(), self.actuator.tolist(),
                        self.unit.tolist(), self.state.tolist(), self.level.tolist(), strict=True))

    # ------------------------------------------------------------------ binary form
    def initial_mask(self, actuator: int) -> int:
        """Bit mask of the units of ``actuator`` ON before the first row (bit ``k − 1`` = unit ``k``).

        Examples
        --------
        >>> import qcontrol as qc
        >>> from qcontrol.export import build_table
        >>> t = build_table(qc.Timeline(times=[0.0], deltas=[-1], initial_level=3))
        >>> bin(t.initial_mask(0)), t.initial_mask(1)
        ('0b111', 0)
        """
        return sum(1 << (u - 1) for a, u in self.initial_units if a == actuator)

    def header_bytes(self) -> bytes:
        """The binary header the protocol's BEGIN sends (:func:`qcontrol.export.wire.pack_header`).

        Examples
        --------
        >>> import qcontrol as qc
        >>> from qcontrol.export import build_table
        >>> len(build_table(qc.Timeline(times=[0.0, 0.01], deltas=[2, 1])).header_bytes())
        24
        """
        return pack_header(self)

    def row_bytes(self, start: int = 0, stop: int | None = None) -> bytes:
        """Rows ``start:stop`` in the binary form (:func:`qcontrol.export.wire.pack_rows`).

        Examples
        --------
        >>> import qcontrol as qc
        >>> from qcontrol.export import build_table
        >>> build_table(qc.Timeline(times=[0.01], deltas=[-1], min_level=-16)).row_bytes().hex()
        'e8030000010101ff'
        """
        return pack_rows(self, start, stop)

    def checksum(self) -> int:
        """CRC-32 of the binary form (:func:`qcontrol.export.wire.table_crc`): the protocol's
        VERIFY compares it with the device's; exported files carry it.

        Examples
        --------
        >>> import zlib, qcontrol as qc
        >>> from qcontrol.export import build_table
        >>> t = build_table(qc.Timeline(times=[0.0], deltas=[2]))
        >>> t.checksum() == zlib.crc32(t.header_bytes() + t.row_bytes())
        True
        """
        return table_crc(self)

    # ------------------------------------------------------------------ dunder
    def __eq__(self, other: object) -> bool:
        if not isinstance(other, SwitchingTable):
            return NotImplemented
        same_arrays = all(np.array_equal(getattr(self, n), getattr(other, n))
                          for n in ("tick", "actuator", "unit", "state", "level"))
        return same_arrays and all(
            (_json_plain(getattr(self, n)) == _json_plain(getattr(other, n)))
            for n in self.__dataclass_fields__ if n not in ("tick", "actuator", "unit", "state", "level")
        )

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return (f"SwitchingTable(n_rows={self.n_rows}, tick_s={self.tick_s!r}, policy={self.policy!r}, "
                f"levels {self.initial_level}->{self.final_level}, bounds [{self.min_level}, "
                f"{self.max_level}])")


def build_table(
    timeline: Timeline,
    *,
    tick_s: float | str = DEFAULT_TICK_S,
    policy: str | AllocationPolicy = "fixed",
    min_interval_s: float | str | None = DEFAULT_MIN_INTERVAL_S,
    plant: Plant | None = None,
    initial_units: Sequence[tuple[int, int]] | None = None,
    plant_origin: str | None = None,
) -> SwitchingTable:
    """Switching table of a timeline: snap to the tick, allocate units, check, freeze.

    Parameters
    ----------
    timeline : Timeline
        The command (switch instants must be >= 0).
    tick_s : float or str
        Controller tick (default 10 µs; strings like ``"2.5us"`` accepted).
    policy : str or AllocationPolicy
        ``"fixed"`` (thesis), ``"fifo"`` or ``"least_used"`` (wear levelling).
    min_interval_s : float, str or None
        Minimum interval between two toggles of one unit in seconds (default 0.9 ms,
        §4.1.2; strings like ``"0.9ms"`` accepted, as for ``tick_s``); ``None``, 0 or
        ``"off"`` disables the check.  The policy changes per-unit intervals, so a
        table the fixed order refuses may pass with ``fifo``.
    plant : Plant, optional
        Carried into the table's metadata (default: the timeline's); its
        ``units_per_actuator`` and level bounds are enforced.
    initial_units : sequence of (actuator, unit), optional
        Units ON at the start (default: fixed order of the initial level).
    plant_origin : str, optional
        Where the plant came from, for the bounds error (e.g. ``"--plant eye.yaml"``);
        default: the timeline's plant, or the plant passed as ``plant=``.

    Raises
    ------
    ValueError
        On a tick collision, a negative switch instant, a unit toggling faster than
        ``min_interval_s``, or levels outside the plant's bounds.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.export import build_table
    >>> pulses = qc.Timeline(times=[0.0, 0.002, 0.004, 0.006], deltas=[1, 1, -1, -1])
    >>> build_table(pulses, policy="fifo").unit.tolist()
    [1, 2, 1, 2]
    """
    tick = parse_tick(tick_s)
    if isinstance(min_interval_s, str):
        min_interval_s = parse_interval(min_interval_s, name="min_interval_s")
    design_plant = plant if plant is not None else timeline.plant
    units = design_plant.units_per_actuator if design_plant is not None else 16
    if design_plant is not None:
        lo, hi = design_plant.min_level, design_plant.max_level
        source = plant_origin or ("the plant passed as plant=" if plant is not None and plant != timeline.plant
                                  else "the timeline's plant")
        levels = np.concatenate(([timeline.initial_level], timeline.levels))
        bad = np.flatnonzero((levels < lo) | (levels > hi))
        if bad.size:
            i = int(bad[0])
            where = "the initial level" if i == 0 else (
                f"event {i - 1} at t={shown_seconds(timeline.times[i - 1])} s "
                f"(delta {int(timeline.deltas[i - 1]):+d})")
            raise ValueError(f"{where} reaches level {int(levels[i])}, outside the bounds [{lo}, {hi}] of "
                             f"{source} ({design_plant.describe()})")
    ticks = snap_ticks(timeline.times, tick)
    allocation = allocate(timeline, get_policy(policy), times=ticks * tick, units_per_actuator=units,
                          initial_units=initial_units)
    row_ticks = ticks[allocation.event] if allocation.n_rows else np.zeros(0, dtype=np.int64)
    return SwitchingTable(
        tick=row_ticks,
        actuator=allocation.actuator,
        unit=allocation.unit,
        state=allocation.state,
        level=allocation.level,
        tick_s=tick,
        initial_level=timeline.initial_level,
        min_level=timeline.min_level,
        max_level=timeline.max_level,
        units_per_actuator=units,
        initial_units=allocation.initial_units,
        min_interval_s=min_interval_s or 0.0,
        policy=allocation.policy,
        plant=design_plant,
        source_sha256=timeline_hash(timeline),
        exposures=timeline.exposures,
        timeline_meta=timeline.meta,
    )
