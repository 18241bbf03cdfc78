"""The bottom of the saccade package: what was asked (:class:`SaccadeRequest`), what a
design path found (:class:`Draft`) and the result (:class:`SaccadeDesign`).

The design plant is ``plant.for_move(p0, p1)`` (the amplitude-dependent frequency rule of
§3.2.2), widened to the pair's range (:func:`~.patterns.pair_range`, from the plant's declared
range) for ``levels="pair"``; it is stored in the Timeline
(``plant=``) together with metadata saying which objective was met, over which search
space, and whether the optimum is proven or only the best found.  Every design path
(pattern search, bang-bang, robust, tick grid) returns a :class:`Draft`; :func:`verified`
checks it on the design model with :func:`qcontrol.residual` before it becomes a Timeline.
Strategies (:mod:`.nominal`, :mod:`.grid`, :mod:`.robust`) sit above this module and
:mod:`.design` dispatches between them; nothing here imports a strategy.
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
from qcontrol.synth.saccade.options import SaccadeOptions
from qcontrol.synth.saccade.patterns import level_bounds
from qcontrol.synth.saccade.search import Candidate, SearchLimits, SearchOutcome
from qcontrol.synth.saccade.timing import Oscillator
from qcontrol.timeline import Exposure, Timeline
from qcontrol.validate import integer

#: half damped periods a horizon may span (4 s of the thesis plant for a 0->16 move; 4.5 s of
#: the 0->4 one is searched in ~1.3 s, 10 s in over 40 s)
MAX_HORIZON_HALF_PERIODS = 140

__all__ = ["MERGE_SPACING_S", "Draft", "SaccadeDesign",
           "SaccadeRequest", "finish", "verified"]

MERGE_SPACING_S = 1e-4  # s: near-merge spacing under a cap when no minimum interval is set


def _empty() -> Mapping[str, Any]:
    return MappingProxyType({})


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
    >>> from qcontrol.synth.saccade.request import SaccadeRequest
    >>> r = SaccadeRequest.build(qc.Plant.thesis(), 0, 4, min_interval_s=0.9e-3)
    >>> r.move, r.bounds, r.plant.natural_frequency_hz, r.min_interval_s
    (4, (0, 4), 14.4, 0.0009)
    """

    plant: Plant
    start_level: int
    target_level: int
    options: SaccadeOptions
    exposures: tuple[Exposure, ...]
    bounds: tuple[int, int]

    @classmethod
    def build(cls, plant: Plant, start_level: int, target_level: int,
              options: SaccadeOptions | None = None, *, exposures: Sequence[Exposure] = (),
              **changes: Any) -> SaccadeRequest:
        """Pick the design plant for the move; ``changes`` update ``options`` (validated by
        :class:`SaccadeOptions`, the one place saccade options are checked).

        Examples
        --------
        >>> import qcontrol as qc
        >>> from qcontrol.synth.saccade.request import SaccadeRequest
        >>> r = SaccadeRequest.build(qc.Plant.thesis(), 0, 16, levels="pair")
        >>> r.bounds, r.plant.natural_frequency_hz, r.plant.min_level   # §3.2.2 rule, both actuators
        ((-16, 16), 16.1, -16)
        >>> SaccadeRequest.build(qc.Plant.thesis(), 0, 4, objective="fast")
        Traceback (most recent call last):
        ...
        ValueError: SaccadeOptions.objective: 'fast' is not allowed; choose one of 'min_switches', 'min_time'
        """
        if not isinstance(plant, Plant):
            raise TypeError(f"plant={plant!r} must be a qcontrol.Plant")
        start_level = integer("start_level", start_level)
        target_level = integer("target_level", target_level)
        options = options if options is not None else SaccadeOptions()
        if not isinstance(options, SaccadeOptions):
            raise TypeError(f"options={options!r} must be SaccadeOptions")
        options = options.replace(**changes) if changes else options
        bounds = level_bounds(plant, start_level, target_level, options.levels)
        design = plant.for_move(start_level, target_level)
        if options.levels == "pair":
            design = design.replace(min_level=bounds[0], max_level=bounds[1])
        request = cls(design, start_level, target_level, options, tuple(exposures), bounds)
        if options.horizon_s is not None:  # the search enumerates the horizon's half periods
            halves = float(request.oscillator.angle(options.horizon_s)) / math.pi
            if halves > MAX_HORIZON_HALF_PERIODS:
                most = options.horizon_s * MAX_HORIZON_HALF_PERIODS / halves
                raise ValueError(f"horizon_s={options.horizon_s:g} s spans {halves:.0f} half periods "
                                 f"of the {design.natural_frequency_hz:g} Hz design plant, over the "
                                 f"limit of {MAX_HORIZON_HALF_PERIODS}; lower it to <= {most:.3g} s")
        top = options.max_switches
        if top is not None and top < abs(request.move):
            raise ValueError(f"max_switches={top} is below the {abs(request.move)} toggles the move "
                             f"{start_level} -> {target_level} needs at least")
        return request

    def __getattr__(self, name: str) -> Any:
        """The options read through the request (``request.objective``, ``request.tick_s``)."""
        options = self.__dict__.get("options")
        if options is not None and name in options:
            return options[name]
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    def with_options(self, **changes: Any) -> SaccadeRequest:
        """The same request with some options changed (e.g. ``robust="none"``).

        Examples
        --------
        >>> import qcontrol as qc
        >>> from qcontrol.synth.saccade.request import SaccadeRequest
        >>> r = SaccadeRequest.build(qc.Plant.thesis(), 0, 4, robust="zvd", horizon_s=0.2)
        >>> same = r.with_options(robust="none")
        >>> same.robust, same.horizon_s
        ('none', 0.2)
        """
        return replace(self, options=self.options.replace(**changes))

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
        >>> from qcontrol.synth.saccade.request import SaccadeRequest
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
        >>> from qcontrol.synth.saccade.request import SaccadeRequest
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
    >>> from qcontrol.synth.saccade.request import Draft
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
        >>> from qcontrol.synth.saccade.request import Draft, SaccadeRequest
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
        >>> from qcontrol.synth.saccade.request import SaccadeDesign
        >>> d = SaccadeDesign.failed("nothing found", {"max_switches": 4})
        >>> d.success, d.timeline, d.optimality
        (False, None, 'none')
        """
        return cls(None, False, message, "none", certificate, MappingProxyType(dict(search)))


def verified(request: SaccadeRequest, draft: Draft, method: str = "msdsvs") -> SaccadeDesign:
    """The Timeline of ``draft`` with metadata, checked on the design model.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.synth.saccade.request import Draft, SaccadeRequest, verified
    >>> request = SaccadeRequest.build(qc.Plant.thesis(), 0, 2)
    >>> bad = verified(request, Draft((0.0,), (2,), "proven", "a step", {}))
    >>> bad.success, bad.message.split(" levels")[0].split()[-1] != "0"
    (False, True)
    """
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


def finish(request: SaccadeRequest, outcome: Draft | SaccadeDesign) -> SaccadeDesign:
    """``outcome`` as a design: a failure as it is, a draft :func:`verified`.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.synth.saccade.nominal import nominal
    >>> from qcontrol.synth.saccade.request import SaccadeRequest, finish
    >>> request = SaccadeRequest.build(qc.Plant.thesis(), 0, 4)
    >>> finish(request, nominal(request)).timeline.deltas.tolist()
    [2, 1, 1]
    """
    return outcome if isinstance(outcome, SaccadeDesign) else verified(request, outcome)
