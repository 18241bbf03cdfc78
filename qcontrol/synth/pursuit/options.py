"""The pursuit options, declared once (see :mod:`qcontrol.synth.options`)."""

from __future__ import annotations

from dataclasses import dataclass

from qcontrol.synth.options import Options, option
from qcontrol.synth.pursuit.on_time import INTERVAL_TOLERANCE
from qcontrol.synth.pursuit.targets import SETTLE_LEVELS

__all__ = ["OBJECTIVES", "PursuitOptions"]

OBJECTIVES = ("targets", "rms")


@dataclass(frozen=True)
class PursuitOptions(Options):
    """Options of :func:`qcontrol.pursuit` and of the registry entry ``pursuit``.

    Examples
    --------
    >>> from qcontrol.synth.pursuit.options import PursuitOptions
    >>> PursuitOptions(min_on_time_s=0.0009).tolerance
    0.001
    >>> PursuitOptions(settle_level="top")
    Traceback (most recent call last):
    ...
    ValueError: PursuitOptions.settle_level: 'top' is not allowed; choose one of 'target', 'nearest'
    """

    pulses: int | None = option(None, "pulse primitives m over the duration (default: the "
                                "task's pulses)", kind=int, minimum=1)
    objective: str = option("targets", "'targets': Algorithm 1 as in the thesis; 'rms': all "
                            "instants optimised jointly for the RMS error", kind=str,
                            choices=OBJECTIVES)
    rms_solver: str = option("slsqp", "optimiser of objective='rms': 'slsqp' (scipy, analytic "
                             "gradient) or 'ipopt' (CasADi, exact gradient and Hessian); see "
                             "docs/pursuit.md for the measured comparison", kind=str,
                             choices=("slsqp", "ipopt"))
    tail: bool = option(True, "vibration-suppression tail after the exposure window; False = "
                        "tracking only over the whole duration (Tables 14-15)", kind=bool)
    lag_compensation: bool | None = option(None, "eq 42 (default: on for a third-order plant)",
                                           kind=bool)
    tolerance: float = option(0.001, "largest target shortfall (levels) accepted, and recorded "
                              "in meta, before an infeasible primitive (eq 61) raises",
                              kind=float, minimum=0.0)
    min_on_time_s: float = option(0.0, "shortest time a unit stays ON (the drivers' 0.9 ms, "
                                  "§4.1.2; export with a wear-levelling policy); 0 = "
                                  "unconstrained", kind=float, minimum=0.0)
    interval_tolerance: float = option(INTERVAL_TOLERANCE, "largest target miss (levels) "
                                       "accepted when min_on_time_s moves an OFF instant, "
                                       "before it raises", kind=float, minimum=0.0)
    settle_level: str = option("target", "'target': the tail lands on target_level (eq 64, the "
                               "thesis); 'nearest': on the end of the increment nearer the "
                               "profile's end", kind=str, choices=SETTLE_LEVELS)
