"""``qc.saccade``: one entry point for every saccade design, and its result object.

The design plant is ``plant.for_move(p0, p1)`` (the amplitude-dependent frequency rule of
§3.2.2), widened to ``±units`` for ``levels="pair"``; it is stored in the Timeline
(``plant=``) together with metadata saying which objective was met, over which search
space, and whether the optimum is proven or only the best found.  Every design path
(pattern search, bang-bang, robust, tick grid) returns a :class:`Draft`; it is verified on
the design model with :func:`qcontrol.residual` here before it becomes a Timeline.
"""

from __future__ import annotations

import math
import numbers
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

__all__ = ["MERGE_SPACING_S", "OBJECTIVES", "ROBUSTNESS", "Draft", "SaccadeDesign",
           "SaccadeRequest", "design_saccade", "saccade"]

OBJECTIVES = ("min_switches", "min_time")
ROBUSTNESS = ("none", "zvd")
MERGE_SPACING_S = 1e-4  # s: near-merge spacing under a cap when no minimum interval is set


def _empty() -> Mapping[str, Any]:
    return MappingProxyType({})


def _is_integer(value: Any) -> bool:
    """An integer (Python or numpy), not a bool."""
    return isinstance(value, numbers.Integral) and not isinstance(value, (bool, np.bool_))


def _is_number(value: Any) -> bool:
    """A real number (Python or numpy), not a bool."""
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


def _plain(value: Any) -> Any:
    """numpy integers and floats as Python ``int``/``float`` (other values unchanged)."""
    if _is_integer(value):
        return int(value)
    if _is_number(value):
        return float(value)
    return value


