"""Synthesis methods and their registry.

The registry is the tuple :data:`METHODS`: every strategy scenarios and the CLI can
use, nothing more.  Each entry is a :class:`~qcontrol.synth.base.Method`.

=================  ==========================================================
``step``           unshaped step (baseline)
``pursuit``        Algorithm 1 pulse-primitive tracking + vibration-suppression tail (§6.3)
``pwm_open_loop``  open-loop PWM on Algorithm 1's pulse grid (Table 13 baseline)
``pwm_lqr``        LQR at 1 kHz with PWM-quantized input (Fig 73 baseline)
``mpc``            constrained MPC (Clarabel) at 1 kHz, quantized to whole levels (peer)
``msdsvs``         MSDSVS saccade, zero residual vibration: min switches / min time,
                   bounded / actuator / pair levels, robust (ZVD-like), tick grid (§3.1)
``um_zv``          unity-magnitude ZV shaper +D -D +D (integer)
``zv``, ``zvd``    continuous ZV / ZVD shapers (reference only, not implementable)
=================  ==========================================================

Examples
--------
>>> from qcontrol.synth import method_names
>>> "step" in method_names()
True
"""

from __future__ import annotations

from qcontrol.synth import mpc as _mpc
from qcontrol.synth import pursuit as _pursuit
from qcontrol.synth import pwm as _pwm
from qcontrol.synth import saccade as _saccade
from qcontrol.synth import step as _step
from qcontrol.synth.base import Method, Option, PursuitTask, SaccadeTask, ScanTask, Task

__all__ = [
    "METHODS",
    "Method",
    "Option",
    "PursuitTask",
    "SaccadeTask",
    "ScanTask",
    "Task",
    "get_method",
    "method_names",
]

METHODS: tuple[Method, ...] = (_step.METHOD, _pursuit.METHOD, _pwm.OPEN_LOOP_METHOD,
                               _pwm.LQR_METHOD, _mpc.MPC_METHOD, *_saccade.METHODS)


def method_names() -> tuple[str, ...]:
    """Names of the registered methods, in registry order.

    Examples
    --------
    >>> from qcontrol.synth import method_names
    >>> method_names()[0]
    'step'
    """
    return tuple(method.name for method in METHODS)


def get_method(name: str) -> Method:
    """The registered method called ``name`` (``ValueError`` listing the names if none).

    Examples
    --------
    >>> from qcontrol.synth import get_method
    >>> get_method("step").tasks
    frozenset({'saccade'})
    """
    for method in METHODS:
        if method.name == name:
            return method
    raise ValueError(f"unknown method {name!r}; registered: {', '.join(method_names())}")
