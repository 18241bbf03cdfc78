"""Start a command from rest: prepend the move from level 0 to its initial level.

A PZT driver holds every unit OFF at the start of a session (docs/protocol.md: OPEN,
STOP and a link loss switch all OFF), and it runs a table only from the units it holds.
A timeline that starts at another level — ``Timeline.step(4, 8)``, a pursuit from level
4 — assumes the eye already rests there, so it cannot run as it is.  :func:`from_rest`
puts it there first: it prepends a zero-residual-vibration saccade ``0 -> initial level``
designed on the plant (:func:`qcontrol.saccade`, MSDSVS: after its last switch the design
model is at rest at the target, eq 62–63 residual zero) and starts the timeline after it,
once the per-unit minimum switching interval has passed, on a tick.

It composes commands, so it lives in ``synth`` (like scans); :mod:`qcontrol.export`
re-exports it for the table builders that use it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from qcontrol.durations import DEFAULT_MIN_INTERVAL_S, DEFAULT_TICK_S, parse_interval, parse_tick
from qcontrol.plant import Plant
from qcontrol.synth.saccade import saccade
from qcontrol.timeline import Timeline

__all__ = ["describe_from_rest", "from_rest"]


def from_rest(
    timeline: Timeline,
    plant: Plant | None = None,
    *,
    tick_s: float | str = DEFAULT_TICK_S,
    min_interval_s: float | str | None = DEFAULT_MIN_INTERVAL_S,
    **saccade_options: Any,
) -> Timeline:
    """The timeline preceded by a designed move from rest at level 0 to its initial level.

    Parameters
    ----------
    timeline : Timeline
        The command; returned unchanged if it already starts at level 0.
    plant : Plant, optional
        Design model of the move (default: the timeline's).  Second or third order; the
        move is designed on ``plant.for_move(0, initial level)`` by :func:`qcontrol.saccade`.
    tick_s : float or str
        The table's tick: the timeline starts on a whole tick, so its own switches snap
        exactly as they would without the prefix.
    min_interval_s : float, str or None
        The per-unit minimum switching interval of the table (default 0.9 ms, §4.1.2):
        the timeline starts that long after the move's last switch (0 / None: at once).
    **saccade_options
        Passed to :func:`qcontrol.saccade` (``objective``, ``robust``, ...).

    Returns
    -------
    Timeline
        Starts at level 0; the original switches and exposures shifted by the start
        offset; bounds widened to include 0; plant and metadata of ``timeline``, plus
        ``meta["from_rest"]`` describing the move and the offset.

    Raises
    ------
    ValueError
        Without a plant, when the initial level is outside the plant's bounds, or when
        no saccade exists.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.synth.rest import from_rest
    >>> tl = from_rest(qc.Timeline.step(4, 8, plant=qc.Plant.thesis()))
    >>> tl.initial_level, tl.deltas.tolist(), [round(float(t) * 1e3, 3) for t in tl.times]
    (0, [2, 1, 1, 4], [0.0, 20.89, 43.364, 44.27])
    >>> tl.meta["from_rest"]["offset_s"], tl.meta["from_rest"]["residual_levels"] < 1e-12
    (0.04427, True)
    """
    start = timeline.initial_level
    if start == 0:
        return timeline
    model = plant if plant is not None else timeline.plant
    if model is None:
        raise ValueError(f"from_rest needs a plant to design the move 0 -> {start}: give plant= (--plant FILE) "
                         "or a timeline that carries one")
    if not model.min_level <= start <= model.max_level:  # (a plant's bounds always include 0)
        raise ValueError(f"from_rest: the initial level {start} is outside the plant's bounds "
                         f"[{model.min_level}, {model.max_level}]")
    tick = parse_tick(tick_s, name="tick_s")
    gap = parse_interval(min_interval_s, name="min_interval_s")
    move = saccade(model, 0, start, **saccade_options)
    offset = math.ceil((move.end_time + gap) / tick - 1e-9) * tick  # the first whole tick after the gap
    offset = float(f"{offset:.12g}")  # 4427 ticks of 1e-05 -> 0.04427, not 0.044270000000000004
    joined = move.then(timeline, at=offset)
    note = {
        "method": f"qc.saccade ({move.meta.get('method', '?')}, {move.meta.get('objective', '?')})",
        "move": [0, start],
        "switches": int(move.n_switches),
        "last_switch_s": float(move.end_time),
        "offset_s": offset,
        "residual_levels": float(move.meta.get("residual_levels", math.nan)),
        "design_plant": str(move.meta.get("design_plant", model.for_move(0, start).describe())),
    }
    return joined.replace(plant=timeline.plant, meta={**timeline.meta, "from_rest": note})


def describe_from_rest(meta: Mapping[str, Any]) -> str:
    """One line on the move :func:`from_rest` prepended, from a timeline's ``meta`` (or a
    table's ``timeline_meta``); ``""`` if none was.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.synth.rest import from_rest
    >>> from qcontrol.synth.rest import describe_from_rest
    >>> print(describe_from_rest(from_rest(qc.Timeline.step(4, 8, plant=qc.Plant.thesis())).meta))
    from rest: prepended qc.saccade (msdsvs, min_switches) 0 -> 4 (4 switches, last at 43.364 ms); the
    timeline runs from t=44.27 ms
    """
    note = meta.get("from_rest")
    if not isinstance(note, Mapping):
        return ""
    lo, hi = note["move"]
    return (f"from rest: prepended {note['method']} {lo} -> {hi} ({note['switches']} switches, last at "
            f"{note['last_switch_s'] * 1e3:.3f} ms); the timeline runs from t={note['offset_s'] * 1e3:.6g} ms")
