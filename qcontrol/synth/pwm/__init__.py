"""PWM baselines for smooth pursuit (thesis §6.2, Fig 73, Table 13).

``pwm_open_loop``
    The comparison of Table 13: the same periodic ON grid and number of pulses as
    Algorithm 1 (eq 45), but each pulse's width is *linear in its target*,
    ``Δt_j = (t_k+1 − t_k)/m · x_tar,j`` (duty = the target's fraction of the level,
    eq 48's targets), ignoring the dynamics.  No lag compensation by default (the
    thesis's PWM "does not account for dynamics").
``pwm_lqr``
    The feedback baseline of Fig 73: a discrete LQR (python-control :func:`control.dlqr`
    on the zero-order-hold model, 1 kHz) minimising eq 39's cost on the deviation from a
    reference state trajectory, whose continuous input ``ũ`` is quantized to integer
    levels by PWM inside every sample: level ``⌊ũ⌋ + 1`` for the fraction
    ``ũ − ⌊ũ⌋`` of the sample (leading edge), then ``⌊ũ⌋``.  The quantization error is
    corrected iteratively: the plant state is propagated *exactly* under the quantized
    input (matrix exponentials of the sub-intervals) and fed back at the next sample.
    The infinite-horizon gain is the finite-horizon optimum of eq 39 with the terminal
    weight ``S_opt`` equal to the Riccati solution.  The reference state and input come
    from the desired output and its derivatives (``x = O⁻¹[y, ẏ, …]``,
    ``u = (y⁽ⁿ⁾ − C Aⁿ x)/(C Aⁿ⁻¹ B)``, exact for the linear plant; derivatives beyond
    the profile's analytic first one by finite differences on a 0.1 ms grid).

After the motion both hold a level from ``duration`` on: by default the end of the
increment nearer the profile's final value (``settle_level="nearest"``; the pursuit's
tail lands on ``target_level`` by default, eq 64 — ``settle_level="target"`` gives the
baselines that behaviour, ``"nearest"`` gives it to :func:`qcontrol.pursuit`).

Both work in the normalised level coordinate of the increment, like Algorithm 1
(:func:`~qcontrol.synth.pursuit.targets.desired_motion`): with a measured level table
(``level_angles_deg``, Fig 71) the angle is a static, piecewise-linear map of the level,
linear within the increment, so the reference is the level whose angle is the desired
one and the LQR regulates the level (``Q`` on the level error).  Both check that the
profile stays within the increment and keep the levels within it (eq 47's bounds), and
both return :class:`~qcontrol.Timeline`, so every metric and plot applies.

PWM-LQR weights: ``R_opt = weight_input = 1`` and ``Q_opt = weight_position · CᵀC`` with
``weight_position = 1e3``, chosen by one global rule, stated and reproducible with
:func:`lqr_weight_sweep` (``python benchmarks/bench_pursuit.py --lqr-weights``): on the
decade grid ``1e0 … 1e6``, the weight with the smallest mean RMS error over the four
Table 13 profiles on the third-order plant the comparison is made on.  The baseline is
thus tuned in its own favour, once, and the same default is used on every profile and
plant (the best weight of a single profile differs: 1e2 on test 4, 1e5 on the Fig 73
ramp of the second-order plant; docs/pursuit.md prints the sweep).

==============  =============================================================
``options``     :class:`OpenLoopOptions`, :class:`LqrOptions` (declared once)
``open_loop``   :func:`pwm_open_loop` and its registry entry
``lqr``         :func:`pwm_lqr`, the LQR gain and the exact sampled propagation
``tuning``      :func:`lqr_weight_sweep`: the reproducible weight rule
==============  =============================================================
"""

from qcontrol.synth.pwm.lqr import LQR_METHOD, level_model, lqr_gain, pwm_lqr, sample_instants
from qcontrol.synth.pwm.open_loop import OPEN_LOOP_METHOD, pwm_open_loop
from qcontrol.synth.pwm.options import (
    DEFAULT_WEIGHT_POSITION,
    WEIGHT_GRID,
    LqrOptions,
    OpenLoopOptions,
)
from qcontrol.synth.pwm.tuning import WeightSweep, lqr_weight_sweep

__all__ = [
    "DEFAULT_WEIGHT_POSITION",
    "LQR_METHOD",
    "OPEN_LOOP_METHOD",
    "WEIGHT_GRID",
    "LqrOptions",
    "OpenLoopOptions",
    "WeightSweep",
    "level_model",
    "lqr_gain",
    "lqr_weight_sweep",
    "pwm_lqr",
    "pwm_open_loop",
    "sample_instants",
]
