"""Switch instants on a controller's tick grid: the one quantization both synthesis (the
naive rounding study of saccades) and export (switching tables) use.

Whether two switches that land on one tick may become one event is the caller's explicit
choice (``coinciding="refuse"`` or ``"merge"``), not a difference between two copies.
"""

from __future__ import annotations

from collections.abc import Sequence
from decimal import Decimal
from typing import Any

import numpy as np

from qcontrol.durations import shown_seconds
from qcontrol.timeline import Timeline

__all__ = ["COINCIDING", "quantize_timeline", "snap_ticks", "tick_times", "timeline_from_ticks"]

#: what to do with switches that land on one tick
COINCIDING = ("refuse", "merge")


def tick_times(ticks: Sequence[int] | np.ndarray, tick_s: float) -> np.ndarray:
    """Instants ``tick × tick_s`` without binary rounding artefacts (seconds, float64).

    Each is the double nearest to the *exact decimal* product of the integer tick and
    the tick period as written (its shortest repr, e.g. ``1e-05``), so it prints
    cleanly (``0.02089``, not ``0.020890000000000002``) and differs from the float
    product ``tick * tick_s`` by at most one unit in the last place.

    Examples
    --------
    >>> from qcontrol.ticks import tick_times
    >>> 2089 * 1e-5, tick_times([2089], 1e-5).tolist()
    (0.020890000000000002, [0.02089])
    """
    period = Decimal(repr(float(tick_s)))
    return np.array([float(period * int(k)) for k in np.asarray(ticks).tolist()], dtype=float)


def snap_ticks(times: np.ndarray, tick_s: float, *, coinciding: str = "refuse") -> np.ndarray:
    """Nearest tick index of every instant (``round(t / T)``, ties to even), as int64.

    Refuses negative instants.  Two switch instants on one tick are refused by default,
    naming the events (``coinciding="refuse"``: an export must not change the command,
    and a unit cannot switch in zero time); ``coinciding="merge"`` keeps them, for
    callers that merge them into one event on purpose (a naive rounding study).

    Examples
    --------
    >>> import numpy as np
    >>> from qcontrol.ticks import snap_ticks
    >>> snap_ticks(np.array([0.0, 0.0123456, 0.02]), 1e-5).tolist()
    [0, 1235, 2000]
    >>> snap_ticks(np.array([0.0, 0.0004]), 1e-3, coinciding="merge").tolist()
    [0, 0]
    """
    if coinciding not in COINCIDING:
        raise ValueError(f"{coinciding=} must be one of {', '.join(COINCIDING)}")
    times = np.asarray(times, dtype=float)
    if times.size and times.min() < 0:
        i = int(np.flatnonzero(times < 0)[0])
        raise ValueError(
            f"event {i} at t={shown_seconds(times[i])} s is before 0: a switching table starts at tick 0 "
            "(shift the timeline with Timeline.shifted)"
        )
    ticks = np.rint(times / tick_s)
    if ticks.size and ticks.max() >= 2**32:
        raise ValueError(f"the last switch at t={shown_seconds(times[-1])} s is beyond tick 2**32 - 1 "
                         f"at tick={tick_s!r} s")
    ticks = ticks.astype(np.int64)
    same = np.flatnonzero(np.diff(ticks) == 0)
    if same.size and coinciding == "refuse":
        i = int(same[0])
        raise ValueError(
            f"tick collision: events {i} (t={shown_seconds(times[i])} s) and {i + 1} "
            f"(t={shown_seconds(times[i + 1])} s) both snap to tick {int(ticks[i])} at tick={tick_s!r} s; "
            "use a finer tick or separate the switches"
        )
    return ticks


def quantize_timeline(timeline: Timeline, tick_s: float, *, coinciding: str = "refuse") -> Timeline:
    """The timeline with every switch at ``tick · tick_s`` (the command the device runs).

    ``coinciding`` as for :func:`snap_ticks`; with ``"merge"`` switches that land on one
    tick become one event (their deltas added, a zero sum dropped).

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.ticks import quantize_timeline
    >>> quantize_timeline(qc.Timeline(times=[0.0, 0.0123456], deltas=[1, 1]), 1e-3).times.tolist()
    [0.0, 0.012]
    >>> quantize_timeline(qc.Timeline(times=[0.0, 0.0004], deltas=[1, 1]), 1e-3,
    ...                   coinciding="merge").deltas.tolist()
    [2]
    """
    ticks = snap_ticks(timeline.times, tick_s, coinciding=coinciding)
    if coinciding == "refuse":
        return timeline.replace(times=ticks * tick_s)
    return Timeline.from_steps(ticks * tick_s, timeline.deltas.tolist(),
                               initial_level=timeline.initial_level, min_level=timeline.min_level,
                               max_level=timeline.max_level, exposures=timeline.exposures,
                               plant=timeline.plant, meta=timeline.meta)


def timeline_from_ticks(ticks: Sequence[int] | np.ndarray, levels: Sequence[int] | np.ndarray,
                        tick_s: float, *, initial_level: int, **fields: Any) -> Timeline:
    """The Timeline of per-unit transitions on a tick grid (the inverse of an allocation).

    ``ticks[i]`` and ``levels[i]`` are the tick of transition ``i`` and the net level after
    it, in execution order; the transitions of one tick become one event (their level
    changes added; a tick whose transitions cancel is no event), as a device executes
    them.  ``fields`` go to the :class:`~qcontrol.Timeline` (bounds, plant, exposures, meta;
    by default the bounds just cover the levels).

    Examples
    --------
    >>> from qcontrol.ticks import timeline_from_ticks
    >>> tl = timeline_from_ticks([0, 0, 5, 9, 9], [1, 2, 3, 2, 3], 1e-3, initial_level=0)
    >>> tl.times.tolist(), tl.deltas.tolist(), (tl.min_level, tl.max_level)
    ([0.0, 0.005], [2, 1], (0, 3))
    """
    ticks = np.asarray(ticks, dtype=np.int64)
    levels = np.asarray(levels, dtype=np.int64)
    if ticks.shape != levels.shape:
        raise ValueError(f"{ticks.size} ticks but {levels.size} levels")
    unique, first = np.unique(ticks, return_index=True)
    last = np.concatenate((first[1:], [ticks.size]))[: unique.size] - 1
    after = levels[last]
    before = np.concatenate(([initial_level], after[:-1]))
    deltas = after - before
    keep = deltas != 0
    fields.setdefault("min_level", int(min(initial_level, *levels.tolist())) if levels.size
                      else min(0, initial_level))
    fields.setdefault("max_level", int(max(initial_level, *levels.tolist())) if levels.size
                      else max(0, initial_level))
    return Timeline(times=unique[keep] * tick_s, deltas=deltas[keep], initial_level=initial_level,
                    **fields)
