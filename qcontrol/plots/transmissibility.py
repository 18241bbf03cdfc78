"""Fig 61: transmissibility of the mount against the frequency of the base motion."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from qcontrol.plant import Plant
from qcontrol.transmissibility import isolation_frequency_hz, transmissibility, transmissibility_peak

__all__ = ["transmissibility_figure"]


def transmissibility_figure(plant: Plant, *, max_frequency_hz: float = 200.0,
                            title: str | None = None) -> Figure:
    """|T| (eq 35) on log axes, with the resonance peak and the isolation frequency √2·fₙ.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.plots.transmissibility import transmissibility_figure
    >>> fig = transmissibility_figure(qc.Plant.thesis())
    >>> fig.axes[0].get_xscale(), fig.axes[0].get_yscale()
    ('log', 'log')
    """
    f = np.logspace(-1, np.log10(max_frequency_hz), 600)
    fig = Figure(figsize=(7, 4.2), dpi=100)
    ax = fig.add_subplot()
    ax.loglog(f, transmissibility(plant, f), color="tab:blue",
              label=f"eq 35: fn {plant.natural_frequency_hz:g} Hz, zeta {plant.damping_ratio:g}")
    fp, tp = transmissibility_peak(plant)
    ax.plot([fp], [tp], "o", color="tab:red", label=f"peak {tp:.2f} at {fp:.1f} Hz")
    fi = isolation_frequency_hz(plant)
    ax.axvline(fi, color="grey", ls="--", lw=1, label=f"|T| = 1 at sqrt(2) fn = {fi:.1f} Hz")
    ax.axhline(1.0, color="grey", lw=0.6)
    ax.set_xlabel("frequency of the base (frame) motion [Hz]")
    ax.set_ylabel("camera / base angle |T|")
    ax.set_title(title or "Transmissibility of the mount (Fig 61, eq 35)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig
