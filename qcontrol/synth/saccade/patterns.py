"""Integer amplitude patterns of a move and the timing structures each one can take.

A saccade from ``p0`` to ``p1`` is ``Σ Aᵢ 1(t − tᵢ)`` with nonzero integers ``Aᵢ``,
``Σ Aᵢ = p1 − p0`` and ``Σ |Aᵢ|`` unit toggles (eq 64 counts them).  The running level
``p0 + Σ_{k≤i} A_k`` must stay within the mode's bounds: *bounded* ``[min(p0,p1),
max(p0,p1)]`` (eq 47), *actuator* (the plant's level range) or *pair* (``±16``, both
actuators of the antagonistic pair).

Timing structures
-----------------
For a pattern of ``n`` events the unknowns are ``θ₂ … θₙ`` (``θ₁ = 0``) and the
zero-vibration condition gives two real equations, so ``n = 3`` has isolated solutions
and ``n ≥ 4`` a continuum.  On a continuum the earliest last switch is a stationary point
or lies on the boundary.  Stationarity of ``θₙ`` under ``Re R = Im R = 0`` (Fritz John,
derivative ``Aᵢ (κ+j) e^{(κ+j)θᵢ}``) forces ``cos(θᵢ + φ) = 0`` for every free interior
switch: *interior switches are spaced by whole multiples of π*.  The boundary is where
switches merge (a pattern with fewer events, enumerated separately) or where a minimum
interval ``δ`` is active.  A merge that would switch more units at once than a cap allows
is not a command at all: the earliest solution is then an infimum that is not attained,
approached by keeping the switches a small spacing ``δ`` apart — the same faces as an
active minimum interval.  A :class:`Structure` places every event at ``0``, at ``θ`` or at
``T`` plus a fixed offset, which turns each case into one closure problem (:mod:`.timing`).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from qcontrol.plant import Plant

__all__ = ["LEVEL_MODES", "Structure", "amplitude_patterns", "breaks_cap", "level_bounds",
           "pair_range", "structures"]

LEVEL_MODES = ("bounded", "actuator", "pair")
_FIXED, _THETA, _T = 0, 1, 2


def pair_range(plant: Plant) -> tuple[int, int]:
    """The level range of the antagonistic pair, from the plant's declared range.

    A plant that declares negative levels (``min_level < 0``, e.g. ``Plant.thesis(pair=True)``)
    declares the pair itself: ``[min_level, max_level]``.  A one-actuator plant
    (``0..max_level``) gets the antagonist mirrored (the linear model is symmetric,
    docs/models.md): ``[−max_level, max_level]``, so a plant limited to ``max_level = 12``
    is never driven past 12 on either side.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.synth.saccade.patterns import pair_range
    >>> pair_range(qc.Plant.thesis()), pair_range(qc.Plant.thesis().replace(max_level=12))
    ((-16, 16), (-12, 12))
    >>> pair_range(qc.Plant.thesis(pair=True).replace(min_level=-8))
    (-8, 16)
    """
    if plant.min_level < 0:
        return (int(plant.min_level), int(plant.max_level))
    return (-int(plant.max_level), int(plant.max_level))


def level_bounds(plant: Plant, start_level: int, target_level: int, levels: str) -> tuple[int, int]:
    """Absolute level range a move may use: ``(lowest, highest)``.

    ``bounded``: ``[min(p0, p1), max(p0, p1)]`` (eq 47); ``actuator``: the plant's
    ``[min_level, max_level]``; ``pair``: both actuators of the antagonistic pair
    (:func:`pair_range`, from the plant's declared range).
    Raises ``ValueError`` if the start or target is outside the range.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.synth.saccade.patterns import level_bounds
    >>> p = qc.Plant.thesis()
    >>> level_bounds(p, 0, 4, "bounded"), level_bounds(p, 0, 4, "actuator"), level_bounds(p, 0, 4, "pair")
    ((0, 4), (0, 16), (-16, 16))
    """
    if levels not in LEVEL_MODES:
        raise ValueError(f"{levels=} must be one of {', '.join(LEVEL_MODES)}")
    for name, value in (("start_level", start_level), ("target_level", target_level)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
            raise ValueError(f"{name}={value!r} must be an integer level")
    outer = pair_range(plant) if levels == "pair" else (plant.min_level, plant.max_level)
    for name, value in (("start_level", start_level), ("target_level", target_level)):
        if not outer[0] <= value <= outer[1]:
            where = "the antagonistic pair's" if levels == "pair" else "the plant's"
            raise ValueError(
                f"{name}={int(value)} is outside {where} level range [{outer[0]}, {outer[1]}]"
            )
    if levels == "bounded":
        return (int(min(start_level, target_level)), int(max(start_level, target_level)))
    return (int(outer[0]), int(outer[1]))


def amplitude_patterns(
    move: int,
    switches: int,
    events: int,
    lower: int,
    upper: int,
    cap: int | None = None,
) -> Iterator[tuple[int, ...]]:
    """All patterns ``(A₁, …, Aₙ)`` of nonzero integers for one move, in a fixed order.

    Conditions: ``Σ Aᵢ = move``, ``Σ |Aᵢ| = switches``, ``n = events``, every partial sum
    within ``[lower, upper]`` (levels *relative to the start*), ``|Aᵢ| ≤ cap``.
    The order is lexicographic in ``A`` (deterministic).

    Examples
    --------
    >>> from qcontrol.synth.saccade.patterns import amplitude_patterns
    >>> list(amplitude_patterns(1, 3, 3, 0, 1))           # bounded 0 -> 1, three toggles
    [(1, -1, 1)]
    >>> list(amplitude_patterns(4, 4, 3, 0, 4))[:3]
    [(1, 1, 2), (1, 2, 1), (2, 1, 1)]
    """
    if events < 1 or switches < events or (switches - move) % 2 or abs(move) > switches:
        return
    limit = switches if cap is None else min(cap, switches)

    def extend(prefix: tuple[int, ...], level: int, used: int) -> Iterator[tuple[int, ...]]:
        left = events - len(prefix)
        if left == 1:
            last = move - level
            if last != 0 and abs(last) <= limit and used + abs(last) == switches:
                yield prefix + (last,)
            return
        budget = switches - used - (left - 1)  # each later event toggles >= 1 unit
        for a in range(-min(limit, budget), min(limit, budget) + 1):
            if a == 0 or not lower <= level + a <= upper:  # eq 47 (or the actuator range)
                continue
            rest = switches - used - abs(a)
            if abs(move - level - a) > rest:  # the remaining toggles cannot reach the target
                continue
            yield from extend(prefix + (a,), level + a, used + abs(a))

    yield from extend((), 0, 0)


@dataclass(frozen=True)
class Structure:
    """Where each event of a pattern sits: at ``0``, at ``θ`` or at ``T``, plus an offset.

    ``bases[i]`` is 0 (fixed at the origin), 1 (moves with the free angle ``θ``) or 2
    (moves with ``T``); ``offsets[i]`` is added (rad).  ``name`` says which stationarity
    or boundary case it is; ``clusters`` gives the sizes of the groups of consecutive
    events held ``δ`` apart on a boundary face (``None`` for interior structures).

    Examples
    --------
    >>> from qcontrol.synth.saccade.patterns import Structure
    >>> s = Structure("free", (0, 1, 2), (0.0, 0.0, 0.0))
    >>> s.angles(0.5, 3.0)
    (0.0, 0.5, 3.0)
    """

    name: str
    bases: tuple[int, ...]
    offsets: tuple[float, ...]
    clusters: tuple[int, ...] | None = None

    def angles(self, theta: float, t: float) -> tuple[float, ...]:
        """Event angles for the free angles ``θ`` and ``T``.

        Examples
        --------
        >>> import math
        >>> from qcontrol.synth.saccade.patterns import Structure
        >>> s = Structure("interior", (0, 1, 1, 2), (0.0, 0.0, math.pi, 0.0))  # switches 2, 3 π apart
        >>> [round(a, 4) for a in s.angles(0.5, 5.0)]
        [0.0, 0.5, 3.6416, 5.0]
        """
        origin = (0.0, theta, t)
        return tuple(origin[b] + o for b, o in zip(self.bases, self.offsets, strict=True))

    @property
    def last_offset(self) -> float:
        """Offset of the last event from ``T``."""
        return self.offsets[-1]

    def coefficients(self, pattern: tuple[int, ...], phasor) -> tuple[complex, complex, complex]:
        """``(α, β, γ)`` of the closure problem for ``pattern`` (``phasor(x) = e^{(κ+j)x}``).

        Examples
        --------
        >>> import math, qcontrol as qc
        >>> from qcontrol.synth.saccade.patterns import Structure
        >>> from qcontrol.synth.saccade.timing import Oscillator
        >>> osc = Oscillator.of(qc.Plant.thesis())
        >>> s = Structure("interior", (0, 1, 1, 2), (0.0, 0.0, math.pi, 0.0))
        >>> alpha, beta, gamma = s.coefficients((1, -1, 1, 1), osc.phasor)
        >>> alpha, round(beta.real, 4), gamma   # β = −1 + e^{(κ+j)π} = −1 − e^{κπ}
        ((1+0j), -2.8367, (1+0j))
        """
        sums = [0j, 0j, 0j]
        for a, b, o in zip(pattern, self.bases, self.offsets, strict=True):
            sums[b] += a * complex(phasor(o))
        return sums[0], sums[1], sums[2]

    def limits(self, separation: float) -> tuple[float, float] | None:
        """``(θ_min, gap)`` making consecutive events at least ``separation`` apart.

        ``None`` if two events on the same base are closer than that (invalid structure).

        Examples
        --------
        >>> import math
        >>> from qcontrol.synth.saccade.patterns import Structure
        >>> Structure("free", (0, 1, 2), (0.0, 0.0, 0.0)).limits(0.1)
        (0.1, 0.1)
        >>> theta_min, gap = Structure("interior", (0, 1, 1, 2), (0.0, 0.0, math.pi, 0.0)).limits(0.1)
        >>> theta_min, round(gap, 4)   # T must follow the switch at θ + π
        (0.1, 3.2416)
        >>> Structure("cluster", (0, 1, 1, 2), (0.0, 0.0, 0.05, 0.0)).limits(0.1) is None  # 0.05 < 0.1
        True
        """
        theta_min, gap = separation, separation
        pairs = zip(zip(self.bases, self.offsets, strict=True),
                    zip(self.bases[1:], self.offsets[1:], strict=True), strict=False)
        for (b0, o0), (b1, o1) in pairs:
            if b0 == b1:
                if o1 - o0 < separation - 1e-12:
                    return None
            elif (b0, b1) == (_FIXED, _THETA):
                theta_min = max(theta_min, separation + o0 - o1)
            elif (b0, b1) == (_THETA, _T):
                gap = max(gap, separation + o0 - o1)
            else:  # (0, 2): no event on θ — not a closure structure
                return None
        return theta_min, gap


def breaks_cap(pattern: tuple[int, ...], clusters: tuple[int, ...], cap: int) -> bool:
    """Whether merging every multi-event cluster of ``pattern`` would exceed ``cap`` units.

    A near-merge face is needed (with no minimum interval) only where the merge itself is
    not allowed; an allowed merge is a pattern with fewer events, enumerated anyway.

    Examples
    --------
    >>> from qcontrol.synth.saccade.patterns import breaks_cap
    >>> breaks_cap((1, 1, -1, 1), (2, 1, 1), 1), breaks_cap((1, 1, -1, 1), (1, 2, 1), 1)
    (True, False)
    """
    start = 0
    for size in clusters:
        if size > 1 and abs(sum(pattern[start:start + size])) <= cap:
            return False
        start += size
    return True


def structures(events: int, horizon: float, face_spacing: float) -> tuple[Structure, ...]:
    """Timing structures that contain the earliest solution of an ``events``-event pattern.

    * 3 events: ``(0, θ, T)`` — isolated solutions.
    * ≥ 4 events, interior stationary points: ``(0, θ, θ + m₃π, …, θ + m_{n−1}π, T)`` with
      ``0 < m₃ < … < m_{n−1}`` and ``θ + m_{n−1}π < horizon``.
    * ≥ 4 events with a face spacing ``δ > 0`` (an active minimum interval, or the
      near-merge spacing under a cap): the events split into three clusters of consecutive
      events at ``0``, ``θ`` and ``T``, ``δ`` apart inside a cluster — for 4 events the
      three faces ``(0, δ, θ, T)``, ``(0, θ, θ + δ, T)``, ``(0, θ, T, T + δ)``.

    With ``δ = 0`` this list is complete for every pattern (merged switches are other
    patterns).  With ``δ > 0`` it is complete up to 4 events (faces with two active
    intervals are over-determined and generically empty); from 5 events on, faces mixing
    active intervals with free stationary switches are not built.

    Examples
    --------
    >>> import math
    >>> from qcontrol.synth.saccade.patterns import structures
    >>> [s.name for s in structures(4, 2 * math.pi, 0.0)]
    ['interior m=(1,)']
    >>> [s.name for s in structures(4, 2 * math.pi, 0.08)]
    ['interior m=(1,)', 'clusters (1, 1, 2)', 'clusters (1, 2, 1)', 'clusters (2, 1, 1)']
    >>> structures(4, 2 * math.pi, 0.08)[2].angles(1.0, 3.0)
    (0.0, 1.0, 1.08, 3.0)
    """
    if events < 3:
        return ()
    if events == 3:
        return (Structure("free", (_FIXED, _THETA, _T), (0.0, 0.0, 0.0)),)
    found = []
    top = int(math.floor(horizon / math.pi))
    for ms in itertools.combinations(range(1, top + 1), events - 3):
        if ms[-1] * math.pi >= horizon:
            continue
        found.append(Structure(
            f"interior m={ms}",
            (_FIXED,) + (_THETA,) * (events - 2) + (_T,),
            (0.0, 0.0) + tuple(m * math.pi for m in ms) + (0.0,),
        ))
    if face_spacing > 0:
        d = face_spacing
        for cut in itertools.combinations(range(1, events), 2):  # compositions into 3 parts
            sizes = (cut[0], cut[1] - cut[0], events - cut[1])
            bases = sum(((b,) * n for b, n in zip((_FIXED, _THETA, _T), sizes, strict=True)), ())
            offsets = sum((tuple(i * d for i in range(n)) for n in sizes), ())
            found.append(Structure(f"clusters {sizes}", bases, offsets, sizes))
    return tuple(found)
