"""Pursuit figures: desired vs achieved angle, command levels, per-unit switching raster.

The thesis's Figs 73, 77, 82 and 85 in one layout: the top panel draws the desired motion
(dashed) and every command's simulated response with the exposure window shaded, the
middle one the commanded levels, the bottom one a raster of every unit's toggles under
the fixed allocation order (:meth:`qcontrol.Timeline.unit_switch_times`), which makes the
high-frequency switching of PWM-LQR (Fig 73b) visible next to the few pulses of
Algorithm 1 (Fig 77).  With several commands the level panel gives each its own lane (the
first at the bottom, as in the raster; the tick labels are the true levels), so pulse
trains between the same two levels do not hide each other; a command with more than
:data:`~qcontrol.plots.style.BUSY_SWITCHES` switches is drawn there as a thin, transparent
staircase under its running mean over :data:`MEAN_WINDOW_S` (its duty cycle).  The desired
curve is drawn on top of everything.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
from matplotlib import patheffects
from matplotlib.figure import Figure

from qcontrol.plant import Plant
from qcontrol.plots.style import (
    BUSY_SWITCHES,
    focus_horizon,
    line_styles,
    outside_legend,
    running_mean_level,
)
from qcontrol.simulate import Response
from qcontrol.timeline import Exposure, Timeline
from qcontrol.validate import seconds

__all__ = ["MEAN_WINDOW_S", "pursuit_figure"]

#: window of the running mean drawn over a busy command's level trace (5 PWM periods at 1 kHz)
MEAN_WINDOW_S = 0.005


def pursuit_figure(
    entries: Sequence[tuple[str, Plant, Timeline]],
    *,
    reference: Callable[[np.ndarray], np.ndarray] | None = None,
    exposure: Exposure | None = None,
    horizon: float | None = None,
    title: str = "",
    samples: int = 3000,
) -> Figure:
    """Three stacked panels for pursuit commands (object-oriented matplotlib, no pyplot).

    Parameters
    ----------
    entries : sequence of (label, plant, timeline)
        Each timeline is simulated on its plant (the evaluation model).
    reference : callable, optional
        Desired *absolute* angle ``t -> degrees`` (drawn dashed).
    exposure : Exposure, optional
        Image-acquisition window, shaded on every panel (default: the first timeline's
        first exposure, if any).
    horizon : float, optional
        End of the time axis in seconds, positive (default: until every command rings
        below 1 % of a level).

    Returns
    -------
    matplotlib.figure.Figure
        Axes: angle [deg], level, unit raster.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.plots.pursuit import pursuit_figure
    >>> p3 = qc.Plant.thesis(order=3)
    >>> prof = qc.profiles.Profile.named("half_sine", duration=0.407)
    >>> ours = qc.pursuit(p3, prof, pulses=20)
    >>> fig = pursuit_figure([("Algorithm 1", p3, ours)], reference=prof)
    >>> [ax.get_ylabel() for ax in fig.axes]
    ['angle [deg]', 'level [units ON]', 'unit']
    """
    if not entries:
        raise ValueError("entries must hold at least one (label, plant, timeline)")
    if exposure is None:
        exposure = next((tl.exposures[0] for _, _, tl in entries if tl.exposures), None)
    beyond: dict[str, float] = {}
    if horizon is None:
        horizon, beyond = focus_horizon(entries)
    else:
        horizon = seconds("horizon", horizon)
    start = -0.02 * horizon
    t = np.linspace(start, horizon, samples)
    lanes = len(entries)  # the level panel grows with its lanes
    fig = Figure(figsize=(10, 7.5 + 0.4 * max(lanes - 2, 0)), layout="constrained")
    ax_angle, ax_level, ax_units = fig.subplots(3, 1, sharex=True,
                                                height_ratios=(2.2, max(1.0, 0.5 * lanes), 1.6))
    if exposure is not None:
        for ax in (ax_angle, ax_level, ax_units):
            ax.axvspan(exposure.start * 1e3, exposure.end * 1e3, color="0.88", lw=0)
    if reference is not None:  # first in the legend, drawn above every response
        ax_angle.plot(t * 1e3, reference(t), "k--", lw=1.4, label="desired", zorder=10,
                      path_effects=[patheffects.withStroke(linewidth=3, foreground="white")])
    rows: list[str] = []
    busy_any = False
    traces = [timeline.levels_at(t) for _, _, timeline in entries]
    low = min(float(np.min(v)) for v in traces)
    high = max(float(np.max(v)) for v in traces)
    pitch = 1.6 * max(high - low, 1.0) if len(entries) > 1 else 0.0  # one lane per command
    for k, ((label, plant, timeline), style, trace) in enumerate(
            zip(entries, line_styles(len(entries)), traces, strict=True)):
        lane = k * pitch
        colour = style["color"]
        shown = (f"{label} (off the axis: rings until {beyond[label] * 1e3:.0f} ms)"
                 if label in beyond else label)
        ax_angle.plot(t * 1e3, Response(plant, timeline).angle(t), label=shown, **style)
        busy = timeline.n_switches > BUSY_SWITCHES
        busy_any |= busy
        ax_level.step(t * 1e3, lane + trace, where="post", color=colour,
                      lw=0.5 if busy else 1.5, alpha=0.3 if busy else 1.0, zorder=1 if busy else 3,
                      linestyle="-" if busy else style["linestyle"])
        if busy:
            ax_level.plot(t * 1e3, lane + running_mean_level(timeline, t, MEAN_WINDOW_S),
                          color=colour, lw=1.8, zorder=2, linestyle=style["linestyle"])
        for (side, unit), toggles in timeline.unit_switch_times().items():
            row = len(rows)
            rows.append(f"{label}: {'+-'[side]}{unit} ({toggles.size})")
            ax_units.vlines(toggles * 1e3, row - 0.4, row + 0.4, color=colour, lw=0.8)
    ax_angle.set_ylabel("angle [deg]")
    ax_level.set_ylabel("level [units ON]" + ("\n(a lane per command)" if pitch else ""))
    if pitch:
        lanes = [k * pitch + v for k in range(len(entries)) for v in (low, high)]
        ax_level.set_yticks(lanes, [f"{v:g}" for _ in entries for v in (low, high)],
                            fontsize="x-small")
    ax_units.set_ylabel("unit")
    ax_units.set_yticks(range(len(rows)), rows, fontsize="x-small")
    ax_units.set_ylim(-0.6, max(len(rows), 1) - 0.4)
    ax_units.set_xlabel("time [ms]")
    ax_units.set_xlim(start * 1e3, horizon * 1e3)
    for ax in (ax_angle, ax_level):
        ax.grid(True, alpha=0.3)
    outside_legend(fig, ax_angle)
    if exposure is not None:
        ax_angle.set_title("grey: exposure window; unit rows list toggle counts",
                           fontsize="small", loc="right")
    if busy_any:
        ax_level.set_title(f"busy commands: thin staircase and its {MEAN_WINDOW_S * 1e3:g} ms "
                           "running mean", fontsize="small", loc="right")
    if title:
        fig.suptitle(title)
    return fig
