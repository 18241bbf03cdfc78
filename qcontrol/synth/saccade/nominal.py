"""The continuous (tick-free, non-robust) saccade strategies: fewest switches (MSDSVS,
the exhaustive pattern search of :mod:`.search`) and minimum time (the bang-bang extremal
of :mod:`.time_optimal`, then the pattern search)."""

from __future__ import annotations

import math
from dataclasses import replace

from qcontrol.synth.saccade.request import (
    MERGE_SPACING_S,
    Draft,
    SaccadeDesign,
    SaccadeRequest,
)
from qcontrol.synth.saccade.search import (
    Candidate,
    SearchOutcome,
    earliest_switches,
    fewest_switches,
)
from qcontrol.synth.saccade.time_optimal import bang_bang

__all__ = ["nominal"]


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


def nominal(request: SaccadeRequest) -> Draft | SaccadeDesign:
    """Continuous design of ``request`` ignoring ``tick_s`` and ``robust``.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.synth.saccade.nominal import nominal
    >>> from qcontrol.synth.saccade.request import SaccadeRequest
    >>> nominal(SaccadeRequest.build(qc.Plant.thesis(), 0, 4)).pattern
    (2, 1, 1)
    """
    return _fewest(request) if request.objective == "min_switches" else _fastest(request)
