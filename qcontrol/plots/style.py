"""How the figures stay readable with many commands: one look per line, the legend beside
the axes, a time axis sized by the commands being compared, and busy level traces thinned.

* :func:`line_styles` — a distinct (colour, line style) pair per line: ``tab10`` solid for
  up to 10 lines; up to 20, ``tab20``'s ten dark shades solid, then its ten light ones
  dashed (dash patterns alternating); beyond that a sampled ``turbo`` colormap with the
  dash patterns cycling.
* :func:`outside_legend` — one legend for the figure, right of every axes (centred, clear
  of the title), so it never covers a transient.
* :func:`focus_horizon` — the automatic time axis of a comparison: until every command
  rings below 1 % of a level, except a command much slower than the others (an unshaped
  step beside vibration-suppressing designs), which continues off the axis and is named
  with its own end time.
* :func:`running_mean_level` — a level trace averaged over a sliding window (exact for a
  piecewise-constant command), for commands switching too often to be read as a staircase.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib import colormaps
from matplotlib.figure import Figure
from matplotlib.legend import Legend

from qcontrol import metrics
from qcontrol.plant import Plant
from qcontrol.simulate import Command
from qcontrol.timeline import Timeline

__all__ = ["BUSY_SWITCHES", "SLOW_FACTOR", "focus_horizon", "line_styles", "outside_legend",
           "running_mean_level"]

_DASHES = ("-", "--", "-.", ":")
#: a command is "much slower" when it rings this many times longer than the median of the others
SLOW_FACTOR = 3.0
#: a level trace with more unit switches than this is drawn thin, with its running mean
BUSY_SWITCHES = 60


def line_styles(n: int) -> list[dict[str, Any]]:
    """``n`` keyword sets (``color``, ``linestyle``) for ``Axes.plot``, no two alike.

    Examples
    --------
    >>> from qcontrol.plots.style import line_styles
    >>> styles = line_styles(12)
    >>> len({(s["color"], s["linestyle"]) for s in styles}), len({s["color"] for s in styles})
    (12, 12)
    >>> line_styles(2)[1]["linestyle"]
    '-'
    """
    if n <= 10:
        colours = [colormaps["tab10"](k) for k in range(n)]
        return [{"color": c, "linestyle": "-"} for c in colours]
    if n <= 20:
        dark, light = range(0, 20, 2), range(1, 20, 2)
        return [{"color": colormaps["tab20"](k), "linestyle": "-"} for k in dark] + [
            {"color": colormaps["tab20"](k), "linestyle": _DASHES[1 + i % 3]}
            for i, k in enumerate(light)][: n - 10]
    else:
        colours = [colormaps["turbo"](x) for x in np.linspace(0.05, 0.95, n)]
    return [{"color": c, "linestyle": _DASHES[k % len(_DASHES)]} for k, c in enumerate(colours)]


def outside_legend(fig: Figure, axes, **kwargs: Any) -> Legend | None:
    """A figure legend right of all axes (constrained layout makes room for it), with the
    labelled lines of ``axes``; ``None`` when nothing is labelled.

    Examples
    --------
    >>> from matplotlib.figure import Figure
    >>> from qcontrol.plots.style import outside_legend
    >>> fig = Figure(layout="constrained"); ax = fig.subplots()
    >>> _ = ax.plot([0, 1], [0, 1], label="a")
    >>> [t.get_text() for t in outside_legend(fig, ax).get_texts()]
    ['a']
    """
    handles, labels = axes.get_legend_handles_labels()
    if not handles:
        return None
    kwargs.setdefault("fontsize", "small")
    return fig.legend(handles, labels, loc="outside right center", **kwargs)


def focus_horizon(entries: Sequence[tuple[str, Plant, Command]], *,
                  minimum: float = 0.1) -> tuple[float, dict[str, float]]:
    """The time axis end for a comparison, and the commands left running beyond it.

    Every command's end is the time it rings below 1 % of a level
    (:func:`qcontrol.metrics.quiet_time`); a command whose end is more than
    :data:`SLOW_FACTOR` times the median end of the others is left off the axis, which ends
    at ``1.15 × end + 20 ms`` of the slowest command kept (at least ``minimum``).  The
    commands beyond are returned with their end (seconds), to be named in the legend.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.plots.style import focus_horizon
    >>> p = qc.Plant.thesis(order=3)
    >>> entries = [("step", p, qc.Timeline.step(0, 4))] + [
    ...     (o, p, qc.saccade(p, 0, 4, objective=o)) for o in ("min_switches", "min_time")]
    >>> horizon, beyond = focus_horizon(entries)
    >>> round(horizon, 3) < 0.15, sorted(beyond)
    (True, ['step'])
    """
    ends = {label: metrics.quiet_time(plant, command, 0.01) for label, plant, command in entries}
    if not ends:
        return minimum, {}
    beyond = {}
    for label, end in ends.items():
        others = [e for other, e in ends.items() if other != label]
        if others and end > SLOW_FACTOR * max(float(np.median(others)), 1e-3):
            beyond[label] = end
    shown = [end for label, end in ends.items() if label not in beyond]
    return max([minimum] + [1.15 * end + 0.02 for end in shown]), beyond


def running_mean_level(timeline: Timeline, t: np.ndarray, window: float) -> np.ndarray:
    """The commanded level averaged over ``[t − window/2, t + window/2]`` (exact: the level
    is piecewise constant, so the mean is a difference of its integral).

    Examples
    --------
    >>> import numpy as np, qcontrol as qc
    >>> from qcontrol.plots.style import running_mean_level
    >>> pwm = qc.Timeline(times=np.arange(0, 0.01, 0.001), deltas=[1, -1] * 5)
    >>> round(float(running_mean_level(pwm, np.array([0.005]), 0.004)[0]), 6)  # 50 % duty
    0.5
    """
    times = np.asarray(timeline.times, dtype=float)
    levels = float(timeline.initial_level) + np.concatenate(
        ([0.0], np.cumsum(np.asarray(timeline.deltas, dtype=float))))
    area = np.concatenate(([0.0], np.cumsum(levels[1:-1] * np.diff(times)))) if times.size else \
        np.zeros(0)

    def integral(x: np.ndarray) -> np.ndarray:  # ∫ from the first switch (level before: const)
        if times.size == 0:
            return levels[0] * x
        k = np.searchsorted(times, x, side="right")  # events at or before x
        before = x < times[0]
        last = np.clip(k - 1, 0, times.size - 1)
        inside = area[last] + levels[k.clip(max=levels.size - 1)] * (x - times[last])
        return np.where(before, levels[0] * (x - times[0]), inside)

    t = np.asarray(t, dtype=float)
    return (integral(t + window / 2) - integral(t - window / 2)) / window