@dataclass(frozen=True)
class SaccadeRequest:
    """A validated saccade request (what :func:`design_saccade` was asked for).

    Times are in seconds; ``horizon_s`` and ``max_switches`` are ``None`` for the
    defaults (one damped period, two for ``robust="zvd"``; ``|move| + 8`` toggles for
    ``min_switches``, ``|move| + 2·range`` for ``min_time``, ``|move| + 4·range`` for
    robust ``min_time``).

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.synth.saccade.design import SaccadeRequest
    >>> r = SaccadeRequest.build(qc.Plant.thesis(), 0, 4, min_interval_s=0.9e-3)
    >>> r.move, r.bounds, r.plant.natural_frequency_hz, r.min_interval_s
    (4, (0, 4), 14.4, 0.0009)
    """

    plant: Plant
    start_level: int
    target_level: int
    objective: str = "min_switches"
    levels: str = "bounded"
    robust: str = "none"
    min_interval_s: float = 0.0
    max_units_per_instant: int | None = None
    tick_s: float | None = None
    tolerance: float = 1e-6
    horizon_s: float | None = None
    max_switches: int | None = None
    exposures: tuple[Exposure, ...] = ()
    bounds: tuple[int, int] = (0, 0)

    @classmethod
    def build(cls, plant: Plant, start_level: int, target_level: int, **options: Any
              ) -> SaccadeRequest:
        """Validate the options and pick the design plant for the move.

        Examples
        --------
        >>> import qcontrol as qc
        >>> from qcontrol.synth.saccade.design import SaccadeRequest
        >>> r = SaccadeRequest.build(qc.Plant.thesis(), 0, 16, levels="pair")
        >>> r.bounds, r.plant.natural_frequency_hz, r.plant.min_level   # §3.2.2 rule, both actuators
        ((-16, 16), 16.1, -16)
        >>> SaccadeRequest.build(qc.Plant.thesis(), 0, 4, objective="fast")
        Traceback (most recent call last):
        ...
        ValueError: objective='fast' must be one of min_switches, min_time
        """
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
        fields = {name: _plain(value) for name, value in options.items()}
        fields.update(plant=design, start_level=int(start_level), target_level=int(target_level),
                      bounds=bounds, objective=objective, robust=robust, levels=levels,
                      exposures=tuple(options.get("exposures", ())))
        request = cls(**fields)
        request._check()
        return request

    def _check(self) -> None:
        min_interval_s = self.min_interval_s
        if not (_is_number(min_interval_s) and math.isfinite(min_interval_s)
                and min_interval_s >= 0):
            raise ValueError(f"{min_interval_s=} must be a finite number of seconds >= 0")
        cap = self.max_units_per_instant
        if cap is not None and not (_is_integer(cap) and cap >= 1):
            raise ValueError(f"max_units_per_instant={cap!r} must be a positive integer or None")
        for name in ("tick_s", "horizon_s"):
            value = getattr(self, name)
            if value is not None and not (_is_number(value) and math.isfinite(value)
                                          and value > 0):
                raise ValueError(f"{name}={value!r} must be a positive number of seconds or None")
        tolerance = self.tolerance
        if not (_is_number(tolerance) and math.isfinite(tolerance) and tolerance > 0):
            raise ValueError(f"{tolerance=} must be a positive number of levels")
        top = self.max_switches
        if top is not None and not (_is_integer(top) and top >= 1):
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

    @property
    def default_max_switches(self) -> int:
        """``|move| + 8`` for ``min_switches``; ``|move| + 2·range`` for ``min_time``.

        ``|move| + 2·range`` is exactly the toggle count of the two-arc bang-bang command
        (hi, lo, target) that is time-optimal here; with ``robust="zvd"`` it is
        ``|move| + 4·range``, the five-event pattern alternating between the bounds.
        """
        if self.objective == "min_switches":
            return abs(self.move) + 8
        arcs = 4 if self.robust == "zvd" else 2
        return abs(self.move) + arcs * (self.bounds[1] - self.bounds[0])

    def limits(self, *, horizon_periods: float, max_switches: int | None = None) -> SearchLimits:
        """Search limits in the angle domain (relative levels, rad).

        ``max_switches`` overrides :attr:`default_max_switches` unless the request set one.

        Examples
        --------
        >>> import qcontrol as qc
        >>> from qcontrol.synth.saccade.design import SaccadeRequest
        >>> r = SaccadeRequest.build(qc.Plant.thesis(), 0, 4, min_interval_s=0.9e-3)
        >>> lim = r.limits(horizon_periods=1.0)
        >>> lim.lower, lim.upper, round(lim.min_interval, 4), round(lim.horizon, 4), lim.max_switches
        (0, 4, 0.0799, 6.2832, 12)
        """
        osc = self.oscillator
        horizon = (osc.angle(self.horizon_s) if self.horizon_s is not None
                   else horizon_periods * 2 * math.pi)
        top = (self.max_switches if self.max_switches is not None else
               max_switches if max_switches is not None else self.default_max_switches)
        merge = (float(osc.angle(MERGE_SPACING_S))
                 if self.max_units_per_instant is not None and self.min_interval_s == 0 else 0.0)
        return SearchLimits(
            lower=self.bounds[0] - self.start_level,
            upper=self.bounds[1] - self.start_level,
            cap=self.max_units_per_instant,
            min_interval=float(osc.angle(self.min_interval_s)),
            horizon=float(horizon),
            max_switches=top,
            merge_spacing=merge,
        )

    def search_summary(self, limits: SearchLimits, outcome: SearchOutcome | None = None
                       ) -> dict[str, Any]:
        """The search space as JSON data (stored in ``timeline.meta["search"]``).

        Examples
        --------
        >>> import qcontrol as qc
        >>> from qcontrol.synth.saccade.design import SaccadeRequest
        >>> r = SaccadeRequest.build(qc.Plant.thesis(), 0, 4)
        >>> s = r.search_summary(r.limits(horizon_periods=1.0))
        >>> s["level_bounds"], s["max_switches"], round(s["horizon_ms"], 2)
        ([0, 4], 12, 70.73)
        """
        osc = self.oscillator
        data: dict[str, Any] = {
            "level_bounds": list(self.bounds),
            "max_switches": limits.max_switches,
            "horizon_ms": 1e3 * float(osc.time(limits.horizon)),
            "min_interval_ms": 1e3 * self.min_interval_s,
            "max_units_per_instant": self.max_units_per_instant,
            "root_grid_rad": limits.spacing,
        }
        if limits.merge_spacing > 0:
            data["near_merge_spacing_ms"] = 1e3 * MERGE_SPACING_S
        if outcome is not None:
            data["closure_problems"] = outcome.problems
            data["switch_counts_examined"] = list(outcome.switch_counts)
            data["complete"] = outcome.complete
            data["notes"] = list(outcome.notes)
        return data


