"""Measured response, the identified model's response and the fit residual (Fig 9 style)."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from qcontrol.identification import Identification

__all__ = ["identification_figure"]


def identification_figure(fit: Identification, *, title: str = "") -> Figure:
    """Two stacked panels: data and fitted model (top), residual in degrees (bottom).

    The model curve is :meth:`Identification.model`, i.e. :func:`qcontrol.simulate` on the
    identified plant; the legend states the fitted parameters with their intervals.

    Examples
    --------
    >>> import numpy as np, qcontrol as qc
    >>> from qcontrol.plots import identification_figure
    >>> t = np.arange(0.0, 0.5, 1e-3)
    >>> fit = qc.identify(t, qc.simulate(qc.Plant.thesis(), qc.Timeline.step(0, 1, at=0.02), t))
    >>> len(identification_figure(fit).axes)
    2
    """
    t, y = fit.times, fit.angles
    dense = np.linspace(float(t[0]), float(t[-1]), max(2000, 4 * t.size))
    fig = Figure(figsize=(8, 5.5), layout="constrained")
    ax_fit, ax_res = fig.subplots(2, 1, sharex=True, height_ratios=(2, 1))
    ax_fit.plot(t * 1e3, y, ".", ms=2, color="0.5", label=f"measured ({t.size} samples)")
    lo, hi = fit.intervals["natural_frequency_hz"]
    zlo, zhi = fit.intervals["damping_ratio"]
    label = (f"model, order {fit.order}: fn {fit.natural_frequency_hz:.4g} Hz "
             f"[{lo:.4g}, {hi:.4g}], zeta {fit.damping_ratio:.4g} [{zlo:.4g}, {zhi:.4g}], "
             f"{fit.gain_deg_per_level:.4g} deg/level")
    if fit.time_constant_s is not None:
        label += f", tau {fit.time_constant_s * 1e3:.3g} ms"
    if fit.large_stroke_frequency_hz is not None:
        label += f", {fit.large_stroke_frequency_hz:.4g} Hz large moves"
    ax_fit.plot(dense * 1e3, fit.model(dense), "C0-", lw=1.2, label=label)
    ax_res.plot(t * 1e3, y - fit.model(t), ".", ms=2, color="C3")
    ax_res.axhline(0.0, color="k", lw=0.8)
    ax_fit.set_ylabel("angle [deg]")
    ax_res.set_ylabel("data - model [deg]")
    ax_res.set_xlabel("time [ms]")
    ax_res.set_title(f"residual RMS {fit.residual_rms_deg:.3g} deg, "
                     f"{fit.confidence:.0%} intervals in brackets", fontsize="small", loc="right")
    for ax in (ax_fit, ax_res):
        ax.grid(True, alpha=0.3)
    ax_fit.legend(loc="best", fontsize="small")
    if title:
        fig.suptitle(title)
    return fig
