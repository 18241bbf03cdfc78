"""Vibration-suppression tail after the exposure window (§6.3.4, eqs 62–71).

Model: the oscillatory mode ``s = −ζωn + jωd`` of the plant (the same pole pair for a
second-order plant and for the second-order part of a third-order one, so the tail
cancels the oscillation of both; a third-order plant's non-oscillatory lag mode decays
with ``τ`` and is not a vibration).

Residual vibration vanishes when the real and imaginary parts of the decayed sum of all
switches vanish (eqs 62–63).  With the modal state ``w(t) = Σ Aᵢ e^{s(t − tᵢ)}`` of the
oscillatory mode that is ``w(t_N) = 0``.  The tail uses the fewest switches that also
land on ``Θ_k+1`` (eq 64, parity rule):

* tracking ends on ``Θ_k+1`` (past the midpoint, ``ΣAᵢ = 1``): two switches ``−1, +1``
  (eq 70) — a dip that stays within ``[Θ_k, Θ_k+1]`` (eq 47);
* tracking ends on ``Θ_k`` (``ΣAᵢ = 0``): the next periodic ON instant of eq 45 after the
  window is included (``+1``), then the same two switches ``−1, +1``.

That is the thesis's rule and the default: the command settles on ``Θ_k+1`` (the target
level) whatever the profile does after the window — also when the profile itself ends on
``Θ_k`` (a half triangle, half sine or ``|sin|``).  ``settle=0`` mirrors the rule to land on
``Θ_k`` instead (``settle_level="nearest"`` of :func:`qcontrol.pursuit` for such
profiles): ending on ``Θ_k`` the pair is ``+1, −1`` (a bump, 2 switches), ending on
``Θ_k+1`` the next eq 45 instant steps down first (``−1``, 3 switches).  The mirrored pair
for a residual ``w`` is the ``−1, +1`` pair for ``−w`` (the modal state is linear in the
steps), so the same solver serves both.

For two switches at ``t₁ < t₂`` after a residual ``R(t) = w e^{s(t − t₀)}`` the condition
``(R(t₁) − 1) e^{s(t₂ − t₁)} + 1 = 0`` splits into a modulus equation, solved in closed
form for ``d = t₂ − t₁ = ln|R(t₁) − 1| / (ζωn)``, and a phase equation in ``t₁`` alone,
``Im[(R(t₁) − 1) e^{s d(t₁)}] = 0`` with negative real part, which is bracketed on a grid
and solved by :func:`scipy.optimize.brentq` (guaranteed convergence).

Why a grid and not a search started from the undamped phases of eqs 65–68: the damped
phase condition has a root on *every* branch (one per damped period), the thesis wants
the one whose last switch comes first, and the drivers' limit (``min_on_time``) may rule
out the earliest branches; a bracket grown from the undamped ``t_vs1`` finds *a* root
near it, not provably the earliest admissible one, and eqs 65–68 are undefined for a
residual above 2 levels.  So every sign change on a grid of ``T_d/128`` (finer for small
``ζ``) over the horizon is bracketed and solved, and the earliest admissible pair is
kept.  The undamped instants are stored (:attr:`Tail.undamped`) as the reference the
refined solution is checked against: it tends to them as ``ζ → 0`` and lies slightly
after them at ``ζ = 0.19``, as §6.3.4 says (``tests/test_pursuit_tail.py``).
"""

from __future__ import annotations

import cmath
import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from qcontrol.plant import Plant
from qcontrol.simulate import modal_states

__all__ = ["Tail", "TailError", "undamped_tail_phases", "vibration_tail"]

_XTOL = 1e-14
_QUIET = 1e-9  # levels: a residual this small needs no pair of switches


class TailError(ValueError):
    """No two-switch vibration-suppression tail exists within the search horizon."""