@dataclass(frozen=True)
class Draft:
    """A command found by one design path, before it is verified and becomes a Timeline.

    Attributes
    ----------
    times : tuple of float
        Switch instants in seconds (the first is 0).
    pattern : tuple of int
        Level change at each instant.
    optimality : str
        ``"proven"`` or ``"best_found"``.
    certificate : str
        The argument behind ``optimality``.
    search : mapping
        The search space (JSON data).
    extra : mapping
        More metadata for the Timeline (e.g. the timing structure).

    Examples
    --------
    >>> from qcontrol.synth.saccade.design import Draft
    >>> d = Draft((0.0, 0.01), (1, 1), "best_found", "example", {})
    >>> d.pattern, d.optimality
    ((1, 1), 'best_found')
    """

    times: tuple[float, ...]
    pattern: tuple[int, ...]
    optimality: str
    certificate: str
    search: Mapping[str, Any]
    extra: Mapping[str, Any] = field(default_factory=_empty)

    @classmethod
    def of(cls, request: SaccadeRequest, candidate: Candidate, *, optimality: str,
           certificate: str, search: Mapping[str, Any],
           extra: Mapping[str, Any] | None = None) -> Draft:
        """A draft from a search candidate (angles converted to seconds).

        Examples
        --------
        >>> import qcontrol as qc
        >>> from qcontrol.synth.saccade.design import Draft, SaccadeRequest
        >>> from qcontrol.synth.saccade.search import fewest_switches
        >>> request = SaccadeRequest.build(qc.Plant.thesis(), 0, 4)
        >>> limits = request.limits(horizon_periods=1.0)
        >>> best = fewest_switches(request.oscillator, request.move, limits).best
        >>> draft = Draft.of(request, best, optimality="proven", certificate="exhaustive", search={})
        >>> draft.pattern, [round(t * 1e3, 2) for t in draft.times], draft.extra["structure"]  # ms
        ((2, 1, 1), [0.0, 20.89, 43.36], 'free')
        """
        osc = request.oscillator
        times = (0.0,) + tuple(float(osc.time(a)) for a in candidate.angles[1:])
        return cls(times, tuple(candidate.pattern), optimality, certificate, dict(search),
                   {"structure": candidate.structure, **(extra or {})})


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
    search: Mapping[str, Any] = field(default_factory=_empty)

    @classmethod
    def failed(cls, message: str, search: Mapping[str, Any], certificate: str = ""
               ) -> SaccadeDesign:
        """An unsuccessful design: no Timeline, ``optimality="none"``.

        Examples
        --------
        >>> from qcontrol.synth.saccade.design import SaccadeDesign
        >>> d = SaccadeDesign.failed("nothing found", {"max_switches": 4})
        >>> d.success, d.timeline, d.optimality
        (False, None, 'none')
        """
        return cls(None, False, message, "none", certificate, MappingProxyType(dict(search)))


def _verified(request: SaccadeRequest, draft: Draft, method: str = "msdsvs") -> SaccadeDesign:
    """The Timeline of ``draft`` with metadata, checked on the design model."""
    draft_tl = Timeline(times=np.asarray(draft.times, dtype=float), deltas=list(draft.pattern),
                        initial_level=request.start_level, min_level=request.bounds[0],
                        max_level=request.bounds[1], exposures=request.exposures,
                        plant=request.plant)
    check = residual(request.plant, draft_tl)
    search = dict(draft.search)
    meta = {
        "method": method,
        "objective": request.objective,
        "levels": request.levels,
        "robust": request.robust,
        "tick_s": request.tick_s,
        "pattern": [int(a) for a in draft.pattern],
        "switches": draft_tl.n_switches,
        "last_switch_ms": 1e3 * draft_tl.end_time,
        "residual_levels": check.amplitude,
        "lag_residual_levels": check.lag_amplitude,
        "optimality": draft.optimality,
        "certificate": draft.certificate,
        "search": search,
        "design_plant": request.plant.describe(),
        **dict(draft.extra),
    }
    if draft_tl.final_level != request.target_level:
        return SaccadeDesign.failed(f"internal error: the command ends at level "
                                    f"{draft_tl.final_level}, not {request.target_level}",
                                    search, draft.certificate)
    if not check.amplitude <= request.tolerance:
        return SaccadeDesign.failed(f"the command's residual vibration {check.amplitude:.3e} "
                                    f"levels exceeds tolerance={request.tolerance:g}", search,
                                    draft.certificate)
    message = (f"{request.objective} {request.start_level}->{request.target_level} "
               f"({request.levels}): {draft_tl.n_switches} switches, last at "
               f"{1e3 * draft_tl.end_time:.3f} ms, residual {check.amplitude:.1e} levels; "
               f"{draft.optimality.replace('_', ' ')}")
    return SaccadeDesign(draft_tl.replace(meta=meta), True, message, draft.optimality,
                         draft.certificate, MappingProxyType(search))


