"""Tick quantization: snap switch instants to the real-time controller's clock, and say
what it costs.

The thesis's FPGA ran its control loop at 100 kHz (Table 19: receive desired position,
position estimation, exposure monitoring at 100 kHz; the switching process at 400 kHz),
so switch instants are multiples of a tick ``T`` (default 10 µs).  Snapping moves every
switch by at most ``T/2``.  A switch ``Aᵢ`` moved by ``δᵢ`` changes the residual modal
state (eqs 62–63 with damping, :func:`qcontrol.modal_states`) by
``Aᵢ e^{s(t_N − tᵢ)} (e^{−s δᵢ} − 1)``, ``|·| ≲ |Aᵢ| |s| δᵢ``, so the residual vibration
it adds is at most ``|c| |s| Σ|Aᵢ| δᵢ`` levels (``c`` the mode's coefficient in the unit
step response).  On the thesis's 2nd-order plant ``|c| = 1/√(1−ζ²) = 1.019`` and
``|s| = ωn = 90.5 rad/s``; at 10 µs (``δ ≤ 5 µs``) that is
``1.019 × 90.5 × 5·10⁻⁶ ≈ 4.6·10⁻⁴`` level, **≈ 0.046 % of a level per unit switched**,
in the worst case (the errors of several switches partly cancel on average).
:func:`quantization_report` computes it exactly on the model instead of bounding it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from qcontrol import metrics
from qcontrol.durations import DEFAULT_TICK_S, format_tick, parse_interval, parse_tick, shown_seconds
from qcontrol.plant import Plant
from qcontrol.simulate import modal_states
from qcontrol.ticks import quantize_timeline, snap_ticks, tick_times
from qcontrol.timeline import Timeline

__all__ = [
    "DEFAULT_TICK_S",
    "QuantizationReport",
    "format_tick",
    "parse_interval",
    "parse_tick",
    "quantization_report",
    "quantize_timeline",
    "shown_seconds",
    "snap_ticks",
    "tick_times",
]

@dataclass(frozen=True)
class QuantizationReport:
    """What snapping a timeline to a tick costs, on a stated plant.

    Attributes
    ----------
    tick_s : float
        Tick period.
    plant : Plant
        The linear model evaluated (``plant.for_command(timeline)``, §3.2.2).
    quantized : Timeline
        The snapped command.
    max_shift_s, rms_shift_s : float
        Largest and RMS displacement of a switch instant (≤ ``tick_s / 2``).
    residual_exact, residual_quantized : float
        Residual vibration envelope in levels (eqs 62–63), both taken at the later of
        the two last switches so they compare at one instant (this is
        :func:`qcontrol.residual`'s amplitude when the last switch did not move).
    residual_added : float
        ``residual_quantized − residual_exact`` (levels, may be negative).
    residual_difference : float
        Envelope of the *difference* of the two free vibrations (levels): the
        vibration quantization adds whatever its phase; ``≥ |residual_added|``.
    settling_exact_s, settling_quantized_s : float
        Settling time into ``band`` of the move (NaN for a zero net move).
    band : float
        Settling band as a fraction of the move.
    """

    tick_s: float
    plant: Plant
    quantized: Timeline
    max_shift_s: float
    rms_shift_s: float
    residual_exact: float
    residual_quantized: float
    residual_added: float
    residual_difference: float
    settling_exact_s: float
    settling_quantized_s: float
    band: float

    @property
    def settling_change_s(self) -> float:
        """``settling_quantized_s − settling_exact_s``."""
        return self.settling_quantized_s - self.settling_exact_s

    def to_dict(self) -> dict[str, float | str]:
        """Plain numbers (for JSON / table metadata).

        Examples
        --------
        >>> import qcontrol as qc
        >>> from qcontrol.export import quantization_report
        >>> d = quantization_report(qc.saccade(qc.Plant.thesis(), 0, 4), "1ms").to_dict()
        >>> d["tick_s"], round(d["max_shift_s"] * 1e6, 3), round(d["residual_quantized_levels"], 4)
        (0.001, 364.016, 0.0367)
        """
        return {
            "tick_s": self.tick_s,
            "plant": self.plant.describe(),
            "max_shift_s": self.max_shift_s,
            "rms_shift_s": self.rms_shift_s,
            "residual_exact_levels": self.residual_exact,
            "residual_quantized_levels": self.residual_quantized,
            "residual_added_levels": self.residual_added,
            "residual_difference_levels": self.residual_difference,
            "settling_exact_s": self.settling_exact_s,
            "settling_quantized_s": self.settling_quantized_s,
            "band": self.band,
        }

    def to_text(self) -> str:
        """Human summary (used by ``qcontrol export``).

        Examples
        --------
        >>> import qcontrol as qc
        >>> from qcontrol.export import quantization_report
        >>> print(quantization_report(qc.saccade(qc.Plant.thesis(), 0, 4), "10us").to_text())
        ... # doctest: +ELLIPSIS
        tick 10us: switches moved by <= 4.016 us (rms 2.326 us); residual vibration ... -> 3.790e-04
        levels (added +3.790e-04, difference envelope 3.790e-04 = 0.038% of a level); settling (2%)
        39.025 -> 39.025 ms; plant: order 2, fn 14.4 Hz, zeta 0.19, 0.6407 deg/level, levels 0..16
        """
        if math.isnan(self.settling_exact_s) and math.isnan(self.settling_quantized_s):
            settling = "n/a (no net move)"
        else:
            settling = f"{self.settling_exact_s * 1e3:.3f} -> {self.settling_quantized_s * 1e3:.3f} ms"
        return (
            f"tick {format_tick(self.tick_s)}: switches moved by <= {self.max_shift_s * 1e6:.3f} us "
            f"(rms {self.rms_shift_s * 1e6:.3f} us); residual vibration {self.residual_exact:.3e} -> "
            f"{self.residual_quantized:.3e} levels (added {self.residual_added:+.3e}, "
            f"difference envelope {self.residual_difference:.3e} = {self.residual_difference:.3%} "
            f"of a level); settling ({self.band:.0%}) {settling}; plant: {self.plant.describe()}"
        )


def _settling(plant: Plant, timeline: Timeline, band: float) -> float:
    if timeline.final_level == timeline.initial_level:
        return math.nan
    return metrics.settling_time(plant, timeline, band)


def quantization_report(
    timeline: Timeline,
    tick_s: float | str = DEFAULT_TICK_S,
    *,
    plant: Plant | None = None,
    band: float = 0.02,
) -> QuantizationReport:
    """Residual vibration and settling time of the snapped command versus the exact one.

    Parameters
    ----------
    timeline : Timeline
        The exact command.
    tick_s : float or str
        Tick period (seconds, or a string for :func:`parse_tick`).
    plant : Plant, optional
        Model to judge on (default: the timeline's design plant).  Its amplitude rule
        is applied explicitly (``plant.for_command(timeline)``); second or third
        order as given.
    band : float
        Settling band, fraction of the move.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.export import quantization_report
    >>> p = qc.Plant.thesis()
    >>> half = 3.14159265 / p.damped_frequency          # two switches half a period apart
    >>> tl = qc.Timeline(times=[0.0, half], deltas=[1, 1], plant=p)  # (not zero-vibration)
    >>> r = quantization_report(tl, "1ms")
    >>> r.max_shift_s <= 0.5e-3, r.residual_difference < 0.04
    (True, True)
    """
    tick = parse_tick(tick_s)
    if plant is None:
        if timeline.plant is None:
            raise ValueError("plant=None and the timeline carries no plant: pass the plant to judge on")
        plant = timeline.plant
    model = plant.for_command(timeline)  # the one plant-per-move rule (§3.2.2)
    quantized = quantize_timeline(timeline, tick)
    shift = quantized.times - timeline.times
    exact_amp = quant_amp = difference = 0.0
    if timeline.n_events:
        # both free vibrations carried to the common instant T = the later last switch
        end = max(timeline.end_time, quantized.end_time)
        k, mode = model.oscillatory_mode()
        # eqs 62-63 with damping: w(T) = Σ A_i e^{s (T - t_i)}
        w_exact = modal_states(model, timeline.times, timeline.deltas)[-1, k] * np.exp(
            mode.pole * (end - timeline.end_time))
        w_quant = modal_states(model, quantized.times, quantized.deltas)[-1, k] * np.exp(
            mode.pole * (end - quantized.end_time))
        exact_amp = float(abs(mode.coefficient * w_exact))
        quant_amp = float(abs(mode.coefficient * w_quant))
        difference = float(abs(mode.coefficient * (w_quant - w_exact)))
    return QuantizationReport(
        tick_s=tick,
        plant=model,
        quantized=quantized,
        max_shift_s=float(np.abs(shift).max()) if shift.size else 0.0,
        rms_shift_s=float(np.sqrt(np.mean(shift**2))) if shift.size else 0.0,
        residual_exact=exact_amp,
        residual_quantized=quant_amp,
        residual_added=quant_amp - exact_amp,
        residual_difference=difference,
        settling_exact_s=_settling(model, timeline, band),
        settling_quantized_s=_settling(model, quantized, band),
        band=band,
    )
