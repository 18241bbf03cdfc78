"""Saccade figures: switch vectors in the complex plane (Fig 83), sensitivity (Fig 12).

* :func:`vector_diagram` — every switch ``i`` is the vector ``Aᵢ e^{−σ(t_N − tᵢ)}
  e^{jωd tᵢ}`` (its contribution to the residual vibration at the last switch, eqs
  62–63); drawn head to tail they close exactly for a zero-vibration command (solid,
  damped model).  The same switches with the damping ignored are dashed, as in Fig 83.
* :func:`sensitivity_figure` — residual vibration against the relative error of ``fn``
  and of ``ζ`` for one or more commands, in percent of the move ``|p1 − p0|`` (the issue's
  measure, the default) or, with ``reference="step"``, of an unshaped step's residual.
* :func:`saccade_figure` — command levels, angle response and the vector diagram.
* :func:`tradeoff_figure` — band-robust saccades: fastest command per switch budget and
  residual limit (:mod:`qcontrol.synth.saccade.band`).

Every function reduces the plant to each command's move with ``plant.for_command`` first
(the amplitude-dependent frequency of §3.2.2), so the base plant can be passed.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from qcontrol.plant import Plant
from qcontrol.plots.style import line_styles, outside_legend
from qcontrol.simulate import Command, Response
from qcontrol.synth.saccade.sensitivity import sensitivity
from qcontrol.synth.saccade.timing import Oscillator

__all__ = ["draw_vectors", "saccade_figure", "sensitivity_figure", "tradeoff_figure", "vector_diagram"]


_RESIDUAL_LABELS = {  # the two normalisations of .sensitivity (they differ by 1/sqrt(1-zeta^2))
    "move": "residual vibration [% of the move |p1 - p0|]",
    "step": "residual vibration [% of an unshaped step's residual]",
}


def _chain(plant: Plant, command: Command, *, damped: bool) -> np.ndarray:
    osc = Oscillator.of(plant.for_command(command))
    t = np.asarray(command.times, dtype=float)
    a = np.asarray(command.deltas, dtype=float)
    decay = np.exp(-osc.decay_rate * (t[-1] - t)) if damped else np.ones_like(t)
    vectors = a * decay * np.exp(1j * osc.damped_frequency * t)  # eqs 62-63 at t_N
    return np.concatenate(([0j], np.cumsum(vectors)))


def draw_vectors(ax: Axes, plant: Plant, command: Command, *, undamped: bool = True,
                 label: str = "") -> complex:
    """Draw the head-to-tail switch vectors of ``command`` on ``ax``; return their sum.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from matplotlib.figure import Figure
    >>> from qcontrol.plots.saccade import draw_vectors
    >>> p = qc.Plant.thesis()
    >>> ax = Figure().subplots()
    >>> abs(draw_vectors(ax, p, qc.saccade(p, 0, 4))) < 1e-12   # closes: zero vibration
    True
    >>> abs(draw_vectors(ax, p, qc.saccade(p, 0, 16))) < 1e-12  # base plant: 16.1 Hz applied
    True
    """
    if len(command.times) == 0:
        return 0j
    chains = [(_chain(plant, command, damped=True), "-", "damped model (design)")]
    if undamped:
        chains.append((_chain(plant, command, damped=False), "--", "damping ignored"))
    for k, (points, style, name) in enumerate(chains):
        colour = f"C{k}"
        for i in range(points.size - 1):
            start, end = points[i], points[i + 1]
            ax.annotate("", xy=(end.real, end.imag), xytext=(start.real, start.imag),
                        arrowprops={"arrowstyle": "->", "color": colour, "linestyle": style,
                                    "lw": 1.4})
            if k == 0:
                mid = 0.5 * (start + end)
                ax.text(mid.real, mid.imag, f" {float(command.deltas[i]):+g}", fontsize=8,
                        color=colour)
        ax.plot(points.real, points.imag, style, color=colour, lw=0.0, marker=".",
                label=f"{label + ': ' if label else ''}{name} (|sum| = {abs(points[-1]):.1e})")
    ax.plot([0], [0], "ko", ms=4)
    ax.axhline(0, color="0.7", lw=0.6)
    ax.axvline(0, color="0.7", lw=0.6)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("Re (levels)")
    ax.set_ylabel("Im (levels)")
    ax.legend(loc="best", fontsize="x-small")
    return complex(chains[0][0][-1])


def vector_diagram(plant: Plant, command: Command, *, undamped: bool = True,
                   title: str = "") -> Figure:
    """Fig 83-style diagram: switch vectors in the complex plane at the last switch.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.plots.saccade import vector_diagram
    >>> p = qc.Plant.thesis()
    >>> len(vector_diagram(p, qc.saccade(p, 0, 4)).axes)
    1
    """
    fig = Figure(figsize=(5.5, 5), layout="constrained")
    ax = fig.subplots()
    draw_vectors(ax, plant, command, undamped=undamped)
    ax.set_title(title or "switch vectors at the last switch (eqs 62-63)", fontsize="small")
    return fig


def sensitivity_figure(
    plant: Plant,
    commands: Sequence[tuple[str, Command]],
    *,
    errors: np.ndarray | None = None,
    band: float | None = 0.1,
    limit: float | None = 0.05,
    reference: str = "move",
    title: str = "",
) -> Figure:
    """Fig 12-style sensitivity curves: residual vibration vs ``fn`` and ``ζ`` error.

    Parameters
    ----------
    plant : Plant
        Nominal model the commands were designed on.
    commands : sequence of (label, command)
    errors : array_like, optional
        Relative errors (default ``−0.3 … 0.3``).
    band : float, optional
        Shade ``±band`` (e.g. the ±10 % robustness requirement).
    limit : float, optional
        Draw the acceptable residual (a fraction, e.g. 5 %).
    reference : {"move", "step"}
        Residual in percent of the move ``|p1 − p0|`` (the issue's measure; the same unit
        as ``qcontrol compare``'s robustness column) or of an unshaped step's residual.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.plots.saccade import sensitivity_figure
    >>> p = qc.Plant.thesis()
    >>> fig = sensitivity_figure(p, [("msdsvs", qc.saccade(p, 0, 4))], errors=[-0.1, 0, 0.1])
    >>> len(fig.axes), fig.axes[0].get_ylabel()
    (2, 'residual vibration [% of the move |p1 - p0|]')
    """
    if reference not in _RESIDUAL_LABELS:
        raise ValueError(f"{reference=} must be one of {', '.join(_RESIDUAL_LABELS)}")
    fig = Figure(figsize=(9, 4), layout="constrained")
    axes = fig.subplots(1, 2, sharey=True)
    for ax, parameter, name in zip(axes, ("frequency", "damping"),
                                   ("natural frequency", "damping ratio"), strict=True):
        for (label, command), style in zip(commands, line_styles(len(commands)), strict=True):
            curve = sensitivity(plant, command, parameter=parameter, errors=errors)
            ax.plot(100 * curve.errors, 100 * curve.values(reference), label=label, **style)
        if band is not None:
            ax.axvspan(-100 * band, 100 * band, color="0.92", lw=0)
        if limit is not None:
            ax.axhline(100 * limit, color="k", ls=":", lw=1)
        ax.set_xlabel(f"{name} error [%]")
        ax.grid(True, alpha=0.3)
    axes[0].set_ylabel(_RESIDUAL_LABELS[reference])
    outside_legend(fig, axes[0])
    fig.suptitle(title or f"sensitivity on {plant.describe()}", fontsize="small")
    return fig


def saccade_figure(plant: Plant, command: Command, *,
                   compare: Sequence[tuple[str, Command]] = (), horizon: float | None = None,
                   title: str = "") -> Figure:
    """Command levels and angle (left) with the switch-vector diagram (right).

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.plots.saccade import saccade_figure
    >>> p = qc.Plant.thesis()
    >>> fig = saccade_figure(p, qc.saccade(p, 0, 4), compare=[("step", qc.Timeline.step(0, 4))])
    >>> len(fig.axes)
    3
    >>> line = saccade_figure(p, qc.saccade(p, 0, 16)).axes[1].get_lines()[0]
    >>> bool(abs(line.get_ydata()[-1] - p.angle_of_level(16)) < 1e-6)  # at rest: 16.1 Hz used
    True
    """
    entries = [("saccade", command)] + list(compare)
    end = max(float(np.max(c.times)) if len(c.times) else 0.0 for _, c in entries)
    horizon = horizon if horizon is not None else max(0.1, 2.0 * end + 0.02)
    t = np.linspace(-0.05 * horizon, horizon, 1500)
    fig = Figure(figsize=(11, 5), layout="constrained")
    grid = fig.add_gridspec(2, 2, width_ratios=(1.6, 1), height_ratios=(1, 2))
    ax_level = fig.add_subplot(grid[0, 0])
    ax_angle = fig.add_subplot(grid[1, 0], sharex=ax_level)
    ax_vec = fig.add_subplot(grid[:, 1])
    for (label, cmd), style in zip(entries, line_styles(len(entries)), strict=True):
        times = np.concatenate(([t[0]], np.asarray(cmd.times, float), [horizon]))
        deltas = np.asarray(cmd.deltas, float)
        levels = float(cmd.initial_level) + np.concatenate(([0.0], np.cumsum(deltas),
                                                             [deltas.sum()]))
        ax_level.step(1e3 * times, levels, where="post", label=label, **style)
        ax_angle.plot(1e3 * t, Response(plant, cmd).angle(t), label=label, **style)
    ax_level.set_ylabel("level")
    ax_angle.set_ylabel("angle [deg]")
    ax_angle.set_xlabel("time [ms]")
    ax_angle.legend(loc="best", fontsize="small")
    for ax in (ax_level, ax_angle):
        ax.grid(True, alpha=0.3)
    draw_vectors(ax_vec, plant, command)
    ax_vec.set_title("switch vectors (Fig 83 style)", fontsize="small")
    if title:
        fig.suptitle(title)
    return fig


def tradeoff_figure(fronts: Sequence[tuple[float, Sequence[tuple[int, float, float]]]], *,
                    budget: int, references: Sequence[tuple[str, int, float, float]] = (),
                    title: str = "") -> Figure:
    """Time / switches / robustness trade-off of band-robust saccades.

    Parameters
    ----------
    fronts : sequence of (limit_pct, candidates)
        For each residual limit (% of the move over the frequency band), the feasible
        candidates as ``(switches, last_switch_s, worst_residual_pct)``.  Left: the last
        switch of the fastest command within each switch budget up to ``budget`` (one
        staircase per limit); right: that time against the limit, for a few budgets.
    budget : int
        The largest switch budget searched (the staircases stop there).
    references : sequence of (label, switches, last_switch_s, worst_residual_pct)
        Other designs to mark (e.g. ZVD-like robust MSDSVS).

    Examples
    --------
    >>> from qcontrol.plots.saccade import tradeoff_figure
    >>> fig = tradeoff_figure([(5.0, [(6, 0.0538, 4.99), (20, 0.0447, 4.99)])], budget=28,
    ...                       references=[("ZVD-like", 6, 0.0715, 1.43)])
    >>> len(fig.axes), fig.axes[0].get_xlabel()
    (2, 'switch budget [unit toggles]')
    """
    fig = Figure(figsize=(10, 4), layout="constrained")
    time_ax, limit_ax = fig.subplots(1, 2)

    def fastest(candidates, within: int) -> float:
        ends = [end for switches, end, _ in candidates if switches <= within]
        return 1e3 * min(ends) if ends else float("nan")

    budgets = np.arange(1, budget + 1)
    for limit, candidates in fronts:
        time_ax.step(budgets, [fastest(candidates, b) for b in budgets], where="post",
                     label=f"<= {limit:g} % over the band")
    shown = sorted({switches for _, c in fronts for switches, _, _ in c})
    limits = [limit for limit, _ in fronts]
    drawn: list[list[float]] = []
    for within in shown:
        line = [fastest(c, within) for _, c in fronts]
        if any(np.allclose(line, other, equal_nan=True) for other in drawn):
            continue  # a budget that buys nothing over a smaller one
        drawn.append(line)
        limit_ax.plot(limits, line, "o-", label=f"<= {within} toggles")
    for label, switches, end, worst in references:
        for ax, x in ((time_ax, switches), (limit_ax, worst)):
            if ax is time_ax and switches > budget:
                continue
            ax.plot(x, 1e3 * end, "k^")
            ax.annotate(f"{label} ({switches} toggles)", (x, 1e3 * end), fontsize="x-small",
                        xytext=(4, 4), textcoords="offset points")
    time_ax.set_xlabel("switch budget [unit toggles]")
    time_ax.set_ylabel("last switch of the fastest command [ms]")
    limit_ax.set_xlabel("worst residual over the band, limit [% of the move]")
    limit_ax.set_ylabel("last switch of the fastest command [ms]")
    for ax in (time_ax, limit_ax):
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize="small")
    fig.suptitle(title or "band-robust saccades: time / switches / robustness", fontsize="small")
    return fig


def robustness_figure(points: Sequence[tuple[str, int, float, float]], *, title: str = "") -> Figure:
    """The time / switches / robustness trade-off of a scenario's saccade designs.

    One marker per design at its last switch (x) and its worst residual vibration over the
    natural-frequency band (y, the ``robust_residual_pct`` metric), labelled with its name and
    unit toggles: the lower left is fast and robust; the labels say what it costs in switches.

    Parameters
    ----------
    points : sequence of (label, switches, last_switch_s, worst_residual_pct)
    title : str

    Examples
    --------
    >>> from qcontrol.plots.saccade import robustness_figure
    >>> fig = robustness_figure([("MSDSVS", 4, 0.030, 31.0), ("band-robust", 20, 0.0447, 4.99)])
    >>> ax = fig.axes[0]
    >>> ax.get_xlabel(), len(ax.texts)
    ('last switch [ms]', 2)
    """
    fig = Figure(figsize=(7, 4.5), layout="constrained")
    ax = fig.subplots()
    for k, (label, switches, last_switch, worst) in enumerate(points):
        ax.scatter([1e3 * last_switch], [worst], s=30 + 6 * switches, color=f"C{k % 10}",
                   marker="os^Dv<>ph*"[(k // 10) % 10], zorder=3)
        ax.annotate(f"{label} ({switches} toggles)", (1e3 * last_switch, worst),
                    textcoords="offset points", xytext=(6, 4), fontsize=8)
    ax.margins(x=0.3, y=0.08)   # room for the labels right of the markers
    ax.set_xlabel("last switch [ms]")
    ax.set_ylabel("worst residual over the band [% of the move]")
    ax.grid(True, alpha=0.3)
    ax.set_title(title or "time / switches / robustness (marker size: unit toggles)")
    return fig