@dataclass(frozen=True)
class Tail:
    """Switches appended after the tracking command (normalised: +1 toward ``Θ_k+1``).

    Attributes
    ----------
    times, deltas : tuple
        The tail's switch instants (s) and normalised steps (eqs 70–71).
    on_added : bool
        True in the parity case: tracking ends on the other side than the one the tail
        lands on, so the next eq 45 instant is included (an ON step onto ``Θ_k+1`` by
        default, eq 64; a step down onto ``Θ_k`` for ``settle=0``).
    residual_amplitude, residual_phase : float
        ``B_track`` and ``Φ_track`` (levels, rad) before the two-switch pair, at ``t0``
        (for ``settle=0`` the phase is that of the negated residual, which the mirrored
        pair cancels).
    t0 : float
        Time origin of the phases (start of the pair's search).
    undamped : tuple of float
        Eqs 65–68 reference instants ``(t_vs1, t_vs2)`` (undamped model); empty if the
        residual needs no pair or ``B_track > 2`` (eq 67 undefined).

    Examples
    --------
    >>> import numpy as np, qcontrol as qc
    >>> from qcontrol.synth.pursuit.tail import vibration_tail
    >>> tail = vibration_tail(qc.Plant.thesis(), np.array([0.0]), np.array([1]), earliest=0.0)
    >>> tail.deltas, tail.n_switches, tail.residual_amplitude, [round(t * 1e3, 2) for t in tail.times]
    ((-1, 1), 2, 1.0, [15.72, 23.76])
    """

    times: tuple[float, ...]
    deltas: tuple[int, ...]
    on_added: bool
    residual_amplitude: float
    residual_phase: float
    t0: float
    undamped: tuple[float, ...]

    @property
    def n_switches(self) -> int:
        return len(self.deltas)


def undamped_tail_phases(amplitude: float, phase: float, natural_frequency: float
                         ) -> tuple[float, float]:
    """Eqs 65–68: instants (after ``t0``) of the ``−1, +1`` pair for an undamped plant.

    ``amplitude`` and ``phase`` are ``B_track`` and ``Φ_track``: the residual written as
    ``B e^{jΦ}`` in the thesis's complex plane (Fig 83), where a switch at ``tᵢ`` is the
    vector ``Aᵢ e^{jωn tᵢ}``.

    Examples
    --------
    >>> import cmath, math
    >>> from qcontrol.synth.pursuit.tail import undamped_tail_phases
    >>> w = 10.0
    >>> t1, t2 = undamped_tail_phases(0.5, 1.0, w)
    >>> # the pair cancels the residual vector: 0.5 e^{j1} - e^{jw t1} + e^{jw t2} = 0
    >>> abs(0.5 * cmath.exp(1j) - cmath.exp(1j * w * t1) + cmath.exp(1j * w * t2)) < 1e-12
    True
    """
    if not 0 <= amplitude <= 2:
        raise ValueError(f"{amplitude=} must be in [0, 2]: two unit switches cancel at most 2 levels")
    alpha = 2.0 * math.asin(amplitude / 2.0)  # eq 67: acos(1 − B²/2), exact for small B too
    phi1 = (phase + math.pi / 2.0 - alpha / 2.0) % (2.0 * math.pi)  # eq 65
    phi2 = phi1 + alpha  # eq 66
    return phi1 / natural_frequency, phi2 / natural_frequency  # eq 68


def _pair(plant: Plant, w0: complex, t0: float, pole: complex, horizon: float, *,
          min_gap: float = 0.0, min_t1: float = -math.inf) -> tuple[float, float]:
    """Earliest ``(t₁, t₂)`` with ``(R(t₁) − 1) e^{s(t₂−t₁)} + 1 = 0``, ``R(t) = w0 e^{s(t−t0)}``.

    Solutions with ``t₂ − t₁ < min_gap`` or ``t₁ < min_t1`` are skipped (a later branch of
    the phase condition is taken instead).
    """
    sigma = -pole.real

    def state(t1: float) -> complex:
        return w0 * cmath.exp(pole * (t1 - t0)) - 1.0  # after the −1 switch at t₁

    def gap(t1: float) -> float:
        return math.log(abs(state(t1))) / sigma  # modulus condition: |R−1| e^{−σd} = 1

    def phase_miss(t1: float) -> complex:
        return state(t1) * cmath.exp(pole * gap(t1))  # must equal −1 (eqs 62–63)

    # the phase condition turns faster as ζ -> 0 (d = ln|R−1|/σ): refine the grid with it
    step = plant.period / 128 / max(1.0, 0.1 / plant.damping_ratio)
    grid = np.linspace(t0, t0 + horizon, int(math.ceil(horizon / step)) + 1)
    best: tuple[float, float] | None = None
    feasible = [abs(state(t)) >= 1.0 for t in grid.tolist()]
    values = [phase_miss(t).imag if ok else math.nan for t, ok in zip(grid.tolist(), feasible,
                                                                      strict=True)]
    for i in range(grid.size - 1):
        a, b = values[i], values[i + 1]
        if not (feasible[i] and feasible[i + 1]) or (a < 0) == (b < 0):
            continue
        t1 = brentq(lambda t: phase_miss(t).imag, grid[i], grid[i + 1], xtol=_XTOL)
        if phase_miss(t1).real >= 0:  # the +1 solution of the modulus/phase pair, not −1
            continue
        candidate = (t1, t1 + gap(t1))
        if candidate[1] - candidate[0] < min_gap - 1e-12 or t1 < min_t1 - 1e-12:
            continue  # the drivers cannot switch that fast: take a later branch
        if best is None or candidate[1] < best[1]:
            best = candidate
    if best is None:
        raise TailError(
            f"no two-switch vibration-suppression tail found within {horizon * 1e3:.1f} ms "
            f"after t={t0 * 1e3:.3f} ms (residual {abs(w0):.4f} level)"
        )
    return best


