"""Time-optimal saccades: bang-bang between the level bounds, from Pontryagin's principle.

Nulling the oscillatory mode at the last switch ``T`` is a linear terminal condition on
the command: ``∫₀^T e^{(σ+jωd)t} du(t) = 0``.  It is the same as steering the
second-order oscillator with that mode (poles ``−σ ± jωd``) to rest at the target level,
with input ``u(t) ∈ [lo, hi]``.  (For a third-order plant only this oscillatory pair is
part of the terminal condition; the lag mode is left free and reported.)

* *Existence*: the input set is compact and convex and the dynamics linear, so if the
  target can be reached at all, a time-optimal control exists (Filippov's theorem).
* *Necessity*: Pontryagin's maximum principle says a time-optimal control is an
  extremal: ``u = hi`` where the switching function ``η(t) = e^{σt} cos(ωd t + φ)`` is
  positive and ``u = lo`` where it is negative (the system is normal, so ``η`` vanishes
  only at isolated instants).  The zeros of ``η`` are exactly ``π/ωd`` apart, so an
  extremal is ``lo|hi`` on ``[0, θ₂)``, alternating at ``θ₂, θ₂ + π, …, θ₂ + (k−2)π``,
  then the target level at ``T``, with ``θ₂ ≤ π`` and ``T − θ_last ≤ π``.

The principle is not used as a sufficient condition (for a point target whose holding
input lies on the bound — the bounded mode — sufficiency is not guaranteed in general).
Instead :func:`bang_bang` solves *every* extremal that ends within the horizon and keeps
the earliest: by existence and necessity that is the optimum.  For a normal linear
system the time-optimal control is unique, so ties cannot occur.  Since ``lo`` and ``hi``
are integers the optimal control is an integer command: the optimum over all measurable
inputs in ``[lo, hi]`` is also the optimum over integer patterns, with no restriction on
the number of events.  A minimum interval or a cap on units per instant are extra
constraints; if the extremal violates them it is only a lower bound and
:func:`.search.earliest_switches` takes over.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from qcontrol.synth.saccade.patterns import Structure
from qcontrol.synth.saccade.search import Candidate, ProblemSet, SearchLimits
from qcontrol.synth.saccade.timing import Oscillator, closure_cells, refine

__all__ = ["BangBang", "bang_bang"]


@dataclass(frozen=True)
class BangBang:
    """A Pontryagin extremal: the time-optimal command for the level range.

    Attributes
    ----------
    candidate : Candidate
        Pattern and switch angles.
    arcs : tuple of int
        Relative levels held between the switches (each ``lo`` or ``hi``).
    """

    candidate: Candidate
    arcs: tuple[int, ...]

    def violations(self, limits: SearchLimits) -> tuple[str, ...]:
        """Constraints of ``limits`` (minimum interval, cap) the extremal breaks.

        Examples
        --------
        >>> import math, qcontrol as qc
        >>> from qcontrol.synth.saccade.search import SearchLimits
        >>> from qcontrol.synth.saccade.time_optimal import bang_bang
        >>> from qcontrol.synth.saccade.timing import Oscillator
        >>> bb = bang_bang(Oscillator.of(qc.Plant.thesis()), 4, 0, 16, horizon=2 * math.pi)
        >>> bb.violations(SearchLimits(0, 16, None, 0.0, 2 * math.pi, 40))
        ()
        >>> bb.violations(SearchLimits(0, 16, 4, 0.0, 2 * math.pi, 40))   # all 16 units at once
        ('16 units switch at once (cap 4)',)
        """
        return self.candidate.violations(limits)


def _arcs(first: int, other: int, count: int) -> tuple[int, ...]:
    return tuple(first if i % 2 == 0 else other for i in range(count))


def bang_bang(osc: Oscillator, move: int, lower: int, upper: int, *,
              horizon: float, spacing: float = 2 * math.pi / 1024) -> BangBang | None:
    """The time-optimal command moving ``0 → move`` with levels in ``[lower, upper]``.

    Levels are relative to the start.  Extremals with ``k = 2, 3, …`` arcs are solved as
    closure problems (``k − 1`` switches between the bounds spaced by π, eq 62–63 closing
    at the final switch ``T``) and kept if they satisfy the switching-function conditions
    (first and last arc at most π).  Returns ``None`` if no extremal ends within
    ``horizon`` (rad).

    Examples
    --------
    >>> import math, qcontrol as qc
    >>> from qcontrol.synth.saccade.time_optimal import bang_bang
    >>> from qcontrol.synth.saccade.timing import Oscillator
    >>> osc = Oscillator.of(qc.Plant.thesis())
    >>> bb = bang_bang(osc, 4, 0, 16, horizon=2 * math.pi)
    >>> bb.candidate.pattern, bb.arcs, round(float(osc.time(bb.candidate.end)) * 1e3, 2)
    ((16, -16, 4), (16, 0), 17.36)
    """
    if move == 0:
        raise ValueError("move=0: the start and target levels are equal; nothing to design")
    if not lower <= min(0, move) <= max(0, move) <= upper:
        raise ValueError(f"the move 0 -> {move} does not lie within [{lower}, {upper}]")
    problems = ProblemSet.empty()
    arcs_of: list[tuple[int, ...]] = []
    top = 2 + int(math.floor(horizon / math.pi))
    for k in range(2, top + 1):
        for first, other in ((upper, lower), (lower, upper)):
            arcs = _arcs(first, other, k)
            levels = (0,) + arcs + (move,)
            pattern = tuple(b - a for a, b in zip(levels, levels[1:], strict=False))
            if 0 in pattern:
                continue
            structure = Structure(
                f"bang-bang {k} arcs",
                (0,) + (1,) * (k - 1) + (2,),
                (0.0,) + tuple(i * math.pi for i in range(k - 1)) + (0.0,),
            )
            before = len(problems.entries)
            problems.add(osc, pattern, structure, 1e-9)
            if len(problems.entries) > before:
                arcs_of.append(arcs)
    if not problems.entries:
        return None
    batch = problems.batch(horizon)
    best: BangBang | None = None
    for cell in closure_cells(osc.kappa, batch, spacing=spacing):
        if best is not None and cell.lower > best.candidate.end + 1e-12:
            break
        for root in refine(osc.kappa, batch, cell):
            pattern, structure = problems.entries[root.index]
            angles = structure.angles(root.theta, root.t)
            if angles[1] > math.pi + 1e-9 or angles[-1] - angles[-2] > math.pi + 1e-9:
                continue  # the switching function would vanish inside an arc: not extremal
            candidate = Candidate(pattern, angles, structure.name)
            if best is None or candidate.end < best.candidate.end:
                best = BangBang(candidate, arcs_of[root.index])
    return best
