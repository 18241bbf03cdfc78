"""The saccade options, declared once (see :mod:`qcontrol.synth.options`).

:class:`SaccadeOptions` are the options of :func:`qcontrol.saccade` /
:func:`qcontrol.design_saccade`; the registry entry ``msdsvs`` takes the same plus
``tick_rounding`` (:class:`MsdsvsOptions`).
"""

from __future__ import annotations

from dataclasses import dataclass

from qcontrol.synth.options import Options, option
from qcontrol.synth.saccade.patterns import LEVEL_MODES

__all__ = ["OBJECTIVES", "ROBUSTNESS", "BandRobustOptions", "MsdsvsOptions", "SaccadeOptions",
           "SettleOptions"]

OBJECTIVES = ("min_switches", "min_time")
ROBUSTNESS = ("none", "zvd")
#: the search enumerates switch instants over the horizon's half periods: 4 s is ~113 of the
#: thesis plant's (searched in ~1.5 s; 10 s takes over 40 s); the thesis designs end < 0.4 s
MAX_HORIZON_S = 4.0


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
                                     minimum=1e-6, maximum=MAX_HORIZON_S)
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


@dataclass(frozen=True)
class SettleOptions(SaccadeOptions):
    """Options of the settle-optimal saccade (:mod:`.settle`, registry entry
    ``settle_optimal``): the :class:`SaccadeOptions` that pick the MSDSVS seed (its switch
    pattern is kept; ``min_interval_s`` and the level mode also bind the optimised
    instants) plus the settling band and the sampling of the band constraint.

    Examples
    --------
    >>> from qcontrol.synth.saccade.options import SettleOptions
    >>> SettleOptions(band=0.05).seed_options().objective
    'min_switches'
    >>> SettleOptions(band=1.5)
    Traceback (most recent call last):
    ...
    ValueError: SettleOptions.band: 1.5 must be <= 0.5
    """

    band: float = option(0.02, "settling band, fraction of the move (2 %)", kind=float,
                         minimum=1e-4, maximum=0.5)
    samples: int = option(400, "samples of |deviation| <= band between the settling instant "
                          "and one damped period after the last switch", kind=int, minimum=50,
                          maximum=20000)

    def seed_options(self) -> SaccadeOptions:
        """The :class:`SaccadeOptions` part (the MSDSVS seed's request).

        Examples
        --------
        >>> from qcontrol.synth.saccade.options import SaccadeOptions, SettleOptions
        >>> type(SettleOptions().seed_options()) is SaccadeOptions
        True
        """
        return SaccadeOptions(**{spec.name: getattr(self, spec.name)
                                 for spec in SaccadeOptions.declared()})


@dataclass(frozen=True)
class BandRobustOptions(Options):
    """Options of the band-robust saccade with a switch budget (:mod:`.band`, registry
    entry ``band_robust``).

    Examples
    --------
    >>> from qcontrol.synth.saccade.options import BandRobustOptions
    >>> o = BandRobustOptions()
    >>> o.limit_pct, o.frequency_error, o.max_switches
    (5.0, 0.1, 20)
    """

    limit_pct: float = option(5.0, "largest residual vibration over the band, % of the move",
                              kind=float, minimum=1e-3, maximum=100.0)
    frequency_error: float = option(0.1, "half-width of the natural-frequency band (relative; "
                                    "0.1 = +-10 %)", kind=float, minimum=1e-3, maximum=0.5)
    band_samples: int = option(41, "frequencies sampled in the band by the constraint "
                               "(checked afterwards by the refined max_residual)", kind=int,
                               minimum=3, maximum=1001)
    max_switches: int = option(20, "switch budget: most unit toggles of the command", kind=int,
                               minimum=1)
    levels: str = option("bounded", "running level within [p0, p1] (eq 47) or the plant's "
                         "range", kind=str, choices=("bounded", "actuator"))
    min_interval_s: float = option(0.0, "smallest time between switches (s)", kind=float,
                                   minimum=0.0)
    max_events: int = option(7, "most switch instants of a candidate pattern", kind=int,
                             minimum=2, maximum=15)
