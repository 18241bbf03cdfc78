"""Fine-tick designs by *splitting* one switch of the continuous optimum.

On a fine grid (e.g. 10 µs, thousands of ticks) the full MILP of :mod:`.grid` is too
large, and rounding the three instants of the continuous optimum leaves a residual of
``≈ |A| ωn e^{σt} tick/2`` that no choice of the two free ticks can remove (two integers
cannot hit a point of the plane).  Splitting one switch ``Aᵢ = a + b`` (same sign, so the
toggle count and the level bounds are unchanged) into two instants ``k`` ticks apart gives
a one-parameter family of exact continuous solutions (the closure problem of
:mod:`.timing`, solved for every ``k``); rounding each member to the grid samples the
residual densely, and the best member meeting the tolerance is kept.  The result is the
*best found*, with the same number of unit toggles as the continuous optimum.
"""

from __future__ import annotations

import math

import numpy as np

from qcontrol.synth.saccade.design import SaccadeRequest
from qcontrol.synth.saccade.patterns import Structure
from qcontrol.synth.saccade.search import ProblemSet
from qcontrol.synth.saccade.timing import closure_cells, refine
from qcontrol.timeline import Timeline

__all__ = ["MAX_GAP_TICKS", "split_search"]

MAX_GAP_TICKS = 150
_REACH = 0.3  # rad around the continuous optimum's free angles


def _splits(amplitude: int) -> list[tuple[int, int]]:
    sign = 1 if amplitude > 0 else -1
    return [(sign * a, sign * (abs(amplitude) - a)) for a in range(1, abs(amplitude))]


def split_search(request: SaccadeRequest, seed: Timeline) -> tuple[np.ndarray, np.ndarray] | None:
    """Tick indices and amplitudes of the best split design, or ``None`` if none qualifies.

    ``seed`` is the continuous design of the same request (three switch instants).

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.synth.saccade.design import SaccadeRequest
    >>> from qcontrol.synth.saccade.splits import split_search
    >>> p = qc.Plant.thesis()
    >>> request = SaccadeRequest.build(p, 0, 4, tick=1e-5, tolerance=1e-4)
    >>> ticks, amplitudes = split_search(request, qc.saccade(p, 0, 4))
    >>> tl = qc.Timeline(times=ticks * 1e-5, deltas=amplitudes.tolist())
    >>> tl.deltas.tolist(), bool(qc.residual(p, tl).amplitude <= 1e-4)   # the 2 split in two
    ([1, 1, 1, 1], True)
    """
    if seed.n_events != 3:
        return None
    osc = request.oscillator
    tick = request.tick
    step = float(osc.angle(tick))
    angles = osc.angle(np.asarray(seed.times, dtype=float))
    pattern = [int(a) for a in seed.deltas]
    min_gap = max(int(math.ceil(request.min_interval / tick - 1e-9)), 1)
    horizon = float(osc.angle(request.horizon)) if request.horizon else 2 * math.pi
    problems = ProblemSet.empty()
    meta: list[tuple[int, int, int, int]] = []  # (group, a, b, k)
    for group in range(3):
        for a, b in _splits(pattern[group]):
            for k in range(min_gap, MAX_GAP_TICKS + 1):
                amplitudes = list(pattern)
                amplitudes[group:group + 1] = [a, b]
                bases = [0, 1, 2]
                bases[group:group + 1] = [group, group]
                offsets = [0.0] * 4
                offsets[group + 1] = k * step
                before = len(problems.entries)
                problems.add(osc, tuple(amplitudes), Structure("split", tuple(bases),
                                                               tuple(offsets)), 1e-9)
                if len(problems.entries) > before:
                    meta.append((group, a, b, k))
    if not problems.entries:
        return None
    batch = problems.batch(horizon)
    lo = np.maximum(batch.theta_min, angles[1] - _REACH)
    hi = np.minimum(batch.theta_max, angles[1] + _REACH)
    batch = type(batch)(batch.alpha, batch.beta, batch.gamma, lo, hi, batch.gap, batch.t_max)
    s = osc.decay_rate + 1j * osc.damped_frequency
    coefficient = next(abs(m.coefficient) for m in request.plant.modes() if m.oscillatory)
    lower = request.bounds[0] - request.start_level
    upper = request.bounds[1] - request.start_level
    cap = request.max_units_per_instant
    best_key, best = None, None
    for cell in closure_cells(osc.kappa, batch, spacing=2 * math.pi / 4096):
        for root in refine(osc.kappa, batch, cell):
            if abs(root.t - angles[2]) > _REACH:
                continue
            group, a, b, k = meta[root.index]
            amps = np.asarray(problems.entries[root.index][0])
            m1 = math.floor(root.theta / step)
            m2 = math.floor(root.t / step)
            for d1, d2 in ((x, y) for x in (-1, 0, 1, 2) for y in (-1, 0, 1, 2)):
                starts = [0, m1 + d1, m2 + d2]
                ticks = list(starts)
                ticks[group:group + 1] = [starts[group], starts[group] + k]
                ticks = np.asarray(ticks)
                if np.any(np.diff(ticks) < min_gap) or ticks[0] != 0:
                    continue
                if cap is not None and np.max(np.abs(amps)) > cap:
                    continue
                levels = np.cumsum(amps)
                if levels.min() < lower or levels.max() > upper:
                    continue
                t = ticks * tick
                residual = coefficient * math.exp(-osc.decay_rate * t[-1]) * abs(
                    np.sum(amps * np.exp(s * t)))  # eqs 62-63 at the last switch
                if residual > request.tolerance:
                    continue
                key = (int(ticks[-1]), residual, group, a, k, d1, d2)
                if best_key is None or key < best_key:
                    best_key, best = key, (ticks, amps.astype(int))
    return best
