"""The options of the MPC peer, declared once (see :mod:`qcontrol.synth.options`)."""

from __future__ import annotations

from dataclasses import dataclass

from qcontrol.synth.options import Options, option
from qcontrol.synth.pursuit.targets import SETTLE_LEVELS
from qcontrol.synth.pwm.options import DEFAULT_WEIGHT_POSITION, MAX_SAMPLE_RATE_HZ

__all__ = ["QUANTIZERS", "MpcOptions"]

#: how the continuous MPC input becomes a whole level for the sample
QUANTIZERS = ("nearest", "sigma_delta")


@dataclass(frozen=True)
class MpcOptions(Options):
    """Options of :func:`qcontrol.synth.mpc.mpc` and the registry entry ``mpc``.

    Examples
    --------
    >>> from qcontrol.synth.mpc import MpcOptions
    >>> MpcOptions().horizon, MpcOptions().quantizer, MpcOptions(quantizer="sigma_delta").quantizer
    (30, 'nearest', 'sigma_delta')
    """

    sample_rate_hz: float = option(1000.0, "controller sampling rate", kind=float, minimum=50.0,
                                   maximum=MAX_SAMPLE_RATE_HZ)
    horizon: int = option(30, "prediction horizon in samples", kind=int, minimum=1, maximum=500)
    weight_position: float = option(DEFAULT_WEIGHT_POSITION, "weight on the squared level "
                                    "error (as PWM-LQR's Q_opt)", kind=float, minimum=0.0)
    weight_input: float = option(1.0, "weight on the squared input deviation from the "
                                 "reference input (as PWM-LQR's R_opt)", kind=float,
                                 minimum=1e-12)
    quantizer: str = option("nearest", "continuous input -> whole level per sample: 'nearest' "
                            "level, or 'sigma_delta' (first-order error feedback)", kind=str,
                            choices=QUANTIZERS)
    settle_level: str = option("nearest", "level held after the motion: 'nearest' end of the "
                               "increment to the profile's end, or 'target'", kind=str,
                               choices=SETTLE_LEVELS)
