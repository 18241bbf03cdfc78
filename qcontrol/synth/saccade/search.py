"""Exhaustive pattern search: fewest switches (MSDSVS) or earliest last switch.

Patterns are enumerated in order of the objective (:func:`.patterns.amplitude_patterns`),
every pattern is combined with each timing structure that can hold its earliest
solution (:func:`.patterns.structures`), and the resulting closure problems are solved
as one vectorised batch (:mod:`.timing`) with a branch-and-bound on the last switch
angle: grid cells are refined in increasing order of a lower estimate of ``T`` and the
scan stops when no remaining cell can beat the best root found.

With a cap on the units switched at one instant and no minimum interval, a pattern's
earliest solution may merge switches into one that breaks the cap: that infimum is not
attained.  The near-merge faces (:func:`.patterns.structures`, switches a small spacing
apart) give commands just above it, and the search is then reported as incomplete.

Two-event patterns are checked exactly: ``A₁ + A₂ e^{(κ+j)T} = 0`` needs ``T = mπ`` and
``|A₁/A₂| = e^{κmπ}``, which integers never meet for ``κ > 0`` unless by coincidence
(checked to 1e-12).  One event never cancels.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from qcontrol.synth.saccade.patterns import Structure, amplitude_patterns, breaks_cap, structures
from qcontrol.synth.saccade.timing import ClosureBatch, Oscillator, closure_cells, refine

__all__ = ["Candidate", "SearchLimits", "SearchOutcome", "earliest_switches", "fewest_switches"]

_SEPARATION = 1e-6  # rad: with no minimum interval, events closer than this count as merged
_MAX_PROBLEMS = 60_000  # closure problems per search before the most-event patterns are dropped


@dataclass(frozen=True)
class Candidate:
    """One zero-vibration command in the angle domain: pattern, event angles, structure.

    Examples
    --------
    >>> from qcontrol.synth.saccade.search import Candidate
    >>> c = Candidate((1, -1, 1), (0.0, 1.4, 2.1), "free")
    >>> c.switches, c.events, c.end
    (3, 3, 2.1)
    """

    pattern: tuple[int, ...]
    angles: tuple[float, ...]
    structure: str

    @property
    def switches(self) -> int:
        """Unit toggles ``Σ |Aᵢ|``."""
        return int(sum(abs(a) for a in self.pattern))

    @property
    def events(self) -> int:
        """Number of switch instants."""
        return len(self.pattern)

    @property
    def end(self) -> float:
        """Angle of the last switch (rad)."""
        return self.angles[-1]

    def violations(self, limits: SearchLimits) -> tuple[str, ...]:
        """The minimum-interval, cap and toggle-count limits this candidate breaks.

        Examples
        --------
        >>> from qcontrol.synth.saccade.search import Candidate, SearchLimits
        >>> c = Candidate((2, -1, 1), (0.0, 0.7, 2.1), "free")
        >>> c.violations(SearchLimits(0, 2, None, 0.5, 6.3, 8))        # intervals 0.7, 1.4 rad
        ()
        >>> c.violations(SearchLimits(0, 2, 1, 1.0, 6.3, 8))
        ('an interval of 0.7 rad is below the minimum 1 rad', '2 units switch at once (cap 1)')
        >>> c.violations(SearchLimits(0, 2, None, 0.0, 6.3, 2))
        ('4 unit toggles exceed max_switches=2',)
        """
        out = []
        gaps = [b - a for a, b in zip(self.angles, self.angles[1:], strict=False)]
        if limits.min_interval > 0 and gaps and min(gaps) < limits.min_interval:
            out.append(f"an interval of {min(gaps):.4g} rad is below the minimum "
                       f"{limits.min_interval:.4g} rad")
        largest = max(abs(a) for a in self.pattern)
        if limits.cap is not None and largest > limits.cap:
            out.append(f"{largest} units switch at once (cap {limits.cap})")
        if self.switches > limits.max_switches:
            out.append(f"{self.switches} unit toggles exceed max_switches={limits.max_switches}")
        return tuple(out)


@dataclass(frozen=True)
class SearchLimits:
    """The search space: level range, caps, interval, time window, pattern bounds.

    Attributes
    ----------
    lower, upper : int
        Running level bounds *relative to the start level*.
    cap : int or None
        Most units switched at one instant.
    min_interval : float
        Smallest angle between consecutive switches (rad); 0 for none.
    horizon : float
        Latest admissible last switch (rad).
    max_switches : int
        Largest ``Σ |Aᵢ|`` examined.
    max_events : int or None
        Most switch instants per pattern (``None``: as many as a stationary solution
        within ``horizon`` can have).
    spacing : float
        Root-scan grid spacing (rad).
    merge_spacing : float
        With a cap and no minimum interval: how far apart (rad) switches whose merge would
        break the cap are kept on the near-merge faces; 0 for none.
    """

    lower: int
    upper: int
    cap: int | None
    min_interval: float
    horizon: float
    max_switches: int
    max_events: int | None = None
    spacing: float = 2 * math.pi / 1024
    merge_spacing: float = 0.0

    @property
    def separation(self) -> float:
        return max(self.min_interval, _SEPARATION)

    @property
    def face_spacing(self) -> float:
        """Spacing of the boundary faces: the minimum interval, else the near-merge spacing."""
        if self.min_interval > 0:
            return self.min_interval
        return self.merge_spacing if self.cap is not None else 0.0

    def event_limit(self, switches: int) -> int:
        """Most events worth enumerating for ``switches`` toggles.

        An interior stationary point of ``n`` events spans ``(n − 3)π`` at least, so
        beyond ``2 + ⌈horizon/π⌉`` events only boundary faces remain, which are patterns
        with fewer events (merged switches) unless a face spacing is active; the 4-event
        faces are then always included, and under a cap the fewest events that can carry
        ``switches`` toggles (``⌈switches/cap⌉``).

        Examples
        --------
        >>> import math
        >>> from qcontrol.synth.saccade.search import SearchLimits
        >>> one_period = SearchLimits(0, 4, None, 0.0, 2 * math.pi, 10)
        >>> one_period.event_limit(3), one_period.event_limit(10)     # 2 + ⌈2π/π⌉ = 4 at most
        (3, 4)
        >>> SearchLimits(0, 4, 2, 0.0, 2 * math.pi, 10).event_limit(10)   # a cap of 2 needs 5 events
        5
        """
        stationary = 2 + int(math.ceil(self.horizon / math.pi - 1e-12))
        if self.face_spacing > 0:
            stationary = max(stationary, 4)
        if self.cap is not None:
            stationary = max(stationary, -(-switches // self.cap))
        limit = min(switches, stationary)
        return limit if self.max_events is None else min(limit, self.max_events)

    def complete_for(self, switches: int) -> bool:
        """Whether every pattern with ``switches`` toggles is covered by the structures.

        Without a minimum interval or a cap, yes: the earliest solution of a larger pattern
        is a stationary point (enumerated) or a merge of switches (a smaller pattern).  A
        minimum interval adds faces that are complete only for 4 events, so then only
        while no pattern can have 5 or more events.  With a cap alone, only if no merge can
        break it: a merge that leaves 3 or more events joins at most ``switches − 2``
        units, so ``cap ≥ switches − 2`` is needed — otherwise a pattern's earliest
        solution may be an infimum that is not attained.

        Examples
        --------
        >>> import math
        >>> from qcontrol.synth.saccade.search import SearchLimits
        >>> SearchLimits(0, 4, None, 0.0, 2 * math.pi, 10).complete_for(10)
        True
        >>> interval = SearchLimits(0, 4, None, 0.08, 2 * math.pi, 10)
        >>> interval.complete_for(4), interval.complete_for(5)
        (True, False)
        """
        capped = self.max_events is not None and self.max_events < min(
            switches, 2 + int(math.ceil(self.horizon / math.pi - 1e-12)))
        if self.min_interval > 0:
            return not capped and switches < 5
        return not capped and (self.cap is None or self.cap >= switches - 2)

    def incomplete_note(self) -> str:
        """What :meth:`complete_for` leaves out, in words.

        Examples
        --------
        >>> import math
        >>> from qcontrol.synth.saccade.search import SearchLimits
        >>> SearchLimits(0, 4, None, 0.0, 2 * math.pi, 10, max_events=3).incomplete_note()
        'patterns with more than 3 events were not searched'
        >>> SearchLimits(0, 4, None, 0.0, 2 * math.pi, 10).incomplete_note()
        'nothing: every pattern and structure within the horizon was searched'
        """
        if self.max_events is not None:
            return f"patterns with more than {self.max_events} events were not searched"
        if self.min_interval > 0:
            return ("with a minimum interval, patterns of 5 or more events were searched only "
                    "at interior stationary points and on faces with every interval active")
        if self.cap is None:
            return "nothing: every pattern and structure within the horizon was searched"
        return (f"with a cap of {self.cap} units and no minimum interval, a merge of "
                "switches can break the cap: such earliest solutions are infima that are not "
                f"attained, approached on near-merge faces with the switches "
                f"{self.merge_spacing:.4g} rad of damped phase apart")


@dataclass(frozen=True)
class SearchOutcome:
    """Result of a search: best candidate (or ``None``) and what was examined.

    ``complete`` is True when every pattern of the search space was examined with a
    complete set of timing structures (so the optimum is proven up to the root scan's
    grid); ``notes`` say what was skipped otherwise.

    Examples
    --------
    >>> import math, qcontrol as qc
    >>> from qcontrol.synth.saccade.search import SearchLimits, fewest_switches
    >>> from qcontrol.synth.saccade.timing import Oscillator
    >>> out = fewest_switches(Oscillator.of(qc.Plant.thesis()), 4,
    ...                       SearchLimits(0, 4, None, 0.0, 2 * math.pi, 10))
    >>> out.best.pattern, out.switch_counts, out.complete, out.notes
    ((2, 1, 1), (4,), True, ())
    """

    best: Candidate | None
    problems: int
    switch_counts: tuple[int, ...]
    complete: bool
    notes: tuple[str, ...] = field(default=())


def _two_event(osc: Oscillator, pattern: tuple[int, ...], limits: SearchLimits) -> Candidate | None:
    a1, a2 = pattern
    m = 1
    while m * math.pi <= limits.horizon:
        if m * math.pi >= limits.separation:
            target = -a1 / a2 * (-1) ** m  # e^{κmπ} must equal it exactly
            decay = osc.kappa * m * math.pi  # beyond e^700 no unit-count ratio matches
            if decay < 700 and abs(math.exp(decay) - target) <= 1e-12 * abs(target):
                return Candidate(pattern, (0.0, m * math.pi), "two-event")
        m += 1
    return None


@dataclass
class ProblemSet:
    """Closure problems of many (pattern, structure) pairs, built up before one batch solve."""

    entries: list[tuple[tuple[int, ...], Structure]]
    alpha: list[complex]
    beta: list[complex]
    gamma: list[complex]
    theta_min: list[float]
    gap: list[float]
    offset: list[float]

    @classmethod
    def empty(cls) -> ProblemSet:
        return cls([], [], [], [], [], [], [])

    def add(self, osc: Oscillator, pattern: tuple[int, ...], structure: Structure,
            separation: float) -> None:
        bounds = structure.limits(separation)
        if bounds is None:
            return
        alpha, beta, gamma = structure.coefficients(pattern, osc.phasor)
        if abs(beta) < 1e-12 or abs(gamma) < 1e-12:
            return
        self.entries.append((pattern, structure))
        self.alpha.append(alpha)
        self.beta.append(beta)
        self.gamma.append(gamma)
        self.theta_min.append(bounds[0])
        self.gap.append(bounds[1])
        self.offset.append(structure.last_offset)

    def truncate(self, size: int) -> None:
        """Drop every problem added after the first ``size``."""
        for name in ("entries", "alpha", "beta", "gamma", "theta_min", "gap", "offset"):
            del getattr(self, name)[size:]

    def batch(self, horizon: float) -> ClosureBatch:
        offset = np.asarray(self.offset, dtype=float)
        gap = np.asarray(self.gap, dtype=float)
        t_max = horizon - offset
        return ClosureBatch(
            alpha=np.asarray(self.alpha, dtype=complex),
            beta=np.asarray(self.beta, dtype=complex),
            gamma=np.asarray(self.gamma, dtype=complex),
            theta_min=np.asarray(self.theta_min, dtype=float),
            theta_max=t_max - gap,
            gap=gap,
            t_max=t_max,
        )


def _earliest(osc: Oscillator, problems: ProblemSet, limits: SearchLimits,
              rank) -> Candidate | None:
    """Best candidate of a batch under ``rank(candidate, index)`` (earliest end first)."""
    if not problems.entries:
        return None
    batch = problems.batch(limits.horizon)
    offset = np.asarray(problems.offset)
    cells = closure_cells(osc.kappa, batch, spacing=limits.spacing)
    cells.sort(key=lambda c: (c.lower + offset[c.index], c.index, c.left))
    best: Candidate | None = None
    best_rank = None
    for cell in cells:
        if best is not None and cell.lower + offset[cell.index] > best.end + 1e-12:
            break
        for root in refine(osc.kappa, batch, cell):
            pattern, structure = problems.entries[root.index]
            candidate = Candidate(pattern, structure.angles(root.theta, root.t), structure.name)
            key = rank(candidate, root.index)
            if best_rank is None or key < best_rank:
                best, best_rank = candidate, key
    return best


def fewest_switches(osc: Oscillator, move: int, limits: SearchLimits) -> SearchOutcome:
    """MSDSVS: the fewest unit toggles, ties broken by the earliest last switch.

    Switch counts ``|move|, |move| + 2, …`` (``Σ|A|`` has the parity of the move) are
    examined in turn; the first count with a zero-vibration pattern wins, and among its
    patterns the earliest last switch (then fewer events, then the enumeration order).

    Examples
    --------
    >>> import math, qcontrol as qc
    >>> from qcontrol.synth.saccade.search import SearchLimits, fewest_switches
    >>> from qcontrol.synth.saccade.timing import Oscillator
    >>> osc = Oscillator.of(qc.Plant.thesis())
    >>> out = fewest_switches(osc, 4, SearchLimits(0, 4, None, 0.0, 2 * math.pi, 10))
    >>> out.best.pattern, round(float(osc.time(out.best.end)) * 1e3, 2), out.complete
    ((2, 1, 1), 43.36, True)
    """
    if move == 0:
        raise ValueError("move=0: the start and target levels are equal; nothing to design")
    counts: list[int] = []
    total = 0
    complete = True
    notes: list[str] = []
    for switches in range(abs(move), limits.max_switches + 1, 2):  # eq 64: fewest toggles first
        counts.append(switches)
        if not limits.complete_for(switches):
            complete = False
            if limits.incomplete_note() not in notes:
                notes.append(limits.incomplete_note())
        problems, found, skipped = _collect(osc, move, limits, (switches,),
                                            limits.event_limit(switches))
        if skipped is not None:
            complete = False
            notes.append(f"{switches}-toggle patterns with {skipped} or more events skipped "
                         f"(budget of {_MAX_PROBLEMS} closure problems)")
        total += len(problems.entries)
        best = _earliest(osc, problems, limits, lambda c, i: (c.end, c.events, i))
        found += [best] if best is not None else []
        if found:
            winner = min(found, key=lambda c: (c.end, c.events))
            return SearchOutcome(winner, total, tuple(counts), complete, tuple(notes))
    return SearchOutcome(None, total, tuple(counts), complete, tuple(notes))


def _collect(osc: Oscillator, move: int, limits: SearchLimits, counts: tuple[int, ...],
             top: int) -> tuple[ProblemSet, list[Candidate], int | None]:
    """Problems of every pattern with up to ``top`` events, fewest events first.

    If the budget of closure problems would be exceeded, the event count being collected
    is dropped with every larger one and returned as the third value (else ``None``), so
    the outcome is deterministic and bounded.
    """
    problems = ProblemSet.empty()
    found: list[Candidate] = []
    for events in range(2, top + 1):
        mark = len(problems.entries)
        for switches in counts:
            if events > limits.event_limit(switches):
                continue
            shapes = structures(events, limits.horizon, limits.face_spacing)
            for pattern in amplitude_patterns(move, switches, events, limits.lower,
                                              limits.upper, limits.cap):
                if events == 2:
                    candidate = _two_event(osc, pattern, limits)
                    found += [candidate] if candidate is not None else []
                    continue
                for structure in shapes:
                    if (structure.clusters is not None and limits.min_interval == 0
                            and not breaks_cap(pattern, structure.clusters, limits.cap)):
                        continue  # near-merge face of an allowed merge: a smaller pattern
                    problems.add(osc, pattern, structure, limits.separation)
                if len(problems.entries) > _MAX_PROBLEMS:
                    problems.truncate(mark)
                    return problems, found, events
    return problems, found, None


def earliest_switches(osc: Oscillator, move: int, limits: SearchLimits) -> SearchOutcome:
    """Earliest last switch over all patterns with ``Σ|A| ≤ max_switches``; ties: fewer toggles.

    Used for ``min_time`` when the bang-bang optimum (:mod:`.time_optimal`) violates a
    minimum interval or a cap.  If the batch would exceed a fixed budget of closure
    problems, the patterns with the most events are dropped and the outcome says so.

    Examples
    --------
    >>> import math, qcontrol as qc
    >>> from qcontrol.synth.saccade.search import SearchLimits, earliest_switches
    >>> from qcontrol.synth.saccade.timing import Oscillator
    >>> osc = Oscillator.of(qc.Plant.thesis())
    >>> out = earliest_switches(osc, 1, SearchLimits(0, 1, None, 0.0, 2 * math.pi, 3))
    >>> out.best.pattern
    (1, -1, 1)
    """
    if move == 0:
        raise ValueError("move=0: the start and target levels are equal; nothing to design")
    counts = tuple(range(abs(move), limits.max_switches + 1, 2))
    top = max((limits.event_limit(s) for s in counts), default=0)
    notes: list[str] = []
    complete = True
    problems, found, skipped = _collect(osc, move, limits, counts, top)
    if skipped is not None:
        notes.append(f"patterns with {skipped} or more events skipped (budget of "
                     f"{_MAX_PROBLEMS} closure problems)")
        complete = False
    if not all(limits.complete_for(s) for s in counts):
        complete = False
        notes.append(limits.incomplete_note())
    best = _earliest(osc, problems, limits, lambda c, i: (c.end, c.switches, c.events, i))
    found += [best] if best is not None else []
    winner = min(found, key=lambda c: (c.end, c.switches, c.events)) if found else None
    return SearchOutcome(winner, len(problems.entries), counts, complete, tuple(notes))