def _double_pair(plant: Plant, w0: complex, t0: float, pole: complex, horizon: float,
                 gap: float, *, hold: float = 0.0, earliest: float = -math.inf
                 ) -> tuple[float, float, float, float]:
    """Two ``−1, +1`` pairs whose dips last at least ``gap`` (stays on ``Θ_k`` that one
    unit serves, see :func:`~qcontrol.synth.pursuit.tracking.constrained_sides`),
    cancelling a residual too small for one such pair.

    With damping the pair of eqs 62–63 obeys ``|R − 1| e^{−ζωn d} = 1``, so it is at
    most ``ln(1 + |R|)/(ζωn)`` long: a small residual needs a short dip.  The first pair
    (length a few multiples of ``gap``, start scanned over one damped period on a fixed
    grid, not before ``earliest``) enlarges the residual; the second is then the
    earliest pair at least ``gap`` long that starts ``hold`` after the first ends (the
    stay on ``Θ_k+1`` between them, when that side is constrained too).  The
    combination whose last switch comes first wins.
    """
    best: tuple[float, float, float, float] | None = None
    start = max(t0, earliest)
    for first in (1.0, 1.5, 2.0, 3.0, 4.0, 6.0):
        dip = first * gap
        for t1 in np.arange(start, start + plant.period, plant.period / 64).tolist():
            r = (w0 * cmath.exp(pole * (t1 - t0)) - 1.0) * cmath.exp(pole * dip) + 1.0
            try:
                t3, t4 = _pair(plant, r, t1 + dip, pole, horizon, min_gap=gap,
                               min_t1=t1 + dip + hold)
            except TailError:
                continue
            if best is None or t4 < best[3]:
                best = (t1, t1 + dip, t3, t4)
    if best is None:
        raise TailError(
            f"no vibration-suppression tail with dips of at least {gap * 1e3:.3f} ms found "
            f"within {horizon * 1e3:.1f} ms after t={t0 * 1e3:.3f} ms"
        )
    return best