def _searched(outcome: SearchOutcome) -> str:
    return "" if outcome.complete else " in the searched space (" + "; ".join(outcome.notes) + ")"


def _attained_note(request: SaccadeRequest, best: Candidate) -> list[str]:
    if best.structure.startswith("clusters") and request.min_interval_s == 0:
        return [f"this pattern's earliest solution would merge switches beyond the cap of "
                f"{request.max_units_per_instant} units (an infimum that is not attained): "
                f"the switches are kept {1e3 * MERGE_SPACING_S:g} ms apart"]
    return []


def _fewest(request: SaccadeRequest) -> Draft | SaccadeDesign:
    osc = request.oscillator
    limits = request.limits(horizon_periods=1.0)
    outcome = fewest_switches(osc, request.move, limits)
    if not outcome.complete and (limits.cap is not None or limits.min_interval > 0):
        # constraints only remove commands: a proven unconstrained optimum that meets
        # them is the constrained optimum too
        free = fewest_switches(osc, request.move, replace(limits, cap=None, min_interval=0.0,
                                                          merge_spacing=0.0))
        if free.complete and free.best is not None and not free.best.violations(limits):
            outcome = SearchOutcome(
                free.best, outcome.problems + free.problems, free.switch_counts, True,
                ("the unconstrained optimum meets the minimum interval and the cap",))
    search = request.search_summary(limits, outcome)
    window = 1e3 * float(osc.time(limits.horizon))
    if outcome.best is None:
        return SaccadeDesign.failed(
            f"no zero-vibration command with at most {limits.max_switches} switches ends "
            f"within {window:.1f} ms under the constraints{_searched(outcome)}; raise "
            "max_switches or horizon_s, or relax min_interval_s / max_units_per_instant", search)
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
        *_attained_note(request, best),
        f"roots located on a {limits.spacing:.4g}-rad grid (with root-pair detection) and "
        "refined by brentq",
    ]
    return Draft.of(request, best, optimality="proven" if proven else "best_found",
                    certificate="; ".join(parts) + ".", search=search)


