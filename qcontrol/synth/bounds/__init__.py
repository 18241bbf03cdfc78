"""Certified bounds for command design, solved as convex programs (cvxpy + Clarabel).

=============  ==================================================================
``pursuit``    :func:`pursuit_limit`: the lowest RMS error any command within the
               level bounds can reach on a pursuit task (a certified lower bound)
=============  ==================================================================

Examples
--------
>>> from qcontrol.synth.bounds import pursuit_limit
>>> callable(pursuit_limit)
True
"""

from qcontrol.synth.bounds.pursuit import PursuitLimit, SolverError, pursuit_limit, remainder_bound

__all__ = ["PursuitLimit", "SolverError", "pursuit_limit", "remainder_bound"]
