"""The saccade options, declared once (see :mod:`qcontrol.synth.options`).

:class:`SaccadeOptions` are the options of :func:`qcontrol.saccade` /
:func:`qcontrol.design_saccade`; the registry entry ``msdsvs`` takes the same plus
``tick_rounding`` (:class:`MsdsvsOptions`).
"""

from __future__ import annotations

from dataclasses import dataclass

from qcontrol.synth.options import Options, option
from qcontrol.synth.saccade.patterns import LEVEL_MODES

__all__ = ["OBJECTIVES", "ROBUSTNESS", "MsdsvsOptions", "SaccadeOptions"]

OBJECTIVES = ("min_switches", "min_time")
ROBUSTNESS = ("none", "zvd")


@dataclass(frozen=True)
class SaccadeOptions(Options):
    """Options of a saccade design (each validated once, here).

    Examples
    --------
    >>> from qcontrol.synth.saccade.options import SaccadeOptions
    >>> SaccadeOptions(min_interval_s=1, max_switches=6).min_interval_s
    1.0
    >>> SaccadeOptions(objective="fast")
    Traceback (most recent call last):
    ...
    ValueError: SaccadeOptions.objective: 'fast' is not allowed; choose one of 'min_switches', 'min_time'
    """

    objective: str = option("min_switches", "fewest toggles then earliest last switch, or the "
                            "reverse", kind=str, choices=OBJECTIVES)
    levels: str = option("bounded", "running level within [p0, p1] (eq 47), the plant's range, "
                         "or both actuators: the plant's range mirrored (antagonistic pair)", kind=str,
                         choices=LEVEL_MODES)
    robust: str = option("none", "zvd: also zero d(residual)/d(omega_n)", kind=str,
                         choices=ROBUSTNESS)
    min_interval_s: float = option(0.0, "smallest time between switches (s)", kind=float,
                                   minimum=0.0)
    max_units_per_instant: int | None = option(None, "cap on units switched at one instant",
                                               kind=int, minimum=1)
    tick_s: float | None = option(None, "controller tick (s): design on the grid k*tick",
                                  kind=float, minimum=1e-9)
    tolerance: float = option(1e-6, "largest residual vibration accepted (levels)", kind=float,
                              minimum=1e-15)
    horizon_s: float | None = option(None, "latest last switch searched (s)", kind=float,
                                     minimum=1e-6)
    max_switches: int | None = option(None, "largest number of unit toggles searched", kind=int,
                                      minimum=1)


@dataclass(frozen=True)
class MsdsvsOptions(SaccadeOptions):
    """The ``msdsvs`` registry entry's options: :class:`SaccadeOptions` plus the rounding
    comparison of scenarios.

    Examples
    --------
    >>> from qcontrol.synth.saccade.options import MsdsvsOptions
    >>> MsdsvsOptions(tick_s=1e-3, tick_rounding="naive").design_options().tick_s
    0.001
    """

    tick_rounding: str = option("aware", "aware: design on the tick grid; naive: round the "
                                "continuous design (for comparison)", kind=str,
                                choices=("aware", "naive"))

    def design_options(self) -> SaccadeOptions:
        """The :class:`SaccadeOptions` part (what :func:`qcontrol.design_saccade` takes).

        Examples
        --------
        >>> from qcontrol.synth.saccade.options import MsdsvsOptions, SaccadeOptions
        >>> type(MsdsvsOptions(objective="min_time").design_options()) is SaccadeOptions
        True
        """
        return SaccadeOptions(**{spec.name: getattr(self, spec.name)
                                 for spec in SaccadeOptions.declared()})
