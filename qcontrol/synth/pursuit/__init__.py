"""Smooth pursuit within one level increment (thesis Chapter VI, §6.3).

A pursuit command has two parts:

1. **tracking** during the image-acquisition (exposure) window: Algorithm 1, pulse
   primitives on a periodic ON grid (eq 45) whose OFF instants make the response hit
   the targets sampled on the desired motion (eqs 46–61), with the midpoint reference
   switch of Figs 79–80 (:mod:`.tracking`);
2. a **vibration-suppression tail** after the window: the fewest extra switches that
   land on ``Θ_k+1`` with no residual vibration (eqs 62–71, :mod:`.tail`).  That is the
   thesis's parity rule and the default (``settle_level="target"``), also for a profile
   that ends back on ``Θ_k`` (half triangle, half sine, ``|sin|``);
   ``settle_level="nearest"`` mirrors the rule to land on the end of the increment
   nearer the profile's end, as the PWM baselines do by default.

Model: Algorithm 1 designs on the *second-order* model (eq 43).  Given a third-order
plant (eq 40) it designs on :meth:`Plant.second_order_part` and feeds it the lag
compensated motion ``θ_des = θ_d + τ θ̇_d`` (eq 42, Fig 74b); the command is meant to be
evaluated on the third-order plant.  ``objective="rms"`` (beyond the thesis) keeps
Algorithm 1's switch pattern but moves all tracking instants jointly to minimise the RMS
error over the window on the full model given (:mod:`.optimise`).

``tail=False`` is the thesis's *tracking-only* controller of Tables 14–15: tracking goes
on over the whole desired-motion duration and nothing is switched after it.

=============  ==================================================================
``targets``    the desired motion, eq 42 compensation, the ON grid (eqs 45–48)
``tracking``   Algorithm 1 (eqs 49–61)
``on_time``    the drivers' minimum switching interval inside Algorithm 1
``tail``       the vibration-suppression tail (eqs 62–71)
``optimise``   jointly optimised instants (``objective="rms"``)
``options``    :class:`PursuitOptions`, declared once
``design``     :func:`design_pursuit` (:class:`PursuitDesign`) and :func:`pursuit`
``method``     the registry entry
=============  ==================================================================
"""
from qcontrol.synth.pursuit.design import PursuitDesign, design_pursuit, pursuit
from qcontrol.synth.pursuit.method import METHOD
from qcontrol.synth.pursuit.on_time import IntervalLimitError, constrained_sides
from qcontrol.synth.pursuit.optimise import RmsOptimum, optimise_timings
from qcontrol.synth.pursuit.options import OBJECTIVES, PursuitOptions
from qcontrol.synth.pursuit.tail import Tail, TailError, undamped_tail_phases, vibration_tail
from qcontrol.synth.pursuit.targets import make_task
from qcontrol.synth.pursuit.tracking import (
    InfeasiblePrimitiveError,
    Primitive,
    Tracking,
    TrackingOptions,
    equivalent_impulse,
    iter_track,
    max_displacement,
    primitive_response,
    track,
)

__all__ = [
    "METHOD",
    "OBJECTIVES",
    "InfeasiblePrimitiveError",
    "IntervalLimitError",
    "Primitive",
    "PursuitDesign",
    "PursuitOptions",
    "RmsOptimum",
    "Tail",
    "TailError",
    "Tracking",
    "TrackingOptions",
    "constrained_sides",
    "design_pursuit",
    "equivalent_impulse",
    "iter_track",
    "make_task",
    "max_displacement",
    "optimise_timings",
    "primitive_response",
    "pursuit",
    "track",
    "undamped_tail_phases",
    "vibration_tail",
]
