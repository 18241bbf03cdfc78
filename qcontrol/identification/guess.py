"""Initial guesses of a fit: from one measured step (crossings, logarithmic decrement), or a
grid over ``fn`` × ``ζ`` with the gain and offset solved linearly (any command)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from qcontrol.identification.moves import predict
from qcontrol.plant import DAMPING_RANGE, FREQUENCY_RANGE_HZ, Plant
from qcontrol.timeline import Timeline

__all__ = ["STEP_NOISES", "StepGuess", "grid_guess", "noise_level", "step_guess"]

#: fewest single-sample noises a bare step's height may be (its start must stand out)
STEP_NOISES = 4.0


@dataclass(frozen=True)
class StepGuess:
    """What one measured step shows before any fit: its start (s), the settled angles before
    and after (deg), the natural frequency (Hz) and the damping ratio.

    Examples
    --------
    >>> from qcontrol.identification.guess import StepGuess
    >>> StepGuess(0.1, 0.0, 2.56, 14.4, 0.19).frequency_hz
    14.4
    """

    start: float
    before: float
    after: float
    frequency_hz: float
    damping: float


def noise_level(y: np.ndarray) -> float:
    """Robust standard deviation of white noise from first differences (MAD / √2).

    Examples
    --------
    >>> import numpy as np
    >>> from qcontrol.identification.guess import noise_level
    >>> round(noise_level(np.random.default_rng(0).normal(0.0, 0.01, 20_000)), 3)
    0.01
    """
    d = np.diff(y)
    return float(1.4826 * np.median(np.abs(d - np.median(d))) / math.sqrt(2.0))


def step_guess(t: np.ndarray, y: np.ndarray) -> StepGuess:
    """Start, settled angles, damped period (crossings of the final value), ζ (logarithmic
    decrement of successive lobes, else the overshoot) of one measured step; when fewer than
    three crossings stand out of the noise (a well-damped plant), the grid of
    :func:`grid_guess` at the step's first visible motion.

    Examples
    --------
    >>> import numpy as np, qcontrol as qc
    >>> from qcontrol.identification.guess import step_guess
    >>> t = np.arange(0.0, 1.0, 1e-3)
    >>> g = step_guess(t, qc.simulate(qc.Plant.thesis(), qc.Timeline.step(0, 4, at=0.1), t))
    >>> round(g.frequency_hz, 1), round(g.damping, 2), round(g.start, 3)   # within a few %
    (14.4, 0.19, 0.1)
    """
    n = t.size
    tail = y[-max(5, n // 10):]
    after = float(np.median(tail))
    noise = noise_level(tail)
    first = float(np.median(y[:3]))                      # at rest (a step starts with zero slope)
    moved = np.flatnonzero(np.abs(y - first) > min(5 * noise, 0.5 * abs(after - first)))
    resting = max(3, int(moved[0]) if moved.size else n)
    before = float(np.median(y[:resting]))
    height = after - before
    # the settled levels' medians must differ by far more than their standard errors, and by
    # several single-sample noises (to see where the motion starts)
    error = 1.2533 * noise * math.sqrt(1.0 / resting + 1.0 / tail.size)
    if not (abs(height) > STEP_NOISES * noise and abs(height) > 10 * error) or height == 0:
        raise ValueError(f"no step found: the settled angles before ({before:.6g} deg) and after "
                         f"({after:.6g} deg) differ by less than {STEP_NOISES:g} x the noise "
                         f"({noise:.3g} deg) or 10 x their standard error ({error:.3g} deg)")
    seen = float(t[max(resting - 1, 0)]) if resting < n else float(t[0])  # last sample at rest
    u = (y - before) / height - 1.0                      # -1 at rest before, 0 once settled
    band = max(5 * noise / abs(height), 0.01)
    state = np.where(u > band, 1, np.where(u < -band, -1, 0))
    marked = np.flatnonzero(state)
    flips = marked[1:][np.diff(state[marked]) != 0]       # first sample of each new side
    lasts = marked[:-1][np.diff(state[marked]) != 0]      # last sample of the side before
    crossings = []
    for a, b in zip(lasts, flips, strict=True):          # interpolate u = 0 in between
        k = a + int(np.flatnonzero(np.sign(u[a:b + 1]) != np.sign(u[a]))[0])
        crossings.append(t[k - 1] + (t[k] - t[k - 1]) * u[k - 1] / (u[k - 1] - u[k]))
    if len(crossings) < 3:  # well damped (lobes under the noise) or short: fit a grid instead
        return _grid_step_guess(t, y, seen, before, after)
    bounds = [*flips, n]
    lobes = [np.max(np.abs(u[a:b])) for a, b in zip(bounds[:-1], bounds[1:], strict=True)]
    peak = flips[0] + int(np.argmax(np.abs(u[flips[0]:bounds[1]])))
    lobes = [e for e in lobes if e > 3 * band]
    if not lobes:  # every lobe near the noise band: the crossings may be noise, use the grid
        return _grid_step_guess(t, y, seen, before, after)
    half = float(np.median(np.diff(crossings)))           # half the damped period
    if len(lobes) >= 2:  # logarithmic decrement per half period, least squares over lobes
        slope = np.polyfit(np.arange(len(lobes)), np.log(lobes), 1)[0]
        decrement = -2.0 * slope
        zeta = decrement / math.sqrt(4 * math.pi**2 + decrement**2)
    else:  # overshoot M = e^{-ζπ/√(1-ζ²)}
        lm = math.log(max(min(lobes[0], 0.999), 1e-6))
        zeta = -lm / math.sqrt(math.pi**2 + lm**2)
    zeta = min(max(zeta, 2 * DAMPING_RANGE[0]), 0.95)
    frequency = 1.0 / (2.0 * half * math.sqrt(1.0 - zeta**2))
    return StepGuess(float(t[peak]) - half, before, after, float(frequency), float(zeta))


def _grid_step_guess(t: np.ndarray, y: np.ndarray, start: float, before: float,
                     after: float) -> StepGuess:
    """Guess of a step whose oscillation is not seen crossing the final angle three times:
    the grid of :func:`grid_guess` on a step at ``start``; the record must hold a period."""
    step = Timeline.step(0, 1, at=start)
    fn, zeta, _, _ = grid_guess(t, y, step, (step,))
    period = 1.0 / (fn * math.sqrt(1.0 - zeta**2))
    if t[-1] - start < period:
        raise ValueError(f"the data must contain at least one period of the oscillation after "
                         f"the step: {t[-1] - start:.3g} s recorded after its start at "
                         f"{start:.6g} s, but the damped period is about {period:.3g} s "
                         f"(record longer)")
    return StepGuess(start, before, after, float(fn), float(zeta))


def grid_guess(t: np.ndarray, y: np.ndarray, timeline: Timeline,
                moves: tuple[Timeline, ...]) -> tuple[float, float, float, float]:
    """Best ``(fn, ζ, Ψ, θ₀)`` on a grid of fn (3 % steps) × ζ; Ψ and θ₀ linear per node.

    Examples
    --------
    >>> import numpy as np, qcontrol as qc
    >>> from qcontrol.identification.guess import grid_guess
    >>> from qcontrol.identification.moves import split_moves
    >>> t, tl = np.arange(0.0, 0.6, 1e-3), qc.Timeline.step(0, 4, at=0.05)
    >>> y = qc.simulate(qc.Plant.thesis(), tl, t)
    >>> fn, zeta, psi, offset = grid_guess(t, y, tl, split_moves(tl, 0.1))
    >>> abs(fn / 14.4 - 1) < 0.02, zeta                          # the nearest grid nodes
    (True, 0.2)
    """
    span = float(t[-1] - t[0])
    step = float(np.median(np.diff(t)))
    low = max(1.0 / span, FREQUENCY_RANGE_HZ[0])
    high = min(0.25 / step, FREQUENCY_RANGE_HZ[1])
    if not high > low:
        raise ValueError(f"the samples ({t.size} over {span:g} s) are too few or too short to "
                         "contain a period")
    best = (math.inf, 0.0, 0.0, 0.0, 0.0)
    ones = np.ones_like(t)
    for fn in np.geomspace(low, high, max(2, int(math.log(high / low) / math.log(1.03)) + 1)):
        for zeta in (0.03, 0.1, 0.2, 0.35, 0.6):
            plant = Plant(fn, zeta, degrees_per_level=1.0, min_level=timeline.min_level,
                          max_level=timeline.max_level, units_per_actuator=max(
                              16, abs(timeline.min_level), timeline.max_level))
            levels = predict(plant, timeline, moves, 0.0, t)
            a = np.column_stack((levels, ones))
            coef, *_ = np.linalg.lstsq(a, y, rcond=None)
            cost = float(np.sum((a @ coef - y) ** 2))
            if cost < best[0] and coef[0] > 0:
                best = (cost, float(fn), zeta, float(coef[0]), float(coef[1]))
    if not math.isfinite(best[0]):
        raise ValueError("no model with a positive gain fits the data and the timeline")
    return best[1:]
