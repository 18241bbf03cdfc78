"""The ``Timeline``: the one currency between synthesis, simulation, export and vision.

A Timeline is an immutable, validated sequence of switch instants with nonzero integer
level changes (``u(t) = p0 + Σ Aᵢ·1(t − tᵢ)``, eq 3), the initial level, the level
bounds, optional exposure windows, an optional design plant and free metadata.

Conventions
-----------
* Times are seconds, strictly increasing; several units switching at one instant are a
  single event with ``|delta| > 1``.
* ``levels_at(t)`` is right-continuous: a switch at ``t`` is already applied at ``t``.
* Unit bookkeeping uses the thesis's *fixed order*: unit ``+k`` (k-th unit of the
  actuator that makes positive levels) is ON exactly when the level is ``>= k``; unit
  ``-k`` (antagonist) is ON when the level is ``<= -k``.  Other allocation policies
  (wear levelling) live in the export module.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from qcontrol.allocation import unit_switch_times
from qcontrol.plant import Plant
from qcontrol.validate import integer

__all__ = ["Exposure", "Timeline", "TIMELINE_FORMAT", "exposure_windows", "json_data"]

TIMELINE_FORMAT = "qcontrol.timeline/1"
_MAX_DELTA = 2**31  # far beyond any level range; keeps int64 sums exact
_FORMAT_RE = re.compile(r"^qcontrol\.timeline/(\d+)(?:\.(\d+))?$")


@dataclass(frozen=True)
class Exposure:
    """One camera exposure window ``[start, end)`` in seconds.

    Examples
    --------
    >>> from qcontrol import Exposure
    >>> Exposure(0.1, 0.133).duration
    0.033
    """

    start: float
    end: float
    label: str = ""

    def __post_init__(self) -> None:
        for name in ("start", "end"):
            value = getattr(self, name)
            try:
                if isinstance(value, bool):  # JSON/YAML `true` is not a time
                    raise TypeError
                number = float(value)
            except (TypeError, ValueError):
                raise ValueError(f"exposure {name}={value!r} must be a number") from None
            if not math.isfinite(number):
                raise ValueError(f"exposure {name}={value!r} must be finite")
            object.__setattr__(self, name, number)
        if not self.end > self.start:
            raise ValueError(f"exposure end={self.end!r} must be after start={self.start!r}")

    @property
    def duration(self) -> float:
        """Length of the window in seconds."""
        return round(self.end - self.start, 15)

    def to_dict(self) -> dict[str, Any]:
        """Plain-data form (an item of the ``exposures`` list of Timeline JSON).

        Examples
        --------
        >>> from qcontrol import Exposure
        >>> Exposure(0.1, 0.133, "frame 1").to_dict()
        {'start': 0.1, 'end': 0.133, 'label': 'frame 1'}
        >>> Exposure(0.0, 0.01).to_dict()  # an empty label is left out
        {'start': 0.0, 'end': 0.01}
        """
        data: dict[str, Any] = {"start": self.start, "end": self.end}
        if self.label:
            data["label"] = self.label
        return data


def _freeze(array: np.ndarray) -> np.ndarray:
    array.setflags(write=False)
    return array


#: largest |t| of a switch instant (s): a command lasts seconds, a hardware table at most
#: hours; bounded so a mistyped 1e300 is an error, not a 300-digit time in every report
MAX_TIME_S = 1e6


def _as_times(values: Any) -> np.ndarray:
    try:
        times = np.array(values, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ValueError(f"times must be a sequence of numbers, got {values!r}") from None
    if not isinstance(values, np.ndarray) or values.dtype.kind in "bO":  # JSON `true` is no time
        items = np.asarray(values, dtype=object).reshape(-1)
        flags = [isinstance(v, (bool, np.bool_)) for v in items]
        if any(flags):
            i = flags.index(True)
            raise ValueError(f"times[{i}]={items[i]!r} must be a number, not a boolean")
    bad = np.flatnonzero(~np.isfinite(times))
    if bad.size:
        i = int(bad[0])
        raise ValueError(f"times[{i}]={float(times[i])!r} is not finite")
    bad = np.flatnonzero(np.abs(times) > MAX_TIME_S)
    if bad.size:
        i = int(bad[0])
        raise ValueError(f"times[{i}]={float(times[i]):.6g} s is beyond the limit of "
                         f"+-{MAX_TIME_S:g} s (about 11.6 days) for a switch instant")
    step = np.diff(times)
    bad = np.flatnonzero(step <= 0)
    if bad.size:
        i = int(bad[0])
        raise ValueError(
            f"times must increase strictly: times[{i + 1}]={float(times[i + 1])!r} is not after "
            f"times[{i}]={float(times[i])!r} (merge simultaneous switches into one delta, or use "
            "Timeline.from_steps)"
        )
    return times


def _as_deltas(values: Any, times: np.ndarray | None = None) -> np.ndarray:
    raw = np.array(values, dtype=object).reshape(-1)
    out = np.empty(raw.size, dtype=np.int64)
    for i, value in enumerate(raw):
        try:
            out[i] = _as_delta(i, value)
        except ValueError as error:
            if times is not None and i < times.size:
                raise ValueError(f"event {i} at t={float(times[i])!r} s: {error}") from None
            raise
    return out


def _as_delta(i: int, value: Any) -> int:
    """One level change as an integer (``ValueError`` naming ``deltas[i]`` otherwise)."""
    if isinstance(value, bool):
        raise ValueError(f"deltas[{i}]={value!r} must be a nonzero integer")
    if isinstance(value, (int, np.integer)):
        number = int(value)
    else:
        try:
            as_float = float(value)
        except (TypeError, ValueError):
            raise ValueError(f"deltas[{i}]={value!r} must be a nonzero integer") from None
        if not (math.isfinite(as_float) and as_float.is_integer()):
            raise ValueError(
                f"deltas[{i}]={value!r} must be a nonzero integer: the units are ON/OFF, "
                "so a level changes by whole units only"
            )
        number = int(as_float)
    if number == 0:
        raise ValueError(f"deltas[{i}] is 0: every event must change the level")
    if abs(number) > _MAX_DELTA:
        raise ValueError(f"deltas[{i}]={number} is far outside any level range "
                         f"(|delta| <= {_MAX_DELTA})")
    return number


def _as_int(name: str, value: Any) -> int:
    return integer(name, value)  # the shared rule (qcontrol.validate): no bools, no floats


def json_data(value: Any, where: str) -> Any:
    """Deep, read-only copy of plain JSON data (``meta``); raise, naming ``where``, if
    something is not JSON-serialisable.  Shared by every value object that carries
    metadata (Timeline, SwitchingTable).

    Examples
    --------
    >>> from qcontrol.timeline import json_data
    >>> dict(json_data({"pattern": [2, 1, 1]}, "meta"))
    {'pattern': (2, 1, 1)}
    >>> json_data({"bad": float("nan")}, "meta")
    Traceback (most recent call last):
    ...
    ValueError: meta.bad=nan is not finite (JSON cannot hold it)
    """
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        if not math.isfinite(float(value)):
            raise ValueError(f"{where}={value!r} is not finite (JSON cannot hold it)")
        return float(value)
    if isinstance(value, Mapping):
        out = {}
        for key, item in value.items():
            if not isinstance(key, str):
                raise ValueError(f"{where}: key {key!r} must be a string")
            out[key] = json_data(item, f"{where}.{key}")
        return MappingProxyType(out)
    if isinstance(value, (list, tuple)):
        return tuple(json_data(item, f"{where}[{i}]") for i, item in enumerate(value))
    raise ValueError(f"{where}={value!r} is not plain JSON data")


def _thaw(value: Any) -> Any:
    if isinstance(value, Mapping):
        return {k: _thaw(v) for k, v in value.items()}
    if isinstance(value, tuple):
        return [_thaw(v) for v in value]
    return value


@dataclass(frozen=True, eq=False)
class Timeline:
    """Immutable switching command: ``u(t) = initial_level + Σ deltas[i]·1(t − times[i])``.

    Parameters
    ----------
    times : array_like of float
        Switch instants in seconds, strictly increasing, finite.
    deltas : array_like of int
        Nonzero integer level change at each instant (several units may switch at once).
    initial_level : int
        Level before the first switch; the plant is at rest there.
    min_level, max_level : int
        Bounds every running level must respect.
    exposures : sequence of Exposure or (start, end) pairs
        Camera exposure windows, sorted and non-overlapping.
    plant : Plant or None
        The model the command was designed on (carried into JSON and exports).
    meta : mapping
        Free JSON-serialisable metadata (method, objective, provenance, ...).

    Examples
    --------
    >>> import qcontrol as qc
    >>> tl = qc.Timeline(times=[0.0, 0.012], deltas=[3, 1], initial_level=0,
    ...                  min_level=0, max_level=16)
    >>> tl.n_switches, tl.final_level, int(tl.levels_at(0.005))
    (4, 4, 3)
    >>> qc.Timeline.from_json(tl.to_json()) == tl
    True
    """

    times: np.ndarray
    deltas: np.ndarray
    initial_level: int = 0
    min_level: int = 0
    max_level: int = 16
    exposures: tuple[Exposure, ...] = ()
    plant: Plant | None = None
    meta: Mapping[str, Any] = field(default_factory=lambda: MappingProxyType({}))

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        times = _as_times(self.times)
        deltas = _as_deltas(self.deltas, times)
        if times.size != deltas.size:
            raise ValueError(
                f"times has {times.size} entries but deltas has {deltas.size}; "
                "they must pair up one to one"
            )
        set_(self, "times", _freeze(times))
        set_(self, "deltas", _freeze(deltas))
        lo = _as_int("min_level", self.min_level)
        hi = _as_int("max_level", self.max_level)
        if lo > hi:
            raise ValueError(f"min_level={lo} must not exceed max_level={hi}")
        set_(self, "min_level", lo)
        set_(self, "max_level", hi)
        p0 = _as_int("initial_level", self.initial_level)
        if not lo <= p0 <= hi:
            raise ValueError(f"initial_level={p0} is outside the bounds [{lo}, {hi}]")
        set_(self, "initial_level", p0)
        levels = p0 + np.cumsum(deltas)
        bad = np.flatnonzero((levels < lo) | (levels > hi))
        if bad.size:
            i = int(bad[0])
            raise ValueError(
                f"event {i} at t={float(times[i])!r} s (delta {int(deltas[i]):+d}) takes the level to "
                f"{int(levels[i])}, outside the bounds [{lo}, {hi}] (min_level, max_level)"
            )
        set_(self, "exposures", exposure_windows(self.exposures))
        if self.plant is not None and not isinstance(self.plant, Plant):
            raise ValueError(f"plant must be a qcontrol.Plant or None, got {self.plant!r}")
        if not isinstance(self.meta, Mapping):
            raise ValueError(f"meta={self.meta!r} must be a mapping (a JSON object)")
        set_(self, "meta", json_data(dict(self.meta), "meta"))

    # ------------------------------------------------------------------ constructors
    @classmethod
    def from_steps(
        cls,
        times: Sequence[float],
        deltas: Sequence[int],
        **fields: Any,
    ) -> Timeline:
        """Build from unsorted steps, merging simultaneous ones.

        Steps at the same instant are added; an instant whose changes cancel (e.g. one
        unit ON and one OFF at once) is dropped, since a unit cannot toggle in zero time.

        Examples
        --------
        >>> import qcontrol as qc
        >>> tl = qc.Timeline.from_steps([0.02, 0.0, 0.02], [1, 2, -1])
        >>> tl.times.tolist(), tl.deltas.tolist()
        ([0.0], [2])
        """
        times_arr = np.asarray(times, dtype=float).reshape(-1)
        deltas_arr = _as_deltas(deltas) if len(deltas) else np.zeros(0, dtype=np.int64)
        if times_arr.size != deltas_arr.size:
            raise ValueError(
                f"times has {times_arr.size} entries but deltas has {deltas_arr.size}"
            )
        if times_arr.size and not np.all(np.isfinite(times_arr)):
            i = int(np.flatnonzero(~np.isfinite(times_arr))[0])
            raise ValueError(f"times[{i}]={float(times_arr[i])!r} is not finite")
        unique, inverse = np.unique(times_arr, return_inverse=True)
        merged = np.zeros(unique.size, dtype=np.int64)
        np.add.at(merged, inverse, deltas_arr)
        keep = merged != 0
        return cls(times=unique[keep], deltas=merged[keep], **fields)

    @classmethod
    def step(cls, start_level: int, target_level: int, *, at: float = 0.0, **fields: Any):
        """A single step from ``start_level`` to ``target_level`` at time ``at``.

        Examples
        --------
        >>> import qcontrol as qc
        >>> qc.Timeline.step(0, 4).deltas.tolist()
        [4]
        >>> qc.Timeline.step(0, 4.5)
        Traceback (most recent call last):
        ...
        ValueError: target_level=4.5 must be an integer
        """
        start_level = integer("start_level", start_level)
        target_level = integer("target_level", target_level)
        delta = target_level - start_level
        times, deltas = ([at], [delta]) if delta else ([], [])
        fields.setdefault("min_level", min(0, start_level, target_level))
        fields.setdefault("max_level", max(16, start_level, target_level))
        return cls(times=times, deltas=deltas, initial_level=start_level, **fields)

    def replace(self, **changes: Any) -> Timeline:
        """Copy with fields changed (validated again).

        Examples
        --------
        >>> import qcontrol as qc
        >>> tl = qc.Timeline(times=[0.0], deltas=[2])
        >>> tl.replace(initial_level=1).final_level
        3
        >>> tl.replace(max_level=1)
        Traceback (most recent call last):
        ...
        ValueError: event 0 at t=0.0 s (delta +2) takes the level to 2, outside the bounds [0, 1]
        (min_level, max_level)
        """
        fields = {
            "times": self.times,
            "deltas": self.deltas,
            "initial_level": self.initial_level,
            "min_level": self.min_level,
            "max_level": self.max_level,
            "exposures": self.exposures,
            "plant": self.plant,
            "meta": self.meta,
        }
        fields.update(changes)
        return Timeline(**fields)

    def with_meta(self, **meta: Any) -> Timeline:
        """Copy with metadata keys added or replaced.

        Examples
        --------
        >>> import qcontrol as qc
        >>> tl = qc.Timeline(times=[0.0], deltas=[1], meta={"method": "step"})
        >>> dict(tl.with_meta(note="demo").meta)
        {'method': 'step', 'note': 'demo'}
        """
        merged = _thaw(self.meta)
        merged.update(meta)
        return self.replace(meta=merged)

    # ------------------------------------------------------------------ queries
    @property
    def n_events(self) -> int:
        """Number of switch instants."""
        return int(self.times.size)

    @property
    def n_switches(self) -> int:
        """Number of unit toggles ``Σ |delta|`` (the quantity MSDSVS minimises)."""
        return int(np.abs(self.deltas).sum())

    @property
    def final_level(self) -> int:
        """Level after the last switch."""
        return int(self.initial_level + self.deltas.sum())

    @property
    def start_time(self) -> float:
        """Time of the first switch (0.0 for an empty timeline)."""
        return float(self.times[0]) if self.times.size else 0.0

    @property
    def end_time(self) -> float:
        """Time of the last switch (0.0 for an empty timeline)."""
        return float(self.times[-1]) if self.times.size else 0.0

    @property
    def levels(self) -> np.ndarray:
        """Level after each event (same length as ``times``)."""
        return self.initial_level + np.cumsum(self.deltas)

    @property
    def switches_per_instant(self) -> np.ndarray:
        """Units toggled at each event, ``|delta|``."""
        return np.abs(self.deltas)

    def levels_at(self, t: np.ndarray | Sequence[float] | float) -> np.ndarray:
        """Commanded level at time(s) ``t`` (right-continuous).

        Examples
        --------
        >>> import qcontrol as qc
        >>> tl = qc.Timeline(times=[0.0, 0.01], deltas=[2, -1])
        >>> tl.levels_at([-1.0, 0.0, 0.005, 0.01]).tolist()
        [0, 2, 2, 1]
        """
        t = np.asarray(t, dtype=float)
        index = np.searchsorted(self.times, t, side="right")
        steps = np.concatenate(([self.initial_level], self.levels))
        return steps[index]

    def unit_switch_times(self, policy: str = "fixed") -> dict[tuple[int, int], np.ndarray]:
        """Toggle instants of every unit that toggles, under an allocation ``policy``
        (default the thesis's fixed order; :func:`qcontrol.allocation.unit_switch_times`,
        the same bookkeeping the switching-table export uses).

        Keys are ``(actuator, unit)``: actuator 0 makes positive levels, 1 the antagonist.

        Examples
        --------
        >>> import qcontrol as qc
        >>> tl = qc.Timeline(times=[0.0, 0.01, 0.02], deltas=[2, -1, 1])
        >>> {k: v.tolist() for k, v in tl.unit_switch_times().items()}
        {(0, 1): [0.0], (0, 2): [0.0, 0.01, 0.02]}
        """
        return unit_switch_times(self, policy)

    def unit_switch_counts(self, policy: str = "fixed") -> dict[tuple[int, int], int]:
        """Number of toggles of each unit under an allocation ``policy`` (default fixed).

        Examples
        --------
        >>> import qcontrol as qc
        >>> qc.Timeline(times=[0.0, 0.01, 0.02], deltas=[2, -1, 1]).unit_switch_counts()
        {(0, 1): 1, (0, 2): 3}
        """
        return {k: int(v.size) for k, v in self.unit_switch_times(policy).items()}

    # ------------------------------------------------------------------ transforms
    def shifted(self, dt: float) -> Timeline:
        """The same command (and exposures) delayed by ``dt`` seconds.

        Examples
        --------
        >>> import qcontrol as qc
        >>> qc.Timeline(times=[0.0], deltas=[1]).shifted(0.5).times.tolist()
        [0.5]
        """
        return self.replace(
            times=self.times + dt,
            exposures=tuple(Exposure(e.start + dt, e.end + dt, e.label) for e in self.exposures),
        )

    def then(self, other: Timeline, *, at: float | None = None) -> Timeline:
        """Concatenate: ``other`` runs from ``at`` (default: its own time base).

        ``other`` must start at this timeline's final level and, once shifted by
        ``at``, not switch before this timeline's last switch.  A switch of both at the
        same instant is merged (and dropped if it cancels).  Bounds are widened to cover
        both; exposures are combined; the plant and metadata of ``self`` are kept.

        Examples
        --------
        >>> import qcontrol as qc
        >>> a = qc.Timeline(times=[0.0], deltas=[2])
        >>> b = qc.Timeline(times=[0.0, 0.01], deltas=[1, 1], initial_level=2)
        >>> a.then(b, at=0.1).times.tolist()
        [0.0, 0.1, 0.11]
        """
        if other.initial_level != self.final_level:
            raise ValueError(
                f"cannot append: the second timeline starts at level {other.initial_level} "
                f"but the first ends at level {self.final_level}"
            )
        shift = 0.0 if at is None else float(at)
        moved = other.shifted(shift) if shift else other
        if moved.times.size and self.times.size and moved.times[0] < self.times[-1]:
            raise ValueError(
                f"cannot append: the second timeline's first switch at t={float(moved.times[0])!r} s "
                f"is before the first timeline's last switch at t={float(self.times[-1])!r} s"
            )
        exposures = tuple(sorted(self.exposures + moved.exposures, key=lambda e: e.start))
        return Timeline.from_steps(
            np.concatenate((self.times, moved.times)),
            np.concatenate((self.deltas, moved.deltas)),
            initial_level=self.initial_level,
            min_level=min(self.min_level, other.min_level),
            max_level=max(self.max_level, other.max_level),
            exposures=exposures,
            plant=self.plant,
            meta=self.meta,
        )

    # ------------------------------------------------------------------ JSON
    def to_dict(self) -> dict[str, Any]:
        """Plain-data form in the ``qcontrol.timeline/1`` format (see DESIGN.md).

        Examples
        --------
        >>> import qcontrol as qc
        >>> d = qc.Timeline(times=[0.0, 0.01], deltas=[2, -1]).to_dict()
        >>> d["format"], d["events"]
        ('qcontrol.timeline/1', [{'t': 0.0, 'delta': 2}, {'t': 0.01, 'delta': -1}])
        """
        data: dict[str, Any] = {
            "format": TIMELINE_FORMAT,
            "initial_level": self.initial_level,
            "min_level": self.min_level,
            "max_level": self.max_level,
            "events": [
                {"t": t, "delta": d}
                for t, d in zip(self.times.tolist(), self.deltas.tolist(), strict=True)
            ],
            "exposures": [e.to_dict() for e in self.exposures],
        }
        if self.plant is not None:
            data["plant"] = self.plant.to_dict()
        data["meta"] = _thaw(self.meta)
        return data

    def to_json(self, *, indent: int | None = 2) -> str:
        """JSON text; floats are written exactly (``repr``), so the round trip is exact.

        Examples
        --------
        >>> import qcontrol as qc
        >>> tl = qc.Timeline(times=[0.1], deltas=[1])
        >>> text = tl.to_json(indent=None)          # one line; the default indents by 2
        >>> text.split(", ")[0], "\\n" in text, "\\n" in tl.to_json()
        ('{"format": "qcontrol.timeline/1"', False, True)
        >>> qc.Timeline.from_json(text).times.tolist()
        [0.1]
        """
        return json.dumps(self.to_dict(), indent=indent)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Timeline:
        """Read the ``qcontrol.timeline/1`` plain-data form (refuses other major versions).

        Examples
        --------
        >>> import qcontrol as qc
        >>> tl = qc.Timeline.from_dict({"format": "qcontrol.timeline/1",
        ...                             "events": [{"t": 0.0, "delta": 3}]})
        >>> tl.final_level, tl.max_level
        (3, 16)
        >>> qc.Timeline.from_dict({"format": "qcontrol.timeline/2"})
        Traceback (most recent call last):
        ...
        ValueError: format 'qcontrol.timeline/2': major version 2 is not supported; this reader
        understands qcontrol.timeline/1
        """
        if not isinstance(data, Mapping):
            raise ValueError("a timeline document must be a JSON object")
        fmt = data.get("format")
        if fmt is None:
            raise ValueError(f"missing 'format' (expected {TIMELINE_FORMAT!r})")
        match = _FORMAT_RE.match(str(fmt))
        if not match:
            raise ValueError(f"format {fmt!r} is not a qcontrol timeline (expected {TIMELINE_FORMAT!r})")
        if match.group(1) != "1":
            raise ValueError(
                f"format {fmt!r}: major version {match.group(1)} is not supported; "
                "this reader understands qcontrol.timeline/1"
            )
        allowed = {"format", "initial_level", "min_level", "max_level", "events", "exposures",
                   "plant", "meta"}
        unknown = sorted(set(data) - allowed)
        if unknown:
            raise ValueError(f"unknown key(s) {', '.join(unknown)}; allowed: {', '.join(sorted(allowed))}")
        if "events" not in data:
            raise ValueError("'events' is required: a list of {\"t\": ..., \"delta\": ...} "
                             "([] for a command without switches)")
        events = data["events"]
        if not isinstance(events, list):
            raise ValueError("'events' must be a list of {\"t\": ..., \"delta\": ...}")
        times, deltas = [], []
        for i, event in enumerate(events):
            if not isinstance(event, Mapping) or set(event) != {"t", "delta"}:
                raise ValueError(f"events[{i}]={event!r} must have exactly the keys 't' and 'delta'")
            for key in ("t", "delta"):
                if isinstance(event[key], (str, bytes, bool)):
                    raise ValueError(f"events[{i}].{key}={event[key]!r} must be a number, not "
                                     f"{type(event[key]).__name__}")
            times.append(event["t"])
            deltas.append(event["delta"])
        exposures = []
        if not isinstance(data.get("exposures", []), list):
            raise ValueError("'exposures' must be a list of {\"start\": ..., \"end\": ...}")
        for i, item in enumerate(data.get("exposures", [])):
            if not isinstance(item, Mapping) or not {"start", "end"} <= set(item) <= {"start", "end", "label"}:
                raise ValueError(f"exposures[{i}]={item!r} must have 'start', 'end' (and optional 'label')")
            exposures.append(Exposure(item["start"], item["end"], item.get("label", "")))
        plant = data.get("plant")
        return cls(
            times=times,
            deltas=deltas,
            initial_level=data.get("initial_level", 0),
            min_level=data.get("min_level", 0),
            max_level=data.get("max_level", 16),
            exposures=tuple(exposures),
            plant=None if plant is None else Plant.from_dict(plant, where="plant"),
            meta={} if data.get("meta") is None else data["meta"],  # `0` or `[]` is no object
        )

    @classmethod
    def from_json(cls, text: str) -> Timeline:
        """Parse JSON text written by :meth:`to_json`.

        Examples
        --------
        >>> import qcontrol as qc
        >>> tl = qc.Timeline.step(0, 4, at=0.01)
        >>> qc.Timeline.from_json(tl.to_json()) == tl
        True
        >>> qc.Timeline.from_json("{")
        Traceback (most recent call last):
        ...
        ValueError: not valid JSON: Expecting property name enclosed in double quotes: line 1 column 2 (char 1)
        """
        try:
            data = json.loads(text)
        except json.JSONDecodeError as error:
            raise ValueError(f"not valid JSON: {error}") from None
        return cls.from_dict(data)

    # ------------------------------------------------------------------ dunder
    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Timeline):
            return NotImplemented
        return (
            np.array_equal(self.times, other.times)
            and np.array_equal(self.deltas, other.deltas)
            and self.initial_level == other.initial_level
            and self.min_level == other.min_level
            and self.max_level == other.max_level
            and self.exposures == other.exposures
            and self.plant == other.plant
            and _thaw(self.meta) == _thaw(other.meta)
        )

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return (
            f"Timeline(n_events={self.n_events}, n_switches={self.n_switches}, "
            f"levels {self.initial_level}->{self.final_level}, "
            f"span {self.start_time:.6g}..{self.end_time:.6g} s, "
            f"bounds [{self.min_level}, {self.max_level}], exposures={len(self.exposures)})"
        )


def exposure_windows(values: Iterable[Any]) -> tuple[Exposure, ...]:
    """Validated exposure windows (Exposure, ``(start, end)`` or ``{start, end, label}``),
    sorted and disjoint; shared by every value object that carries exposures.

    Examples
    --------
    >>> from qcontrol.timeline import exposure_windows
    >>> [(e.start, e.end) for e in exposure_windows([(0.0, 0.01), (0.03, 0.04)])]
    [(0.0, 0.01), (0.03, 0.04)]
    """
    if isinstance(values, (str, bytes, Mapping, Exposure)) or not isinstance(values, Iterable):
        raise ValueError(f"exposures={values!r} must be a sequence of Exposure or (start, end)")
    out = []
    for i, item in enumerate(values):
        if isinstance(item, Exposure):
            out.append(item)
        elif isinstance(item, Mapping):
            out.append(Exposure(item.get("start"), item.get("end"), item.get("label", "")))
        else:
            try:
                start, end = item
            except (TypeError, ValueError):
                raise ValueError(f"exposures[{i}]={item!r} must be an Exposure or (start, end)") from None
            out.append(Exposure(start, end))
    for i in range(1, len(out)):
        if out[i].start < out[i - 1].end:
            raise ValueError(
                f"exposures[{i}] starting at {out[i].start!r} s overlaps or precedes "
                f"exposures[{i - 1}] ending at {out[i - 1].end!r} s; windows must be sorted and disjoint"
            )
    return tuple(out)
