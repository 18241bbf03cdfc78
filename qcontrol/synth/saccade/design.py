"""``qc.saccade``: one entry point for every saccade design.

:func:`design_saccade` validates the request (:class:`~.request.SaccadeRequest`) and
hands it to one strategy: the continuous design (:mod:`.nominal`), the tick-grid design
(:mod:`.grid`) or the robust ZVD-like design (:mod:`.robust`); each is handed the
nominal strategy it builds on, so no strategy imports this module.
"""

from __future__ import annotations

from collections.abc import Sequence

from qcontrol.plant import Plant
from qcontrol.synth.options import takes_options
from qcontrol.synth.saccade.grid import design_on_ticks
from qcontrol.synth.saccade.nominal import nominal
from qcontrol.synth.saccade.options import SaccadeOptions
from qcontrol.synth.saccade.request import (
    Draft,
    SaccadeDesign,
    SaccadeRequest,
    finish,
    verified,
)
from qcontrol.synth.saccade.robust import design_zvd
from qcontrol.timeline import Exposure, Timeline

__all__ = ["design_saccade", "saccade"]


@takes_options(SaccadeOptions)
def design_saccade(
    plant: Plant,
    start_level: int,
    target_level: int,
    *,
    exposures: Sequence[Exposure] = (),
    options: SaccadeOptions,
) -> SaccadeDesign:
    """Design a zero-residual-vibration saccade and say how good it is.

    Parameters
    ----------
    plant : Plant
        Second- or third-order model; the move uses ``plant.for_move(p0, p1)``.  Only the
        oscillatory mode (``ωn, ζ`` of that model) is part of the terminal condition; a
        third-order lag is reported in ``meta["lag_residual_levels"]``.
    start_level, target_level : int
        ``p0`` and ``p1``.
    objective : {"min_switches", "min_time"}
        Fewest unit toggles then earliest last switch (MSDSVS), or earliest last switch
        then fewest toggles.
    levels : {"bounded", "actuator", "pair"}
        Running level within ``[min(p0,p1), max(p0,p1)]`` (eq 47), the plant's range,
        or both actuators (antagonist braking) over the pair range the plant declares:
        ``[min_level, max_level]`` if it has negative levels, else ``[−max_level, max_level]``.
    robust : {"none", "zvd"}
        ``"zvd"`` also nulls the derivative of the residual with respect to ``ωn``
        (and hence ``ζ``), see :mod:`.robust`.
    min_interval_s : float
        Smallest time between switches in seconds (the thesis's drivers: 0.9 ms).
    max_units_per_instant : int, optional
        Cap on ``|Aᵢ|``.  Without a minimum interval, switches whose merge would break
        the cap are kept :data:`MERGE_SPACING_S` (0.1 ms) apart.
    tick_s : float, optional
        Controller tick in seconds: design directly on the grid ``k · tick_s``
        (:mod:`.grid`) so the exported command meets ``tolerance`` after quantization.
    tolerance : float
        Largest acceptable residual vibration in levels (verified on the design model).
    horizon_s : float, optional
        Latest last switch searched, seconds (default one damped period; two with
        ``robust="zvd"``).
    max_switches : int, optional
        Largest ``Σ|Aᵢ|`` of the command, respected by every design path (default
        ``|p1 − p0| + 8`` for ``min_switches``, ``|p1 − p0| + 2·range`` for ``min_time``,
        ``|p1 − p0| + 4·range`` for robust ``min_time``).  When the time-optimal
        bang-bang command needs more toggles it is reported as a lower bound and the
        pattern search within the budget takes over.
    exposures : sequence of Exposure
        Camera frames carried by the Timeline.

    The options (every keyword but ``exposures``) are declared once, with their checks,
    by :class:`~qcontrol.synth.saccade.options.SaccadeOptions`; the registry entry
    ``msdsvs`` and scenarios use the same declaration.

    Returns
    -------
    SaccadeDesign

    Examples
    --------
    >>> import qcontrol as qc
    >>> d = qc.synth.saccade.design_saccade(qc.Plant.thesis(), 0, 4)
    >>> d.success, d.optimality, d.timeline.deltas.tolist()
    (True, 'proven', [2, 1, 1])
    >>> capped = qc.synth.saccade.design_saccade(qc.Plant.thesis(), 0, 2, max_units_per_instant=1)
    >>> capped.timeline.deltas.tolist(), capped.optimality
    ([1, 1, -1, 1], 'best_found')
    """
    request = SaccadeRequest.build(plant, start_level, target_level, options, exposures=exposures)
    if request.move == 0:
        return verified(request, Draft(
            (), (), "proven", "the start and target coincide: no switch is needed",
            {"level_bounds": list(request.bounds)}))
    if request.tick_s is not None:
        if request.robust != "none":
            raise ValueError(f"robust={request.robust!r} cannot be combined with tick_s: the "
                             "tick grid design bounds the residual on the nominal model only")
        return finish(request, design_on_ticks(request, nominal(request), nominal))
    if request.robust == "zvd":
        return finish(request, design_zvd(request, nominal))
    return finish(request, nominal(request))


@takes_options(SaccadeOptions)
def saccade(
    plant: Plant,
    start_level: int,
    target_level: int,
    *,
    exposures: Sequence[Exposure] = (),
    options: SaccadeOptions,
) -> Timeline:
    """MSDSVS saccade as a :class:`~qcontrol.Timeline` (``ValueError`` if none exists).

    Same options as :func:`design_saccade` (``objective``, ``levels``, ``robust``,
    ``min_interval_s``, ``max_units_per_instant``, ``tick_s``, ``tolerance``,
    ``horizon_s``, ``max_switches``, ``exposures``); the Timeline's ``meta`` holds the
    objective, the search space, ``optimality`` (``proven`` / ``best_found``) and its
    certificate, and ``plant`` the design model.

    Examples
    --------
    >>> import qcontrol as qc
    >>> tl = qc.saccade(qc.Plant.thesis(), start_level=0, target_level=4)
    >>> tl.deltas.tolist(), round(tl.end_time * 1e3, 2), tl.meta["optimality"]
    ([2, 1, 1], 43.36, 'proven')
    >>> qc.residual(tl.plant, tl).amplitude < 1e-12
    True
    >>> fast = qc.saccade(qc.Plant.thesis(), 0, 4, objective="min_time", levels="actuator")
    >>> fast.deltas.tolist(), round(fast.end_time * 1e3, 2)
    ([16, -16, 4], 17.36)
    """
    design = design_saccade(plant, start_level, target_level, exposures=exposures, options=options)
    if not design.success:
        raise ValueError(f"saccade {start_level}->{target_level}: {design.message}")
    return design.timeline
