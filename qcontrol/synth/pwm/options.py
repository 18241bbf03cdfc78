"""The options of the PWM baselines, declared once (see :mod:`qcontrol.synth.options`)."""

from __future__ import annotations

from dataclasses import dataclass

from qcontrol.synth.options import Options, option
from qcontrol.synth.pursuit.targets import SETTLE_LEVELS

__all__ = ["DEFAULT_WEIGHT_POSITION", "DUTY_EDGE", "MAX_SAMPLE_RATE_HZ", "LqrOptions", "OpenLoopOptions",
           "WEIGHT_GRID"]

#: a controller sample (one PWM period) holds at least ten 10 us ticks; at 10 kHz a 60 s
#: pursuit is 6e5 samples (the thesis samples at 1 kHz)
MAX_SAMPLE_RATE_HZ = 10_000.0

#: duty fractions closer than this to 0 or 1 are rounded (no sub-ns pulses)
DUTY_EDGE = 1e-9
#: ``Q_opt`` weight of the level error (``R_opt = 1``): the smallest mean RMS over the four
#: Table 13 profiles (3rd-order plant) on :data:`WEIGHT_GRID` (:func:`~qcontrol.synth.pwm.lqr_weight_sweep`)
DEFAULT_WEIGHT_POSITION = 1e3
#: the fixed grid of ``weight_position`` values the default is chosen on
WEIGHT_GRID = (1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6)

_SETTLE = ("level held after the motion: 'nearest' end of the increment to the profile's end "
           "(default), or 'target' (as the pursuit's tail, eq 64)")


@dataclass(frozen=True)
class OpenLoopOptions(Options):
    """Options of :func:`qcontrol.pwm_open_loop` and the registry entry ``pwm_open_loop``.

    Examples
    --------
    >>> from qcontrol.synth.pwm.options import OpenLoopOptions
    >>> OpenLoopOptions().settle_level, OpenLoopOptions(pulses=20).pulses
    ('nearest', 20)
    """

    pulses: int | None = option(None, "pulses over the duration (default: the task's pulses)",
                                kind=int, minimum=1)
    lag_compensation: bool = option(False, "apply eq 42 to the targets (the thesis's PWM does "
                                    "not)", kind=bool)
    settle_level: str = option("nearest", _SETTLE, kind=str, choices=SETTLE_LEVELS)


@dataclass(frozen=True)
class LqrOptions(Options):
    """Options of :func:`qcontrol.pwm_lqr` and the registry entry ``pwm_lqr``.

    Examples
    --------
    >>> from qcontrol.synth.pwm.options import LqrOptions
    >>> LqrOptions().sample_rate_hz, LqrOptions().weight_position
    (1000.0, 1000.0)
    """

    sample_rate_hz: float = option(1000.0, "controller sampling rate", kind=float, minimum=50.0,
                                   maximum=MAX_SAMPLE_RATE_HZ)
    weight_position: float = option(DEFAULT_WEIGHT_POSITION, "Q_opt weight on the level error "
                                    "(levels^2; default: best mean RMS on Table 13 over "
                                    "1e0..1e6)", kind=float, minimum=0.0)
    weight_input: float = option(1.0, "R_opt weight on the input (levels^2)", kind=float,
                                 minimum=1e-12)
    tick_s: float = option(1e-5, "PWM time resolution (the 100 kHz controller's 10 us tick)",
                           kind=float, minimum=1e-9)
    settle_level: str = option("nearest", _SETTLE, kind=str, choices=SETTLE_LEVELS)


#: the parameters both user functions share (their docstrings include it)
SHARED_PARAMETERS = """plant : Plant
        Second- or third-order model; the command is evaluated on it (no design model).
    profile : Profile, callable or str
        Desired angle in degrees above the start level on ``[0, duration]`` (a callable
        may be vectorised or scalar), or a shape name of
        :data:`qcontrol.profiles.SHAPES`; it must stay within the increment (eq 47).
    duration_s : float, optional
        Desired-motion time in seconds (required unless ``profile`` is a Profile);
        ``duration`` is its deprecated alias.
    start_level, target_level : int
        The increment ``Θ_k -> Θ_k+1`` (one level apart).
    settle_level : {"nearest", "target"}
        Level held from ``duration`` on: ``"nearest"`` (default) the end of the increment
        nearer the profile's final value (a half sine holds ``start_level``);
        ``"target"`` always ``target_level``, like the default of
        :func:`qcontrol.pursuit` (whose tail lands there by the thesis's eq 64)."""
