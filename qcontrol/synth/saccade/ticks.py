"""Residual vibration of commands whose switches sit on a controller's tick grid.

A switch at tick ``k`` contributes ``A e^{(σ + jωd) k·tick}`` to the residual vector
(eqs 62–63); the envelope of the vibration left at the last switch ``t_N`` is, in levels,
``|c| e^{−σ t_N} |Σ Aᵢ e^{(σ+jωd) tᵢ}|`` with ``c`` the oscillatory mode's step
coefficient — the quantity :func:`qcontrol.residual` reports.  :class:`TickGrid` evaluates
it for many commands at once (the fine-tick search) and gives the matching bound on
``|R|`` for a fixed last tick (the tick MILP).  :func:`round_to_ticks` is the naive
export every tick-aware design is compared with.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from qcontrol.plant import Plant
from qcontrol.simulate import residual
from qcontrol.synth.saccade.timing import Oscillator
from qcontrol.ticks import quantize_timeline
from qcontrol.timeline import Timeline
from qcontrol.validate import seconds

__all__ = ["TickGrid", "round_to_ticks"]


@dataclass(frozen=True)
class TickGrid:
    """The grid ``k · tick`` of one design plant, with its residual measure.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.synth.saccade.ticks import TickGrid
    >>> p = qc.Plant.thesis()
    >>> grid = TickGrid.of(p, 1e-3)
    >>> tl = qc.Timeline(times=[0.0, 0.012], deltas=[2, 2])
    >>> r = grid.residual([[0, 12]], [[2, 2]])[0]
    >>> bool(abs(r - qc.residual(p, tl).amplitude) < 1e-12)
    True
    """

    oscillator: Oscillator
    coefficient: float
    tick: float

    @classmethod
    def of(cls, plant: Plant, tick: float) -> TickGrid:
        """The grid of ``plant``'s oscillatory mode (``|c|`` from :meth:`Plant.modes`).

        Examples
        --------
        >>> import qcontrol as qc
        >>> from qcontrol.synth.saccade.ticks import TickGrid
        >>> grid = TickGrid.of(qc.Plant.thesis(), 1e-5)
        >>> grid.tick, round(grid.coefficient, 4), round(grid.oscillator.damped_frequency, 2)  # 1/√(1−ζ²)
        (1e-05, 1.0186, 88.83)
        """
        if not (math.isfinite(tick) and tick > 0):
            raise ValueError(f"{tick=} must be a positive number of seconds")
        coefficient = abs(plant.oscillatory_mode()[1].coefficient)
        return cls(Oscillator.of(plant), float(coefficient), float(tick))

    @property
    def pole(self) -> complex:
        """``σ + jωd`` (1/s)."""
        return complex(self.oscillator.decay_rate, self.oscillator.damped_frequency)

    def phasors(self, ticks) -> np.ndarray:
        """``e^{(σ+jωd) k·tick}`` for integer ticks ``k`` (any shape).

        Examples
        --------
        >>> import qcontrol as qc
        >>> from qcontrol.synth.saccade.ticks import TickGrid
        >>> grid = TickGrid.of(qc.Plant.thesis(), 1e-3)
        >>> z = grid.phasors([0, 10])
        >>> complex(z[0]), round(float(abs(z[1])), 4)            # |e^{σ·10 ms}| = e^{0.1719}
        ((1+0j), 1.1876)
        """
        return np.exp(self.pole * self.tick * np.asarray(ticks, dtype=float))  # eqs 62-63

    def bound(self, tolerance: float, last_tick: int) -> float:
        """Largest ``|R|`` whose envelope at ``last_tick`` is ``tolerance`` levels.

        Examples
        --------
        >>> import math, qcontrol as qc
        >>> from qcontrol.synth.saccade.ticks import TickGrid
        >>> grid = TickGrid.of(qc.Plant.thesis(), 1e-5)
        >>> b = grid.bound(1e-6, 4336)                     # 1e-6 level at a last switch of 43.36 ms
        >>> bool(math.isclose(b * grid.coefficient * math.exp(-grid.oscillator.decay_rate * 0.04336), 1e-6))
        True
        """
        return tolerance * math.exp(self.oscillator.decay_rate * last_tick * self.tick) / (
            self.coefficient)

    def residual(self, ticks, amplitudes) -> np.ndarray:
        """Envelope in levels at the last switch, one value per row of ``ticks``.

        ``ticks`` and ``amplitudes`` have shape ``(commands, events)``, sorted in time
        along each row (the last column is the last switch).

        Examples
        --------
        >>> import qcontrol as qc
        >>> from qcontrol.synth.saccade.ticks import TickGrid
        >>> p = qc.Plant.thesis()
        >>> grid = TickGrid.of(p, 1e-5)
        >>> r = grid.residual([[0, 2089, 4336], [0, 2089, 4337]], [[2, 1, 1], [2, 1, 1]])
        >>> tl = qc.Timeline(times=[0.0, 0.02089, 0.04336], deltas=[2, 1, 1])
        >>> bool(abs(r[0] - qc.residual(p, tl).amplitude) < 1e-15), r.round(6).tolist()
        (True, [0.000379, 0.000543])
        """
        k = np.asarray(ticks, dtype=float)
        a = np.asarray(amplitudes, dtype=float)
        vector = np.sum(a * self.phasors(k), axis=-1)
        return self.coefficient * np.exp(-self.oscillator.decay_rate * self.tick * k[..., -1]) * (
            np.abs(vector))


def round_to_ticks(timeline: Timeline, tick: float) -> Timeline:
    """Naive quantization: every switch moved to the nearest tick (coinciding ones merged).

    This is what exporting a continuous design to a ``tick``-period controller does;
    compare its residual with a tick-aware design (``qc.saccade(..., tick_s=tick)``).

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.synth.saccade.ticks import round_to_ticks
    >>> p = qc.Plant.thesis()
    >>> tl = qc.saccade(p, 0, 4)
    >>> rounded = round_to_ticks(tl, 1e-3)
    >>> [round(t, 6) for t in rounded.times.tolist()]
    [0.0, 0.021, 0.043]
    >>> qc.residual(p, rounded).amplitude > 0.02   # levels: rounding broke the cancellation
    True
    >>> rounded.meta["optimality"], rounded.meta["residual_levels"] > 0.02   # meta says so too
    ('none', True)
    """
    tick = seconds("tick", tick)
    rounded = quantize_timeline(timeline.replace(meta={}), tick, coinciding="merge")
    meta = {**dict(timeline.meta), "rounded_to_tick_s": tick}
    if "optimality" in meta:  # a design's claims hold for the continuous command only
        meta.update(continuous_optimality=meta["optimality"], optimality="none",
                    certificate=f"the continuous design rounded to the nearest {tick:g}-s tick "
                                "(naive export): no residual bound holds after rounding",
                    pattern=rounded.deltas.tolist(), switches=rounded.n_switches,
                    last_switch_ms=1e3 * rounded.end_time)
    if timeline.plant is not None and len(rounded.times):
        check = residual(timeline.plant, rounded)
        meta.update(residual_levels=check.amplitude, lag_residual_levels=check.lag_amplitude)
    return rounded.replace(meta=meta)
