"""``qc.saccade``: one entry point for every saccade design, and its result object.

The design plant is ``plant.for_move(p0, p1)`` (the amplitude-dependent frequency rule of
§3.2.2), widened to ``±units`` for ``levels="pair"``; it is stored in the Timeline
(``plant=``) together with metadata saying which objective was met, over which search
space, and whether the optimum is proven or only the best found.  Every command is
verified on the design model with :func:`qcontrol.residual` before it is returned.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from types import MappingProxyType
from typing import Any

import numpy as np

from qcontrol.plant import Plant
from qcontrol.simulate import residual
from qcontrol.synth.saccade.patterns import level_bounds
from qcontrol.synth.saccade.search import (
    Candidate,
    SearchLimits,
    SearchOutcome,
    earliest_switches,
    fewest_switches,
)
from qcontrol.synth.saccade.time_optimal import bang_bang
from qcontrol.synth.saccade.timing import Oscillator
from qcontrol.timeline import Exposure, Timeline

__all__ = ["OBJECTIVES", "ROBUSTNESS", "SaccadeDesign", "SaccadeRequest", "design_saccade",
           "saccade"]

OBJECTIVES = ("min_switches", "min_time")
ROBUSTNESS = ("none", "zvd")


@dataclass(frozen=True)
class SaccadeRequest:
    """A validated saccade request (what :func:`design_saccade` was asked for).

    Times are in seconds; ``horizon`` and ``max_switches`` are ``None`` for the
    defaults (one damped period, two for ``robust="zvd"``; ``|move| + 8`` toggles).

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.synth.saccade.design import SaccadeRequest
    >>> r = SaccadeRequest.build(qc.Plant.thesis(), 0, 4)
    >>> r.move, r.bounds, r.plant.natural_frequency_hz
    (4, (0, 4), 14.4)
    """

    plant: Plant
    start_level: int
    target_level: int
    objective: str = "min_switches"
    levels: str = "bounded"
    robust: str = "none"
    min_interval: float = 0.0
    max_units_per_instant: int | None = None
    tick: float | None = None
    tolerance: float = 1e-6
    horizon: float | None = None
    max_switches: int | None = None
    exposures: tuple[Exposure, ...] = ()
    bounds: tuple[int, int] = (0, 0)

    @classmethod
    def build(cls, plant: Plant, start_level: int, target_level: int, **options: Any
              ) -> SaccadeRequest:
        """Validate the options and pick the design plant for the move."""
        if not isinstance(plant, Plant):
            raise ValueError(f"plant={plant!r} must be a qcontrol.Plant")
        objective = options.get("objective", "min_switches")
        if objective not in OBJECTIVES:
            raise ValueError(f"{objective=} must be one of {', '.join(OBJECTIVES)}")
        robust = options.get("robust", "none")
        if robust not in ROBUSTNESS:
            raise ValueError(f"{robust=} must be one of {', '.join(ROBUSTNESS)}")
        levels = options.get("levels", "bounded")
        bounds = level_bounds(plant, start_level, target_level, levels)
        design = plant.for_move(int(start_level), int(target_level))
        if levels == "pair":
            units = plant.units_per_actuator
            design = design.replace(min_level=-units, max_level=units)
        fields = dict(options)
        fields.update(plant=design, start_level=int(start_level), target_level=int(target_level),
                      bounds=bounds, objective=objective, robust=robust, levels=levels,
                      exposures=tuple(options.get("exposures", ())))
        request = cls(**fields)
        request._check()
        return request

    def _check(self) -> None:
        min_interval = self.min_interval
        if not (isinstance(min_interval, (int, float)) and math.isfinite(min_interval)
                and min_interval >= 0):
            raise ValueError(f"{min_interval=} must be a finite number of seconds >= 0")
        cap = self.max_units_per_instant
        if cap is not None and (isinstance(cap, bool) or not isinstance(cap, int) or cap < 1):
            raise ValueError(f"max_units_per_instant={cap!r} must be a positive integer or None")
        for name in ("tick", "horizon"):
            value = getattr(self, name)
            if value is not None and not (isinstance(value, (int, float)) and
                                          math.isfinite(value) and value > 0):
                raise ValueError(f"{name}={value!r} must be a positive number of seconds or None")
        tolerance = self.tolerance
        if not (isinstance(tolerance, (int, float)) and math.isfinite(tolerance) and tolerance > 0):
            raise ValueError(f"{tolerance=} must be a positive number of levels")
        top = self.max_switches
        if top is not None and (isinstance(top, bool) or not isinstance(top, int) or top < 1):
            raise ValueError(f"max_switches={top!r} must be a positive integer or None")
        if top is not None and top < abs(self.move):
            raise ValueError(f"max_switches={top} is below the {abs(self.move)} toggles the move "
                             f"{self.start_level} -> {self.target_level} needs at least")

    @property
    def move(self) -> int:
        return self.target_level - self.start_level

    @property
    def oscillator(self) -> Oscillator:
        return Oscillator.of(self.plant)

    def limits(self, *, horizon_periods: float, max_switches: int) -> SearchLimits:
        """Search limits in the angle domain (relative levels, rad)."""
        osc = self.oscillator
        horizon = (osc.angle(self.horizon) if self.horizon is not None
                   else horizon_periods * 2 * math.pi)
        top = self.max_switches if self.max_switches is not None else max_switches
        return SearchLimits(
            lower=self.bounds[0] - self.start_level,
            upper=self.bounds[1] - self.start_level,
            cap=self.max_units_per_instant,
            min_interval=float(osc.angle(self.min_interval)),
            horizon=float(horizon),
            max_switches=top,
        )


@dataclass(frozen=True)
class SaccadeDesign:
    """Outcome of :func:`design_saccade`.

    Attributes
    ----------
    timeline : Timeline or None
        The command (``None`` when ``success`` is False).
    success : bool
        Whether a command meeting every constraint was found.
    message : str
        What was achieved, or why nothing was (and what to relax).
    optimality : str
        ``"proven"`` (optimal over the stated search space), ``"best_found"`` or
        ``"none"``.
    certificate : str
        The argument behind ``optimality``, in words.
    search : mapping
        The search space (JSON data, also stored in ``timeline.meta["search"]``).
    """

    timeline: Timeline | None
    success: bool
    message: str
    optimality: str
    certificate: str
    search: Mapping[str, Any] = field(default_factory=lambda: MappingProxyType({}))


def _timeline(request: SaccadeRequest, times: Sequence[float], deltas: Sequence[int],
              meta: Mapping[str, Any]) -> Timeline:
    return Timeline(times=np.asarray(times, dtype=float), deltas=list(deltas),
                    initial_level=request.start_level, min_level=request.bounds[0],
                    max_level=request.bounds[1], exposures=request.exposures,
                    plant=request.plant, meta=meta)


def _search_meta(request: SaccadeRequest, limits: SearchLimits, outcome: SearchOutcome | None
                 ) -> dict[str, Any]:
    osc = request.oscillator
    data: dict[str, Any] = {
        "level_bounds": list(request.bounds),
        "max_switches": limits.max_switches,
        "horizon_ms": 1e3 * float(osc.time(limits.horizon)),
        "min_interval_ms": 1e3 * request.min_interval,
        "max_units_per_instant": request.max_units_per_instant,
        "root_grid_rad": limits.spacing,
    }
    if outcome is not None:
        data["closure_problems"] = outcome.problems
        data["switch_counts_examined"] = list(outcome.switch_counts)
        data["complete"] = outcome.complete
        data["notes"] = list(outcome.notes)
    return data


def finish(request: SaccadeRequest, candidate: Candidate | None, *, optimality: str,
           certificate: str, search: Mapping[str, Any], method: str = "msdsvs",
           extra: Mapping[str, Any] | None = None, failure: str = "") -> SaccadeDesign:
    """Turn a candidate (angles) into a verified Timeline with metadata."""
    if candidate is None:
        return SaccadeDesign(None, False, failure, "none", certificate, MappingProxyType(search))
    osc = request.oscillator
    times = [0.0] + [float(osc.time(a)) for a in candidate.angles[1:]]
    return finish_times(request, times, candidate.pattern, optimality=optimality,
                        certificate=certificate, search=search, method=method,
                        extra={"structure": candidate.structure, **(extra or {})})


def finish_times(request: SaccadeRequest, times: Sequence[float], pattern: Sequence[int], *,
                 optimality: str, certificate: str, search: Mapping[str, Any],
                 method: str = "msdsvs", extra: Mapping[str, Any] | None = None
                 ) -> SaccadeDesign:
    """Verified Timeline from switch times in seconds (shared by every design path)."""
    draft = _timeline(request, times, pattern, {})
    check = residual(request.plant, draft)
    meta = {
        "method": method,
        "objective": request.objective,
        "levels": request.levels,
        "robust": request.robust,
        "tick_s": request.tick,
        "pattern": [int(a) for a in pattern],
        "switches": draft.n_switches,
        "last_switch_ms": 1e3 * draft.end_time,
        "residual_levels": check.amplitude,
        "lag_residual_levels": check.lag_amplitude,
        "optimality": optimality,
        "certificate": certificate,
        "search": dict(search),
        "design_plant": request.plant.describe(),
        **(extra or {}),
    }
    timeline = draft.replace(meta=meta)
    if draft.final_level != request.target_level:
        return SaccadeDesign(None, False,
                             f"internal error: the command ends at level {draft.final_level}, "
                             f"not {request.target_level}", "none", certificate,
                             MappingProxyType(dict(search)))
    if not check.amplitude <= request.tolerance:
        return SaccadeDesign(None, False,
                             f"the command's residual vibration {check.amplitude:.3e} levels "
                             f"exceeds tolerance={request.tolerance:g}", "none", certificate,
                             MappingProxyType(dict(search)))
    message = (f"{request.objective} {request.start_level}->{request.target_level} "
               f"({request.levels}): {draft.n_switches} switches, last at "
               f"{1e3 * draft.end_time:.3f} ms, residual {check.amplitude:.1e} levels; "
               f"{optimality.replace('_', ' ')}")
    return SaccadeDesign(timeline, True, message, optimality, certificate,
                         MappingProxyType(dict(search)))


def _nominal(request: SaccadeRequest) -> SaccadeDesign:
    osc = request.oscillator
    move = request.move
    if request.objective == "min_switches":
        limits = request.limits(horizon_periods=1.0, max_switches=abs(move) + 8)
        outcome = fewest_switches(osc, move, limits)
        if not outcome.complete and (limits.cap is not None or limits.min_interval > 0):
            # constraints only remove commands: a proven unconstrained optimum that meets
            # them is the constrained optimum too
            free = fewest_switches(osc, move, replace(limits, cap=None, min_interval=0.0))
            if free.complete and free.best is not None and not free.best.violations(limits):
                outcome = SearchOutcome(
                    free.best, outcome.problems + free.problems, free.switch_counts, True,
                    ("the unconstrained optimum meets the minimum interval and the cap",))
        search = _search_meta(request, limits, outcome)
        window = 1e3 * float(osc.time(limits.horizon))
        if outcome.best is None:
            return finish(request, None, optimality="none", certificate="", search=search,
                          failure=(f"no zero-vibration command with at most {limits.max_switches}"
                                   f" switches ends within {window:.1f} ms under the constraints"
                                   + ("" if outcome.complete else
                                      " in the searched space (" + "; ".join(outcome.notes) + ")")
                                   + "; raise max_switches or horizon, or relax min_interval / "
                                   "max_units_per_instant"))
        best = outcome.best
        proven = outcome.complete
        parts = [
            f"fewest switches: every integer pattern with fewer than {best.switches} toggles "
            f"and levels in [{request.bounds[0]}, {request.bounds[1]}] was examined and none "
            f"cancels the vibration within {window:.1f} ms; among the {best.switches}-toggle "
            "patterns this one has the earliest last switch",
            *(["all event counts and every stationary/boundary timing structure were solved"]
              if proven else []),
            *outcome.notes,
            f"roots located on a {limits.spacing:.4g}-rad grid (with root-pair detection) and "
            "refined by brentq",
        ]
        certificate = "; ".join(parts) + "."
        return finish(request, best, optimality="proven" if proven else "best_found",
                      certificate=certificate, search=search)
    # ----- min_time
    limits = request.limits(horizon_periods=1.0,
                            max_switches=abs(move) + 2 * (request.bounds[1] - request.bounds[0]))
    extremal = bang_bang(osc, move, limits.lower, limits.upper, horizon=limits.horizon)
    problems = extremal.violations(limits) if extremal is not None else ("none found",)
    if extremal is not None and not problems:
        certificate = (
            "time-optimal over every command with levels in "
            f"[{request.bounds[0]}, {request.bounds[1]}] (integer or not): Pontryagin's maximum "
            "principle is necessary and sufficient for this linear time-optimal problem; the "
            "command is the bang-bang extremal (first/last arc <= pi/wd, switches pi/wd apart), "
            "which is unique, so no tie-break applies."
        )
        return finish(request, extremal.candidate, optimality="proven", certificate=certificate,
                      search=_search_meta(request, limits, None),
                      extra={"arcs_levels": [request.start_level + a for a in extremal.arcs]})
    outcome = earliest_switches(osc, move, limits)
    search = _search_meta(request, limits, outcome)
    bound = ("" if extremal is None else
             f"the unconstrained time-optimal command ({1e3 * float(osc.time(extremal.candidate.end)):.3f}"
             f" ms) is a lower bound but {'; '.join(problems)}; ")
    if outcome.best is None:
        return finish(request, None, optimality="none", certificate=bound, search=search,
                      failure=(f"no zero-vibration command with at most {limits.max_switches} "
                               "switches meets the constraints within the horizon; "
                               "relax min_interval / max_units_per_instant or raise horizon"))
    certificate = (bound + "best over integer patterns with at most "
                   f"{limits.max_switches} toggles and every event count/structure searched"
                   + (" (" + "; ".join(outcome.notes) + ")" if outcome.notes else ""))
    return finish(request, outcome.best, optimality="best_found", certificate=certificate,
                  search=search)


def design_saccade(
    plant: Plant,
    start_level: int = 0,
    target_level: int = 4,
    *,
    objective: str = "min_switches",
    levels: str = "bounded",
    robust: str = "none",
    min_interval: float = 0.0,
    max_units_per_instant: int | None = None,
    tick: float | None = None,
    tolerance: float = 1e-6,
    horizon: float | None = None,
    max_switches: int | None = None,
    exposures: Sequence[Exposure] = (),
) -> SaccadeDesign:
    """Design a zero-residual-vibration saccade and say how good it is.

    Parameters
    ----------
    plant : Plant
        Second- or third-order model; the move uses ``plant.for_move(p0, p1)``.  Only the
        oscillatory mode (``ωn, ζ`` of that model) is nulled; a third-order lag is
        reported in ``meta["lag_residual_levels"]``.
    start_level, target_level : int
        ``p0`` and ``p1``.
    objective : {"min_switches", "min_time"}
        Fewest unit toggles then earliest last switch (MSDSVS), or earliest last switch
        then fewest toggles.
    levels : {"bounded", "actuator", "pair"}
        Running level within ``[min(p0,p1), max(p0,p1)]`` (eq 47), the plant's range,
        or ``±units`` (both actuators, antagonist braking).
    robust : {"none", "zvd"}
        ``"zvd"`` also nulls the derivative of the residual with respect to ``ωn``
        (and hence ``ζ``), see :mod:`.robust`.
    min_interval : float
        Smallest time between switches in seconds (the thesis's drivers: 0.9 ms).
    max_units_per_instant : int, optional
        Cap on ``|Aᵢ|``.
    tick : float, optional
        Controller tick in seconds: design directly on the grid ``k · tick``
        (:mod:`.grid`) so the exported command meets ``tolerance`` after quantization.
    tolerance : float
        Largest acceptable residual vibration in levels (verified on the design model).
    horizon : float, optional
        Latest last switch searched, seconds (default one damped period; two with
        ``robust="zvd"``).
    max_switches : int, optional
        Largest ``Σ|Aᵢ|`` examined (default ``|p1 − p0| + 8``; ``min_time`` fallback
        ``|p1 − p0| + 2·range``).
    exposures : sequence of Exposure
        Camera frames carried by the Timeline.

    Returns
    -------
    SaccadeDesign

    Examples
    --------
    >>> import qcontrol as qc
    >>> d = qc.synth.saccade.design_saccade(qc.Plant.thesis(), 0, 4)
    >>> d.success, d.optimality, d.timeline.deltas.tolist()
    (True, 'proven', [2, 1, 1])
    """
    request = SaccadeRequest.build(
        plant, start_level, target_level, objective=objective, levels=levels, robust=robust,
        min_interval=min_interval, max_units_per_instant=max_units_per_instant, tick=tick,
        tolerance=tolerance, horizon=horizon, max_switches=max_switches, exposures=exposures)
    if request.move == 0:
        return finish_times(request, [], [], optimality="proven",
                            certificate="the start and target coincide: no switch is needed",
                            search={"level_bounds": list(request.bounds)})
    if request.tick is not None:
        from qcontrol.synth.saccade.grid import design_on_ticks

        return design_on_ticks(request)
    if request.robust == "zvd":
        from qcontrol.synth.saccade.robust import design_zvd

        return design_zvd(request)
    return _nominal(request)


def saccade(
    plant: Plant,
    start_level: int = 0,
    target_level: int = 4,
    **options: Any,
) -> Timeline:
    """MSDSVS saccade as a :class:`~qcontrol.Timeline` (``ValueError`` if none exists).

    Same options as :func:`design_saccade`; the Timeline's ``meta`` holds the objective,
    the search space, ``optimality`` (``proven`` / ``best_found``) and its certificate,
    and ``plant`` the design model.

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
    design = design_saccade(plant, start_level, target_level, **options)
    if not design.success:
        raise ValueError(f"saccade {start_level}->{target_level}: {design.message}")
    return design.timeline
