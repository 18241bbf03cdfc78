"""Constrained MPC peer for smooth pursuit (cvxpy / Clarabel).

The tracker a control engineer would try first instead of PWM-LQR: linear MPC on the
plant's level model (ZOH at 1 kHz), the level bounds of the increment as hard input
constraints, the LQR's weights and its Riccati terminal cost; the continuous first
move is quantized to a whole level per sample (nearest level, or ΣΔ error feedback)
and the exactly propagated plant state is fed back.

=============  ==================================================================
``options``    :class:`MpcOptions`, declared once
``problem``    :class:`MpcProblem`: the condensed QP, built once, Clarabel re-solved
               with a new linear term each sample (and its cvxpy Parameter form)
``tracker``    :func:`mpc` and the registry entry ``mpc``
=============  ==================================================================

Examples
--------
>>> from qcontrol.synth.mpc import MPC_METHOD
>>> MPC_METHOD.name
'mpc'
"""

from qcontrol.synth.mpc.options import QUANTIZERS, MpcOptions
from qcontrol.synth.mpc.problem import MpcProblem
from qcontrol.synth.mpc.tracker import MPC_METHOD, mpc

__all__ = ["MPC_METHOD", "QUANTIZERS", "MpcOptions", "MpcProblem", "mpc"]
