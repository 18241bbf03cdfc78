"""Saccades: minimum-switching discrete-switching vibration suppression (MSDSVS) and kin.

Chapter III §3.1 of the thesis (after Schultz & Ueda [96]): move from level ``p0`` to
``p1`` with integer level changes only, so that the vibration after the last switch is
exactly zero on the design model — deterministically, optimally for a stated objective,
and saying whether the optimum is proven.  See ``docs/saccades.md`` for the method.

Modules
-------
``timing``        the closure problem ``α + β e^{(κ+j)θ} + γ e^{(κ+j)T} = 0`` (eqs 62–63)
``patterns``      integer amplitude patterns, level bounds (eq 47), timing structures
``search``        exhaustive pattern search with branch-and-bound on the last switch
``time_optimal``  bang-bang extremals certified by Pontryagin's principle
``robust``        ZVD-like commands (zero derivative of the residual in ``ωn``, §3.3)
``ticks``         residual on a tick grid, naive rounding
``grid``          tick-aware design (MILPs on coarse grids, scipy/HiGHS; trims on fine ones)
``trims``         fine-tick design: the continuous optimum on ticks closed by two unit trims
``shapers``       ZV / ZVD (continuous references) and UM-ZV
``sensitivity``   residual vibration vs frequency / damping error (Fig 12)
``request``       the validated request, the drafts strategies return, the result object
``nominal``       continuous strategies: fewest switches, minimum time
``grid``          tick-grid strategy (MILP / unit trims); ``robust`` the ZVD-like strategy
``design``        :func:`saccade` / :func:`design_saccade`: validation and dispatch
``methods``       registry entries ``msdsvs``, ``um_zv``, ``zv``, ``zvd``
"""

from qcontrol.synth.saccade.design import design_saccade, saccade
from qcontrol.synth.saccade.methods import METHODS
from qcontrol.synth.saccade.options import OBJECTIVES, ROBUSTNESS, MsdsvsOptions, SaccadeOptions
from qcontrol.synth.saccade.patterns import LEVEL_MODES
from qcontrol.synth.saccade.request import SaccadeDesign, SaccadeRequest
from qcontrol.synth.saccade.sensitivity import SensitivityCurve, max_residual, sensitivity
from qcontrol.synth.saccade.shapers import ReferenceCommand, um_zv, zv, zvd
from qcontrol.synth.saccade.ticks import round_to_ticks

__all__ = ["LEVEL_MODES", "METHODS", "OBJECTIVES", "ROBUSTNESS", "MsdsvsOptions", "ReferenceCommand",
           "SaccadeOptions",
           "SaccadeDesign", "SaccadeRequest", "SensitivityCurve", "design_saccade",
           "max_residual", "round_to_ticks", "saccade", "sensitivity", "um_zv", "zv", "zvd"]
