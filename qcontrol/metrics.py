"""Performance metrics of a command on a plant, computed from the exact response.

Every metric here is evaluated on the closed-form response (:mod:`qcontrol.simulate`),
not on a sampled trace: extrema are located as roots of the derivative (sampled at
``period/64`` to bracket, then refined with :func:`scipy.optimize.brentq`), so band
crossings, peaks and peak velocities are exact to the root finder's tolerance.

Conventions
-----------
* ``θ₀`` / ``θ_f``: angle of the initial / final commanded level.
* Times returned by :func:`settling_time` and :func:`rise_time` are measured from the
  *reference time*, by default the first switch of the command.
* Angles are degrees, times seconds, residual vibration levels.
* Every metric of a (plant, command) pair is evaluated on the command's linear plant
  (:meth:`qcontrol.Plant.for_command`: the amplitude rule of §3.2.2 for its net move).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from typing import Any

import numpy as np

from qcontrol.plant import Plant, require_plant
from qcontrol.simulate import Command, Response, modal_states, residual
from qcontrol.timeline import Exposure, Timeline

__all__ = [
    "exposure_motion",
    "max_error",
    "max_unit_switching_rate",
    "min_switch_interval",
    "n_switches",
    "overshoot",
    "peak_time",
    "peak_velocity",
    "quiet_time",
    "residual_vibration",
    "rise_time",
    "rms_error",
    "settling_time",
]

_XTOL = 1e-13
#: most samples a tracking metric evaluates (80 MB per array), checked before allocating
MAX_SAMPLES = 10_000_000


def _per_move(metric: Callable[..., float]) -> Callable[..., float]:
    """Evaluate ``metric(plant, command, ...)`` on the command's linear plant: the one
    plant-per-move rule (:meth:`Plant.for_command`, §3.2.2), applied here for every metric
    so root grids, envelopes and responses all see the same model."""

    @functools.wraps(metric)
    def on_the_move(plant: Plant, command: Command, *args: Any, **kwargs: Any) -> float:
        return metric(require_plant(plant).for_command(command), command, *args, **kwargs)

    return on_the_move


# ---------------------------------------------------------------------- root machinery
def _grid_step(plant: Plant) -> float:
    step = plant.period / 64.0
    if plant.time_constant_s is not None:
        step = min(step, plant.time_constant_s / 4.0)
    return step


def _scalar(function: Callable[[np.ndarray], np.ndarray]) -> Callable[[float], float]:
    return lambda x: float(function(np.asarray(x)))


def _brentq(function, a: float, b: float) -> float:
    """The root of ``function`` bracketed by ``[a, b]`` (:func:`scipy.optimize.brentq`,
    imported here so the modules that import this one, such as the export formats the
    CLI's argument parser names, stay free of scipy until a metric is computed)."""
    from scipy.optimize import brentq

    return brentq(function, a, b, xtol=_XTOL)


def _roots(function, t0: float, t1: float, step: float) -> np.ndarray:
    """Sign changes of ``function`` on ``[t0, t1]`` (bracketed on a grid, then brentq)."""
    if t1 <= t0:
        return np.zeros(0)
    n = int(math.ceil((t1 - t0) / step)) + 1
    grid = np.linspace(t0, t1, max(n, 2))
    values = function(grid)
    roots = list(grid[values == 0.0])
    change = np.flatnonzero(np.signbit(values[:-1]) != np.signbit(values[1:]))
    scalar = _scalar(function)
    for i in change:
        if values[i] == 0.0 or values[i + 1] == 0.0:
            continue
        roots.append(_brentq(scalar, grid[i], grid[i + 1]))
    return np.sort(np.asarray(roots, dtype=float))


def _critical_times(response: Response, t0: float, t1: float, derivative: int) -> np.ndarray:
    """Window ends, switches inside it and roots of the ``derivative``-th derivative."""
    plant = response.plant
    breaks = response.breakpoints
    inside = breaks[(breaks > t0) & (breaks < t1)]

    def rate(t: np.ndarray) -> np.ndarray:
        return response.levels(t, derivative=derivative)

    roots = _roots(rate, t0, t1, _grid_step(plant))
    return np.unique(np.concatenate(([t0, t1], inside, roots)))


@_per_move
def quiet_time(plant: Plant, command: Command, threshold_levels: float) -> float:
    """Earliest time from which ``|y(t) − p_f| ≤ threshold_levels`` is guaranteed.

    Uses the envelope ``Σₖ |cₖ wₖ| e^{Re(sₖ)(t − t_N)}`` of the free response after the
    last switch ``t_N`` (so the result is ``≥ t_N``); an upper bound on the settling
    instant, exact for a single oscillatory mode at its envelope.

    Examples
    --------
    >>> import qcontrol as qc
    >>> p = qc.Plant.thesis()
    >>> t = qc.metrics.quiet_time(p, qc.Timeline.step(0, 1), 0.02)
    >>> 0.2 < t < 0.25
    True
    """
    times = np.asarray(command.times, dtype=float)
    if times.size == 0:
        return 0.0
    states = modal_states(plant, times, np.asarray(command.deltas, dtype=float))[-1]
    terms = [
        (abs(mode.coefficient * states[k]), -mode.pole.real)
        for k, mode in enumerate(plant.modes())
    ]
    terms = [(a, r) for a, r in terms if a > 0]

    def envelope(dt: float) -> float:
        return sum(a * math.exp(-r * dt) for a, r in terms) - threshold_levels

    if not terms or envelope(0.0) <= 0:
        return float(times[-1])
    upper = max(max(math.log(a * len(terms) / threshold_levels) / r for a, r in terms), 1e-9)
    while envelope(upper) > 0:  # rounding at the analytic bound
        upper *= 1.01
    return float(times[-1] + _brentq(envelope, 0.0, upper))


def _final_angles(plant: Plant, command: Command) -> tuple[float, float]:
    start = float(command.initial_level)
    final = start + float(np.sum(command.deltas))
    return float(plant.angle_of_level(start)), float(plant.angle_of_level(final))


def _start_time(command: Command) -> float:
    times = np.asarray(command.times, dtype=float)
    return float(times[0]) if times.size else 0.0


# ---------------------------------------------------------------------- step metrics
@_per_move
def settling_time(
    plant: Plant,
    command: Command,
    band: float = 0.02,
    *,
    band_deg: float | None = None,
    reference_time: float | None = None,
) -> float:
    """Time to enter, for good, a band around the final angle.

    Definition: ``T_s = t_exit − t_ref`` where ``t_exit`` is the *last* instant at which
    ``|θ(t) − θ_f| = b`` (the last exit from the band), ``b = band · |θ_f − θ₀|``
    (relative to the move; 2 % by default) or ``b = band_deg`` if given, and ``t_ref``
    is ``reference_time`` (default: the first switch).  Returns 0.0 if the response
    never leaves the band.

    Parameters
    ----------
    plant : Plant
        Model to evaluate on.
    command : Command
        Timeline or step command.
    band : float
        Half-width of the band as a fraction of the move.
    band_deg : float, optional
        Absolute half-width in degrees (needed when the net move is zero).
    reference_time : float, optional
        Time origin of the result (default: first switch).

    Examples
    --------
    >>> import qcontrol as qc
    >>> p = qc.Plant.thesis()
    >>> round(qc.metrics.settling_time(p, qc.Timeline.step(0, 4)) * 1e3, 2)  # ms, 2 % band
    220.25
    """
    theta0, thetaf = _final_angles(plant, command)
    if band_deg is not None:
        half_width = float(band_deg)
        if not (math.isfinite(half_width) and half_width > 0):
            raise ValueError(f"band_deg={band_deg!r} must be a positive number of degrees")
    else:
        if not (math.isfinite(band) and 0 < band < 1):
            raise ValueError(f"band={band!r} must be a fraction in (0, 1)")
        half_width = band * abs(thetaf - theta0)
        if half_width == 0:
            raise ValueError(
                "the command's net move is zero, so a band relative to the move is empty; "
                "give band_deg (an absolute half-width in degrees)"
            )
    t_ref = _start_time(command) if reference_time is None else float(reference_time)
    start = min(t_ref, _start_time(command))
    quiet = quiet_time(plant, command, half_width / plant.max_angle_slope)
    response = Response(plant, command)
    candidates = _critical_times(response, start, max(quiet, start), derivative=1)
    error = response.angle(candidates) - thetaf
    outside = np.flatnonzero(np.abs(error) > half_width)
    if outside.size == 0:
        return 0.0
    i = int(outside[-1])
    return float(_last_exit(response, thetaf, half_width, candidates, i, quiet) - t_ref)


def _last_exit(response: Response, thetaf: float, half_width: float,
               candidates: np.ndarray, i: int, quiet: float) -> float:
    """Band exit between the last outside candidate ``candidates[i]`` and the next one.

    The angle is monotonic between consecutive critical times, so the exit is the one root
    of ``|θ − θ_f| − b`` there. When no sign change is left to bracket — the last outside
    candidate is the quiet time itself (the envelope meets the band at it, so rounding puts
    it a hair outside), or the next candidate sits on the band edge — the exit is the
    right end: the response is inside the band from there on by construction.
    """
    left = float(candidates[i])
    right = float(candidates[i + 1]) if i + 1 < candidates.size else max(quiet, left)
    sign = math.copysign(1.0, float(response.angle(np.asarray(left))) - thetaf)

    def beyond(x: float) -> float:
        return sign * (float(response.angle(np.asarray(x))) - thetaf) - half_width

    if right <= left or beyond(right) >= 0.0 or beyond(left) <= 0.0:
        return right
    return float(_brentq(beyond, left, right))


def _extreme(plant: Plant, command: Command) -> tuple[float, float]:
    """(time, signed excursion beyond θ_f in the move's direction) of the largest peak."""
    theta0, thetaf = _final_angles(plant, command)
    direction = math.copysign(1.0, thetaf - theta0)
    if thetaf == theta0:
        raise ValueError("overshoot is undefined for a command whose net move is zero")
    quiet = quiet_time(plant, command, 1e-9 * abs(thetaf - theta0) / plant.max_angle_slope)
    response = Response(plant, command)
    start = _start_time(command)
    candidates = _critical_times(response, start, max(quiet, start), derivative=1)
    excursion = direction * (response.angle(candidates) - thetaf)
    i = int(np.argmax(excursion))
    return float(candidates[i]), float(excursion[i])


@_per_move
def overshoot(plant: Plant, command: Command) -> float:
    """Largest excursion beyond the final angle, as a fraction of the move (≥ 0).

    For a step on a second-order plant this is ``exp(−ζπ/√(1−ζ²))``.

    Examples
    --------
    >>> import qcontrol as qc
    >>> round(qc.metrics.overshoot(qc.Plant.thesis(), qc.Timeline.step(0, 1)), 4)
    0.5444
    """
    theta0, thetaf = _final_angles(plant, command)
    _, excursion = _extreme(plant, command)
    return max(excursion, 0.0) / abs(thetaf - theta0)


@_per_move
def peak_time(plant: Plant, command: Command, *, reference_time: float | None = None) -> float:
    """Time of the largest excursion beyond the final angle, from ``reference_time``.

    Examples
    --------
    >>> import math, qcontrol as qc
    >>> p = qc.Plant.thesis()
    >>> math.isclose(qc.metrics.peak_time(p, qc.Timeline.step(0, 1)), math.pi / p.damped_frequency)
    True
    """
    t_ref = _start_time(command) if reference_time is None else float(reference_time)
    time, _ = _extreme(plant, command)
    return time - t_ref


@_per_move
def rise_time(
    plant: Plant,
    command: Command,
    low: float = 0.1,
    high: float = 0.9,
) -> float:
    """Time from the first crossing of ``θ₀ + low·Δθ`` to the first of ``θ₀ + high·Δθ``.

    Examples
    --------
    >>> import qcontrol as qc
    >>> round(qc.metrics.rise_time(qc.Plant.thesis(), qc.Timeline.step(0, 1)) * 1e3, 2)
    13.18
    """
    if not 0 <= low < high <= 1:
        raise ValueError(f"need 0 <= low < high <= 1, got low={low!r}, high={high!r}")
    theta0, thetaf = _final_angles(plant, command)
    if thetaf == theta0:
        raise ValueError("rise time is undefined for a command whose net move is zero")
    response = Response(plant, command)
    start = _start_time(command)
    quiet = quiet_time(plant, command, 1e-9)
    direction = math.copysign(1.0, thetaf - theta0)
    crossings = []
    for fraction in (low, high):
        level = theta0 + fraction * (thetaf - theta0)

        def above(t: np.ndarray, level: float = level) -> np.ndarray:
            return direction * (response.angle(t) - level)

        roots = _roots(above, start, max(quiet, start + plant.period), _grid_step(plant))
        if roots.size == 0:
            return math.nan
        crossings.append(roots[0])
    return float(crossings[1] - crossings[0])


@_per_move
def peak_velocity(plant: Plant, command: Command) -> float:
    """Largest ``|dθ/dt|`` in degrees per second over the whole response.

    Examples
    --------
    >>> import qcontrol as qc
    >>> round(qc.metrics.peak_velocity(qc.Plant.thesis(), qc.Timeline.step(0, 1)), 1)
    44.4
    """
    times = np.asarray(command.times, dtype=float)
    if times.size == 0:
        return 0.0
    response = Response(plant, command)
    quiet = quiet_time(plant, command, 1e-12 + 1e-9 * float(np.abs(command.deltas).sum()))
    candidates = _critical_times(response, times[0], max(quiet, times[0]), derivative=2)
    return float(np.max(np.abs(response.velocity(candidates))))


# ---------------------------------------------------------------------- tracking
def _window_samples(window: tuple[float, float], sample_period: float) -> np.ndarray:
    t0, t1 = (float(w) for w in window)
    if not (math.isfinite(t0) and math.isfinite(t1) and t1 > t0):
        raise ValueError(f"window={window!r} must be (start, end) with end > start")
    if not sample_period > 0:
        raise ValueError(f"sample_period={sample_period!r} must be > 0")
    count = (t1 - t0) / sample_period
    if not count <= MAX_SAMPLES:
        raise ValueError(
            f"window={window!r} at sample_period={sample_period!r} s is {count:.3g} samples, "
            f"over the limit of {MAX_SAMPLES:,}; raise sample_period or shorten the window"
        )
    n = max(1, int(round(count)))
    return t0 + (np.arange(n) + 0.5) * (t1 - t0) / n  # midpoint rule


def _tracking_error(plant, command, reference, window, sample_period) -> np.ndarray:
    t = _window_samples(window, sample_period)
    desired = np.asarray(reference(t), dtype=float)
    if desired.shape != t.shape:
        raise ValueError(
            f"reference must map an array of {t.size} times to {t.size} angles; "
            f"it returned shape {desired.shape}"
        )
    return Response(plant, command).angle(t) - desired


@_per_move
def rms_error(
    plant: Plant,
    command: Command,
    reference: Callable[[np.ndarray], np.ndarray],
    window: tuple[float, float],
    *,
    sample_period: float = 1e-4,
) -> float:
    """RMS of ``θ(t) − reference(t)`` over ``window``, in degrees (Table 13's metric).

    The integral ``√(1/T ∫ e² dt)`` is evaluated with the midpoint rule at
    ``sample_period`` (default 0.1 ms, the thesis laser sensor's 10 kHz).

    Parameters
    ----------
    reference : callable
        Vectorised map from times (s) to the desired *absolute* angle in degrees.
    window : (float, float)
        Start and end of the evaluation window in seconds.

    Examples
    --------
    >>> import qcontrol as qc
    >>> p = qc.Plant.thesis()
    >>> hold = lambda t: 0 * t + p.degrees_per_level
    >>> qc.metrics.rms_error(p, qc.Timeline.step(0, 1, at=-10.0), hold, (0.0, 1.0)) < 1e-9
    True
    """
    error = _tracking_error(plant, command, reference, window, sample_period)
    return float(np.sqrt(np.mean(error**2)))


@_per_move
def max_error(plant, command, reference, window, *, sample_period: float = 1e-4) -> float:
    """Largest ``|θ(t) − reference(t)|`` over ``window`` at ``sample_period``, in degrees.

    Examples
    --------
    >>> import qcontrol as qc
    >>> p = qc.Plant.thesis()
    >>> zero = lambda t: 0.0 * t
    >>> round(qc.metrics.max_error(p, qc.Timeline.step(0, 1), zero, (0.0, 0.1)), 3)  # the first peak
    0.99
    """
    error = _tracking_error(plant, command, reference, window, sample_period)
    return float(np.max(np.abs(error)))


@_per_move
def exposure_motion(plant: Plant, command: Command, exposure: Exposure | tuple) -> float:
    """Peak-to-peak angle (degrees) swept during an exposure window (exact extrema).

    Examples
    --------
    >>> import qcontrol as qc
    >>> p = qc.Plant.thesis()
    >>> qc.metrics.exposure_motion(p, qc.Timeline.step(0, 1), (1.0, 1.033)) < 1e-6
    True
    """
    window = exposure if isinstance(exposure, Exposure) else Exposure(*exposure)
    response = Response(plant, command)
    candidates = _critical_times(response, window.start, window.end, derivative=1)
    angles = response.angle(candidates)
    return float(angles.max() - angles.min())


# ---------------------------------------------------------------------- switching
@_per_move
def residual_vibration(plant: Plant, command: Command) -> float:
    """Envelope of the free vibration after the last switch, in levels.

    See :func:`qcontrol.residual` for phase, lag term and the relative measure.

    Examples
    --------
    >>> import qcontrol as qc
    >>> round(qc.metrics.residual_vibration(qc.Plant.thesis(), qc.Timeline.step(0, 2)), 4)
    2.0371
    """
    return residual(plant, command).amplitude


def n_switches(command: Command) -> int:
    """Unit toggles ``Σ|Δ|``.

    Examples
    --------
    >>> import qcontrol as qc
    >>> qc.metrics.n_switches(qc.Timeline(times=[0, 0.01], deltas=[2, -1]))
    3
    """
    return int(np.abs(np.asarray(command.deltas)).sum())


def min_switch_interval(command: Command) -> float:
    """Shortest time between two consecutive switch instants (inf if < 2 events).

    Examples
    --------
    >>> import qcontrol as qc
    >>> qc.metrics.min_switch_interval(qc.Timeline(times=[0, 0.004, 0.005], deltas=[1, 1, -1]))
    0.001
    """
    times = np.asarray(command.times, dtype=float)
    return float(np.diff(times).min()) if times.size > 1 else math.inf


def max_unit_switching_rate(timeline: Timeline, policy: str = "fixed") -> float:
    """Highest switching rate of any single unit, ``1 / (shortest gap between two of its
    toggles)``, in Hz, under an allocation ``policy`` (default the thesis's fixed order;
    the export's ``fifo`` / ``least_used`` spread the toggles); 0.0 if no unit toggles twice.

    Examples
    --------
    >>> import qcontrol as qc
    >>> tl = qc.Timeline(times=[0.0, 0.002, 0.01], deltas=[1, -1, 1])
    >>> round(qc.metrics.max_unit_switching_rate(tl))
    500
    """
    gaps = [np.diff(v).min() for v in timeline.unit_switch_times(policy).values() if v.size > 1]
    return float(1.0 / min(gaps)) if gaps else 0.0
