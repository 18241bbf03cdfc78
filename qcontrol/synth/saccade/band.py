"""Band-robust saccades under a switch budget: the earliest last switch whose residual
vibration stays below a limit over a sampled natural-frequency band.

The ZVD-like design (:mod:`.robust`) makes the residual *flat* at the nominal ``ωn``
(zero value and derivative); it costs either time (``1, 1, 2, −1, 1``: 71.5 ms for 0 → 4)
or toggles (68 for the bang-bang variant).  Asking only for a *bounded* residual over the
band — ``|R(ω)|/|p1 − p0| ≤ limit`` for ``ω`` in ``[(1 − e) ωn, (1 + e) ωn]`` — leaves
room for faster commands.  For every candidate pattern within the budget:

* decision variables: the instants ``t₂ … tₙ`` (``t₁ = 0``);
* objective: ``min tₙ`` (the last switch);
* constraints: at ``band_samples`` frequencies ``ωⱼ`` of the band (damping ratio kept,
  as :func:`~.sensitivity.max_residual` perturbs the plant), the residual amplitude of the
  oscillatory mode ``|cⱼ Σ Aᵢ e^{sⱼ (tₙ − tᵢ)}|`` (eqs 62–63 with damping) is at most
  ``limit · |p1 − p0|`` (squared, smooth), tightened by :data:`LIMIT_MARGIN`;
  ``tᵢ₊₁ − tᵢ ≥ min_interval_s``.

Each pattern is solved by IPOPT from six fixed starts (instants spaced by 0.25, 0.5, …,
1.5 half damped periods), so the result is deterministic; two instants that meet merge
(``[1, 1, 2, −1, 1]`` can end as ``[2, 2, −1, 1]``).  Every optimum is checked
with the refined :func:`~.sensitivity.max_residual` (201 samples plus a bounded
maximisation) and kept only if it meets the limit.

Candidate patterns (not exhaustive, so the result is *best found*): the bang-bang patterns
alternating between the level bounds with 3, 5, … events, the MSDSVS fewest-switch and
time-optimal patterns, and the ZVD-like robust pattern, each kept if its toggles fit the
budget.  CasADi is imported lazily (:mod:`qcontrol.synth.nlp`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from qcontrol.plant import Plant, require_plant
from qcontrol.synth.nlp import SolverError, modal_state_expression, solve_nlp
from qcontrol.synth.options import takes_options
from qcontrol.synth.saccade.design import design_saccade
from qcontrol.synth.saccade.options import BandRobustOptions
from qcontrol.synth.saccade.patterns import level_bounds
from qcontrol.synth.saccade.robust import bang_bang_patterns
from qcontrol.synth.saccade.sensitivity import max_residual
from qcontrol.timeline import Exposure, Timeline

__all__ = ["LIMIT_MARGIN", "BandCandidate", "BandRobustDesign", "candidate_patterns",
           "design_band_robust"]

#: relative tightening of the limit in the optimisation (between the sampled frequencies)
LIMIT_MARGIN = 2e-3
_START_SCALES = (0.25, 0.5, 0.75, 1.0, 1.25, 1.5)


@dataclass(frozen=True)
class BandCandidate:
    """One pattern's optimum: its command, last switch, toggles and worst residual (a
    fraction of the move, refined), or ``timeline=None`` with the reason.

    Examples
    --------
    >>> import math
    >>> from qcontrol.synth.saccade.band import BandCandidate
    >>> BandCandidate((2, 1, 1), None, math.inf, 4, math.inf, "infeasible").feasible
    False
    """

    pattern: tuple[int, ...]
    timeline: Timeline | None
    last_switch: float
    switches: int
    worst_residual: float
    status: str

    @property
    def feasible(self) -> bool:
        return self.timeline is not None


@dataclass(frozen=True)
class BandRobustDesign:
    """Outcome of :func:`design_band_robust`: the fastest feasible candidate and all
    candidates tried (the time / switches / robustness trade-off).

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.synth.saccade.band import BandCandidate, BandRobustDesign
    >>> tl = qc.saccade(qc.Plant.thesis(), 0, 4)
    >>> d = BandRobustDesign(tl, 0.0976, (BandCandidate((2, 1, 1), tl, tl.end_time, 4, 0.0976,
    ...                                                 "Solve_Succeeded"),), qc.Plant.thesis())
    >>> d.candidates[0].feasible, d.timeline.n_switches
    (True, 4)
    """

    timeline: Timeline
    worst_residual: float
    candidates: tuple[BandCandidate, ...]
    plant: Plant


def candidate_patterns(move: int, lower: int, upper: int, max_switches: int,
                       max_events: int, extra: Sequence[tuple[int, ...]] = ()
                       ) -> list[tuple[int, ...]]:
    """Bang-bang patterns between ``lower`` and ``upper`` (levels relative to the start)
    with 3, 5, … ``max_events`` events, then ``extra``, each once, within the budget.

    Examples
    --------
    >>> from qcontrol.synth.saccade.band import candidate_patterns
    >>> candidate_patterns(4, 0, 4, 20, 7, extra=[(2, 1, 1)])
    [(4, -4, 4), (4, -4, 4, -4, 4), (2, 1, 1)]
    """
    found: list[tuple[int, ...]] = []
    for events in range(3, max_events + 1, 2):
        found += bang_bang_patterns(move, lower, upper, events)
    found += [tuple(int(a) for a in p) for p in extra]
    out: list[tuple[int, ...]] = []
    for pattern in found:
        if pattern not in out and sum(map(abs, pattern)) <= max_switches:
            out.append(pattern)
    return out


def _solve_pattern(model: Plant, start_level: int, pattern: tuple[int, ...],
                   options: BandRobustOptions, bounds: tuple[int, int]) -> BandCandidate:
    import casadi as ca

    n = len(pattern)
    move = float(sum(pattern))
    toggles = sum(map(abs, pattern))
    t = ca.SX.sym("t", n)
    limit = (options.limit_pct / 100.0 * abs(move) * (1.0 - LIMIT_MARGIN)) ** 2
    rows = []
    for error in np.linspace(-options.frequency_error, options.frequency_error,
                             options.band_samples):
        perturbed = model.replace(natural_frequency_hz=model.natural_frequency_hz * (1 + error),
                                  large_stroke_frequency_hz=None)
        _, mode = perturbed.oscillatory_mode()
        re, im = modal_state_expression(mode.pole, pattern, t, t[n - 1])  # eqs 62-63
        rows.append(abs(mode.coefficient) ** 2 * (re**2 + im**2))
    constraints = ca.vertcat(*rows, t[1:] - t[:-1])
    k = options.band_samples
    lbg = np.concatenate([np.full(k, -np.inf), np.full(n - 1, options.min_interval_s)])
    ubg = np.concatenate([np.full(k, limit), np.full(n - 1, np.inf)])
    lbx = np.zeros(n)
    ubx = np.concatenate([[0.0], np.full(n - 1, 10.0 * model.period)])
    half = math.pi / model.damped_frequency
    best: BandCandidate | None = None
    status = "no start converged"
    for scale in _START_SCALES:
        x0 = np.arange(n) * half * scale
        try:
            solution = solve_nlp(f"band-robust saccade pattern {list(pattern)}", t, t[n - 1],
                                 constraints, x0=x0, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
        except SolverError as error:
            status = str(error).split("status ")[-1].split(" after")[0]
            continue
        times = np.maximum.accumulate(np.clip(solution.x, 0.0, None))
        try:
            timeline = Timeline.from_steps(times, pattern, initial_level=start_level,
                                           min_level=bounds[0], max_level=bounds[1])
        except ValueError as error:  # a merge that cancels a level change
            status = str(error)
            continue
        if timeline.n_switches > options.max_switches:
            continue
        if options.min_interval_s > 0 and np.any(np.diff(timeline.times)
                                                 < options.min_interval_s - 1e-12):
            continue
        worst = max_residual(model, timeline, band=options.frequency_error)
        if worst > options.limit_pct / 100.0:
            status = f"checked worst residual {100 * worst:.3f} % above the limit"
            continue
        found = BandCandidate(pattern, timeline, timeline.end_time, timeline.n_switches,
                              worst, solution.status)
        if best is None or (round(found.last_switch, 12), found.switches) < (
                round(best.last_switch, 12), best.switches):
            best = found
    if best is None:
        return BandCandidate(pattern, None, math.inf, toggles, math.inf, status)
    return best


@takes_options(BandRobustOptions)
def design_band_robust(
    plant: Plant,
    start_level: int,
    target_level: int,
    *,
    exposures: Sequence[Exposure] = (),
    options: BandRobustOptions,
) -> BandRobustDesign:
    """Fastest saccade (earliest last switch) whose residual stays within ``limit_pct`` of
    the move over ``±frequency_error`` of ``ωn``, with at most ``max_switches`` toggles.

    The model is ``plant.for_move(p0, p1)`` (its oscillatory mode; a third-order lag is
    not part of the residual, as in :mod:`.robust`).

    Raises
    ------
    ValueError
        When no candidate pattern meets the limit within the budget (the message lists the
        patterns tried and why each failed).

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.synth.saccade.band import design_band_robust
    >>> d = design_band_robust(qc.Plant.thesis(), 0, 4, max_switches=4, limit_pct=10,
    ...                        band_samples=11)
    >>> d.timeline.deltas.tolist(), round(d.timeline.end_time * 1e3, 2), d.worst_residual <= 0.1
    ([2, 1, 1], 43.23, True)
    """
    plant = require_plant(plant)
    model = plant.for_move(start_level, target_level)  # §3.2.2, as qc.saccade's design model
    move = target_level - start_level
    if move == 0:
        raise ValueError("band-robust saccade: start_level == target_level, nothing to move")
    lower, upper = level_bounds(plant, start_level, target_level, options.levels)
    extra = []
    for objective, robust in (("min_switches", "none"), ("min_time", "none"),
                              ("min_switches", "zvd")):
        seed = design_saccade(plant, start_level, target_level, objective=objective,
                              levels=options.levels, robust=robust,
                              min_interval_s=options.min_interval_s)
        if seed.success:
            extra.append(tuple(int(a) for a in seed.timeline.deltas))
    patterns = candidate_patterns(move, lower - start_level, upper - start_level,
                                  options.max_switches, options.max_events, extra)
    candidates = tuple(_solve_pattern(model, start_level, p, options, (lower, upper))
                       for p in patterns)
    feasible = [c for c in candidates if c.feasible]
    if not feasible:
        tried = "; ".join(f"{list(c.pattern)}: {c.status}" for c in candidates) or "none"
        raise ValueError(
            f"band-robust saccade {start_level}->{target_level}: no candidate pattern within "
            f"max_switches={options.max_switches} keeps the residual <= {options.limit_pct:g} % "
            f"over +-{100 * options.frequency_error:g} % of the natural frequency (tried: "
            f"{tried}); raise max_switches or limit_pct")
    best = min(feasible, key=lambda c: (round(c.last_switch, 12), c.switches))
    meta = {
        "method": "band_robust",
        "objective": "earliest last switch",
        "levels": options.levels,
        "pattern": [int(a) for a in best.timeline.deltas],
        "switches": best.switches,
        "last_switch_ms": 1e3 * best.last_switch,
        "worst_residual_pct": 100 * best.worst_residual,
        "limit_pct": options.limit_pct,
        "frequency_error": options.frequency_error,
        "max_switches": options.max_switches,
        "design_plant": model.describe(),
        "optimality": "best_found",
        "certificate": (f"{len(candidates)} candidate patterns, each from "
                        f"{len(_START_SCALES)} IPOPT starts (local optima); worst residual "
                        "checked by max_residual"),
        "candidates": [{"pattern": list(c.pattern), "switches": c.switches,
                        "last_switch_ms": 1e3 * c.last_switch if c.feasible else None,
                        "worst_residual_pct": 100 * c.worst_residual if c.feasible else None,
                        "status": c.status} for c in candidates],
        "solver": "casadi/ipopt",
    }
    timeline = best.timeline.replace(meta=meta, exposures=tuple(exposures), plant=model)
    return BandRobustDesign(timeline, best.worst_residual, candidates, model)