def _fastest(request: SaccadeRequest) -> Draft | SaccadeDesign:
    osc = request.oscillator
    limits = request.limits(horizon_periods=1.0)
    extremal = bang_bang(osc, request.move, limits.lower, limits.upper, horizon=limits.horizon)
    problems = extremal.violations(limits) if extremal is not None else ()
    if extremal is not None and not problems:
        certificate = (
            "time-optimal over every command with levels in "
            f"[{request.bounds[0]}, {request.bounds[1]}] (integer or not) whose last switch "
            "nulls the oscillatory mode: a time-optimal command exists, Pontryagin's maximum "
            "principle (a necessary condition) makes it a bang-bang extremal (first/last arc "
            "<= pi/wd, switches pi/wd apart), every such extremal ending within the horizon "
            "was solved and the earliest kept; the optimum is unique (normal system), so no "
            "tie-break applies."
        )
        return Draft.of(request, extremal.candidate, optimality="proven",
                        certificate=certificate, search=request.search_summary(limits),
                        extra={"arcs_levels": [request.start_level + a for a in extremal.arcs]})
    if extremal is None:
        # no extremal ends within the horizon, so (existence + necessity) no command of
        # any kind does; constraints only remove commands.  Say when the optimum ends.
        later = bang_bang(osc, request.move, limits.lower, limits.upper,
                          horizon=max(2 * limits.horizon, 4 * math.pi))
        window = 1e3 * float(osc.time(limits.horizon))
        end = None if later is None else float(osc.time(later.candidate.end))
        when = ("" if end is None else
                f": the time-optimal command ends at {1e3 * end:.3f} ms (a bang-bang "
                f"extremal, Pontryagin; a proven lower bound), raise horizon_s to at least "
                f"{end:.6g} s")
        return SaccadeDesign.failed(
            f"no command with levels in [{request.bounds[0]}, {request.bounds[1]}] (integer or "
            f"not) nulls the vibration within the horizon of {window:.1f} ms{when}",
            request.search_summary(limits))
    outcome = earliest_switches(osc, request.move, limits)
    search = request.search_summary(limits, outcome)
    bound = ("the unconstrained time-optimal command "
             f"({1e3 * float(osc.time(extremal.candidate.end)):.3f} ms) is a lower bound but "
             f"{'; '.join(problems)}; ")
    if outcome.best is None:
        relax = [name for name, value in (("min_interval_s", request.min_interval_s),
                                          ("max_units_per_instant",
                                           request.max_units_per_instant),
                                          ("max_switches", request.max_switches)) if value]
        relax = relax or ["max_switches"]  # only the default toggle bound was binding
        return SaccadeDesign.failed(
            f"no zero-vibration command with at most {limits.max_switches} switches meets the "
            f"constraints within the horizon{_searched(outcome)}; {bound}relax "
            + " / ".join(relax) + " or raise horizon_s", search, bound)
    proven = outcome.complete
    certificate = (bound + ("earliest last switch" if proven else "best")
                   + " over integer patterns with at most "
                   f"{limits.max_switches} toggles and levels in [{request.bounds[0]}, "
                   f"{request.bounds[1]}], every event count/structure searched"
                   + (" (" + "; ".join(outcome.notes) + ")" if outcome.notes else "")
                   + "".join("; " + note for note in _attained_note(request, outcome.best))
                   + (f" (ties: fewer toggles; roots located on a {limits.spacing:.4g}-rad "
                      "grid with root-pair detection and refined by brentq)" if proven else ""))
    return Draft.of(request, outcome.best, optimality="proven" if proven else "best_found",
                    certificate=certificate, search=search)


def _nominal(request: SaccadeRequest) -> Draft | SaccadeDesign:
    """Continuous design of ``request`` ignoring ``tick_s`` and ``robust``."""
    return _fewest(request) if request.objective == "min_switches" else _fastest(request)


def _finish(request: SaccadeRequest, outcome: Draft | SaccadeDesign) -> SaccadeDesign:
    return outcome if isinstance(outcome, SaccadeDesign) else _verified(request, outcome)


def design_saccade(
    plant: Plant,
    start_level: int = 0,
    target_level: int = 4,
    *,
    objective: str = "min_switches",
    levels: str = "bounded",
    robust: str = "none",
    min_interval_s: float = 0.0,
    max_units_per_instant: int | None = None,
    tick_s: float | None = None,
    tolerance: float = 1e-6,
    horizon_s: float | None = None,
    max_switches: int | None = None,
    exposures: Sequence[Exposure] = (),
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
        or ``±units`` (both actuators, antagonist braking).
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
    request = SaccadeRequest.build(
        plant, start_level, target_level, objective=objective, levels=levels, robust=robust,
        min_interval_s=min_interval_s, max_units_per_instant=max_units_per_instant,
        tick_s=tick_s, tolerance=tolerance, horizon_s=horizon_s, max_switches=max_switches,
        exposures=exposures)
    if request.move == 0:
        return _verified(request, Draft(
            (), (), "proven", "the start and target coincide: no switch is needed",
            {"level_bounds": list(request.bounds)}))
    if request.tick_s is not None:
        from qcontrol.synth.saccade.grid import design_on_ticks

        if request.robust != "none":
            raise ValueError(f"robust={request.robust!r} cannot be combined with tick_s: the "
                             "tick grid design bounds the residual on the nominal model only")
        return _finish(request, design_on_ticks(request, _nominal(request), _nominal))
    if request.robust == "zvd":
        from qcontrol.synth.saccade.robust import design_zvd

        return _finish(request, design_zvd(request))
    return _finish(request, _nominal(request))


def saccade(
    plant: Plant,
    start_level: int = 0,
    target_level: int = 4,
    **options: Any,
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
    design = design_saccade(plant, start_level, target_level, **options)
    if not design.success:
        raise ValueError(f"saccade {start_level}->{target_level}: {design.message}")
    return design.timeline
