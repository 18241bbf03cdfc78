"""Command levels and angular response of one or more commands, exposures shaded."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
from matplotlib import patheffects
from matplotlib.figure import Figure

from qcontrol import metrics
from qcontrol.plant import Plant
from qcontrol.plots.style import focus_horizon, line_styles, outside_legend
from qcontrol.simulate import Command, Response
from qcontrol.timeline import Exposure

__all__ = ["auto_horizon", "response_figure"]


def auto_horizon(entries: Sequence[tuple[str, Plant, Command]], *, minimum: float = 0.1) -> float:
    """A plot horizon that shows every command until it rings below 1 % of a level.

    Examples
    --------
    >>> import qcontrol as qc
    >>> p = qc.Plant.thesis()
    >>> 0.3 < auto_horizon([("step", p, qc.Timeline.step(0, 1))]) < 0.4
    True
    """
    ends = [metrics.quiet_time(plant, command, 0.01) for _, plant, command in entries]
    return max([minimum] + [1.15 * end + 0.02 for end in ends])


def response_figure(
    entries: Sequence[tuple[str, Plant, Command]],
    *,
    horizon: float | None = None,
    exposures: Sequence[Exposure] = (),
    reference: Callable[[np.ndarray], np.ndarray] | None = None,
    title: str = "",
    samples: int = 2000,
) -> Figure:
    """Two stacked panels: commanded level (top) and angle in degrees (bottom).

    Every command gets its own colour and line style (:func:`~qcontrol.plots.style.line_styles`),
    the legend sits right of the panels, the desired angle is drawn on top of every
    response.

    Parameters
    ----------
    entries : sequence of (label, plant, command)
        Each command is simulated on its plant.
    horizon : float, optional
        End of the time axis in seconds.  Default: until every command rings below 1 % of
        a level, except one much slower than the others (an unshaped step beside
        vibration-suppressing designs, :func:`~qcontrol.plots.style.focus_horizon`), which
        runs off the axis and says in the legend when it ends.
    exposures : sequence of Exposure
        Shaded on both panels.
    reference : callable, optional
        Desired absolute angle ``t -> degrees`` drawn dashed.

    Examples
    --------
    >>> import qcontrol as qc
    >>> fig = response_figure([("step", qc.Plant.thesis(), qc.Timeline.step(0, 4))])
    >>> len(fig.axes)
    2
    """
    beyond: dict[str, float] = {}
    if horizon is None:
        horizon, beyond = focus_horizon(entries)
    first = min([0.0] + [float(np.min(c.times)) for _, _, c in entries if len(c.times)])
    start = first - 0.03 * (horizon - first)  # show the level before the first switch
    t = np.linspace(start, horizon, samples)
    fig = Figure(figsize=(10, 5.5), layout="constrained")
    ax_level, ax_angle = fig.subplots(2, 1, sharex=True, height_ratios=(1, 2))
    for exposure in exposures:
        for ax in (ax_level, ax_angle):
            ax.axvspan(exposure.start * 1e3, exposure.end * 1e3, color="0.85", lw=0)
    for (label, plant, command), style in zip(entries, line_styles(len(entries)), strict=True):
        times = np.concatenate(([start], np.asarray(command.times, float), [horizon]))
        levels = float(command.initial_level) + np.concatenate(
            ([0.0], np.cumsum(np.asarray(command.deltas, float)), [float(np.sum(command.deltas))])
        )
        if label in beyond:
            label = f"{label} (off the axis: rings until {beyond[label] * 1e3:.0f} ms)"
        ax_level.step(times * 1e3, levels, where="post", **style)
        ax_angle.plot(t * 1e3, Response(plant, command).angle(t), label=label, **style)
    if reference is not None:
        ax_angle.plot(t * 1e3, reference(t), "k--", lw=1.4, label="desired", zorder=10,
                      path_effects=[patheffects.withStroke(linewidth=3, foreground="white")])
    ax_level.set_ylabel("level [units ON]")
    ax_angle.set_ylabel("angle [deg]")
    ax_angle.set_xlabel("time [ms]")
    ax_angle.set_xlim(start * 1e3, horizon * 1e3)
    for ax in (ax_level, ax_angle):
        ax.grid(True, alpha=0.3)
    outside_legend(fig, ax_angle)
    if exposures:
        ax_level.set_title("grey: exposure windows", fontsize="small", loc="right")
    if title:
        fig.suptitle(title)
    return fig