def vibration_tail(
    plant: Plant,
    times: np.ndarray,
    deltas: np.ndarray,
    *,
    earliest: float,
    next_on: float | None = None,
    horizon_periods: float = 3.0,
    min_on_time: float = 0.0,
    sides: tuple[int, ...] = (1,),
    settle: int = 1,
) -> Tail:
    """The minimum-switch tail (eq 64) that cancels the vibration of ``times, deltas``.

    Parameters
    ----------
    plant : Plant
        Model whose oscillatory mode is cancelled.
    times, deltas : ndarray
        Tracking switches; ``deltas`` normalised (+1 toward ``Θ_k+1``), summing to 0 or 1.
    earliest : float
        No tail switch before this instant (the end of the exposure window).
    next_on : float, optional
        The next periodic instant of eq 45 (needed when the deltas do not already sum
        to ``settle``).
    horizon_periods : float
        Search horizon for the pair, in damped periods.
    min_on_time : float
        Shortest stay (s) on each normalised side in ``sides`` (0 = ``Θ_k``,
        1 = ``Θ_k+1``: the levels one unit serves alone, see
        :func:`~qcontrol.synth.pursuit.tracking.constrained_sides`).  A constrained
        side 1 makes the pair wait until the stay before it is long enough; a
        constrained side 0 (the dip inside the pair) replaces a pair too short by a
        later branch, or — since a damped pair is at most ``ln(1 + |R|)/(ζωn)`` long —
        by two pairs of long-enough dips (4 switches, see :func:`_double_pair`).
        0: the earliest pair, as in the thesis.
    sides : tuple of int
        The constrained sides (default ``(1,)``, the ON side of ``0 → 1``).
    settle : {1, 0}
        The side the tail lands on: 1 = ``Θ_k+1``, the thesis's parity rule (eq 64,
        default); 0 = ``Θ_k``, the rule mirrored (a ``+1, −1`` pair).

    Examples
    --------
    >>> import numpy as np, qcontrol as qc
    >>> from qcontrol.synth.pursuit.tail import vibration_tail
    >>> p = qc.Plant.thesis()
    >>> tail = vibration_tail(p, np.array([0.0]), np.array([1]), earliest=0.0)
    >>> tail.deltas, tail.on_added
    ((-1, 1), False)
    >>> full = qc.Timeline.from_steps([0.0, *tail.times], [1, *tail.deltas])
    >>> qc.residual(p, full).amplitude < 1e-9
    True
    >>> back = vibration_tail(p, np.array([0.0]), np.array([1]), earliest=0.0, next_on=0.01,
    ...                       settle=0)  # land on Θ_k: step down at 10 ms, then +1, -1
    >>> back.deltas, back.on_added
    ((-1, 1, -1), True)
    """
    times = np.asarray(times, dtype=float)
    deltas = np.asarray(deltas)
    total = int(np.sum(deltas))
    if total not in (0, 1):
        raise ValueError(f"the tracking steps sum to {total}; the tail needs 0 or 1 (eq 64)")
    if settle not in (0, 1):
        raise ValueError(f"{settle=} must be 1 (land on Θ_k+1, eq 64) or 0 (on Θ_k)")
    mirror = 1 if settle == 1 else -1  # the pair: -1, +1 onto Θ_k+1; +1, -1 onto Θ_k
    k, mode = plant.oscillatory_mode()
    pole = mode.pole
    last = float(times[-1]) if times.size else earliest
    t0 = max(earliest, last)
    w = complex(modal_states(plant, times, deltas)[-1, k]) if times.size else 0j
    w = w * cmath.exp(pole * (t0 - last))
    tail_times: list[float] = []
    tail_deltas: list[int] = []
    on_added = total != settle
    if on_added:  # parity: include the next instant of eq 45 to reach ΣA = settle (eq 64)
        if next_on is None:
            raise ValueError(f"the tracking ends on side {total}, the tail lands on {settle}: "
                             "it needs next_on (eq 45 instant)")
        if next_on < t0:
            raise ValueError(f"{next_on=} must not precede the window end / last switch {t0}")
        w = w * cmath.exp(pole * (next_on - t0)) + (settle - total)
        t0 = float(next_on)
        tail_times.append(t0)
        tail_deltas.append(settle - total)
    w = mirror * w  # the mirrored pair cancels w as the -1, +1 pair cancels -w
    amplitude, phase = abs(w), -cmath.phase(w)  # thesis phase: vectors A e^{+jωt} (Fig 83)
    undamped: tuple[float, ...] = ()
    if amplitude > _QUIET:
        if amplitude <= 2.0:
            u1, u2 = undamped_tail_phases(amplitude, phase, plant.natural_frequency)
            undamped = (t0 + u1, t0 + u2)
        # the stay before the pair is on side `settle`, the one inside the pair on the other
        stay_start = t0 if on_added else last
        horizon = horizon_periods * plant.period
        dip = min_on_time if 1 - settle in sides else 0.0
        hold = min_on_time if settle in sides else 0.0
        earliest_pair = stay_start + hold if hold else -math.inf
        try:
            pair: tuple[float, ...] = _pair(plant, w, t0, pole, horizon, min_gap=dip,
                                            min_t1=earliest_pair)
        except TailError:
            if not dip:
                raise
            pair = _double_pair(plant, w, t0, pole, horizon, dip, hold=hold,
                                earliest=earliest_pair)  # 4 switches
        tail_times += list(pair)
        tail_deltas += [-mirror, mirror] * (len(pair) // 2)  # eq 70 (mirrored for settle=0)
    return Tail(tuple(tail_times), tuple(tail_deltas), on_added, amplitude, phase, t0, undamped)
