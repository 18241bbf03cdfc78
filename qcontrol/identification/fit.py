"""The least-squares fit through :func:`qcontrol.simulate` and its result, :class:`Identification`."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy as np

from qcontrol.identification.guess import grid_guess, noise_level, step_guess
from qcontrol.identification.moves import level_table, predict, split_moves
from qcontrol.plant import DAMPING_RANGE, FREQUENCY_RANGE_HZ, TIME_CONSTANT_PERIODS, Plant
from qcontrol.timeline import Timeline
from qcontrol.validate import integer, real

__all__ = ["MIN_SAMPLES", "MISFIT_NOISE", "MISFIT_RANGE", "Identification", "identify"]

#: fewest samples a fit accepts (a period needs many more; this guards the statistics)
MIN_SAMPLES = 20
#: a fit whose residual RMS exceeds both this many times the measurement noise (from the first
#: differences) and this fraction of the response's range does not explain the data: refused
MISFIT_NOISE, MISFIT_RANGE = 10.0, 0.05


@dataclass(frozen=True, eq=False)  # holds arrays: compared by identity
class Identification:
    """Result of :func:`identify`: the fitted plant, its parameters and their intervals.

    Attributes
    ----------
    plant : Plant
        The identified model (2nd or 3rd order; with ``large_stroke_frequency_hz`` and
        ``level_angles_deg`` when several moves were fitted).
    natural_frequency_hz, damping_ratio, gain_deg_per_level : float
        ``fn``, ``ζ`` and ``Ψ`` (for a level table: the mean slope up to the highest rest level).
    time_constant_s : float or None
        ``τ`` of the third-order model, ``None`` for the second order.
    large_stroke_frequency_hz : float or None
        ``fn`` of the large moves (§3.2.2) when both classes of move were measured.
    offset_deg : float
        Measured angle of level 0 (the encoder's zero is not assumed).
    start_time_s : float or None
        Start of the step found from the data (``None`` when a timeline was given).
    intervals : Mapping[str, tuple[float, float]]
        ``confidence`` intervals of every fitted parameter, by name (``(-inf, inf)`` for one
        the data does not determine, e.g. a lag ``τ`` too small to show).
    standard_errors : Mapping[str, float]
        Standard error of every fitted parameter.
    residual_rms_deg : float
        RMS of ``θ_model − θ`` over the samples, degrees.
    timeline : Timeline
        The command the response was fitted to (found from the data for a bare step).
    times, angles : ndarray
        The samples fitted (read-only).
    degrees_of_freedom : int
        ``n − p``.
    confidence : float
        Level of :attr:`intervals` (0.95 by default).

    Examples
    --------
    >>> import numpy as np, qcontrol as qc
    >>> t = np.arange(0.0, 0.6, 1e-3)
    >>> truth = qc.Plant.thesis()
    >>> y = qc.simulate(truth, qc.Timeline.step(0, 4, at=0.05), t)
    >>> fit = qc.identify(t, y, step_levels=4)
    >>> round(fit.natural_frequency_hz, 6), round(fit.damping_ratio, 6), round(fit.start_time_s, 6)
    (14.4, 0.19, 0.05)
    >>> fit.residual_rms_deg < 1e-9
    True
    """

    plant: Plant
    natural_frequency_hz: float
    damping_ratio: float
    gain_deg_per_level: float
    time_constant_s: float | None
    large_stroke_frequency_hz: float | None
    offset_deg: float
    start_time_s: float | None
    intervals: Mapping[str, tuple[float, float]]
    standard_errors: Mapping[str, float]
    residual_rms_deg: float
    timeline: Timeline
    times: np.ndarray
    angles: np.ndarray
    degrees_of_freedom: int
    confidence: float = 0.95
    move_gap_s: float = 0.1

    @property
    def order(self) -> int:
        """2 or 3 (the model fitted)."""
        return self.plant.order

    def model(self, t: np.ndarray | Sequence[float] | float) -> np.ndarray:
        """The fitted response in degrees at ``t`` (what the residual is measured against).

        Examples
        --------
        >>> import numpy as np, qcontrol as qc
        >>> t = np.arange(0.0, 0.5, 1e-3)
        >>> y = qc.simulate(qc.Plant.thesis(), qc.Timeline.step(0, 1, at=0.02), t) + 0.3
        >>> fit = qc.identify(t, y)
        >>> bool(np.allclose(fit.model(t), y, atol=1e-9))
        True
        """
        moves = split_moves(self.timeline, self.move_gap_s)
        return predict(self.plant, self.timeline, moves, self.offset_deg, np.asarray(t, float))

    def to_dict(self) -> dict[str, Any]:
        """Plain data for ``qcontrol identify --json`` (intervals as ``[low, high]``; an
        unbounded end or standard error — a parameter the data do not determine — is ``None``,
        so the output is strict JSON).

        Examples
        --------
        >>> import numpy as np, qcontrol as qc
        >>> t = np.arange(0.0, 0.5, 1e-3)
        >>> fit = qc.identify(t, qc.simulate(qc.Plant.thesis(), qc.Timeline.step(0, 1, at=0.02), t))
        >>> sorted(fit.to_dict())[:4]
        ['confidence', 'damping_ratio', 'degrees_of_freedom', 'gain_deg_per_level']
        """
        return {
            "order": self.order,
            "natural_frequency_hz": self.natural_frequency_hz,
            "damping_ratio": self.damping_ratio,
            "gain_deg_per_level": self.gain_deg_per_level,
            "time_constant_s": self.time_constant_s,
            "large_stroke_frequency_hz": self.large_stroke_frequency_hz,
            "offset_deg": self.offset_deg,
            "start_time_s": self.start_time_s,
            "residual_rms_deg": self.residual_rms_deg,
            "samples": int(self.times.size),
            "degrees_of_freedom": self.degrees_of_freedom,
            "confidence": self.confidence,
            "intervals": {k: [_finite(lo), _finite(hi)] for k, (lo, hi) in self.intervals.items()},
            "standard_errors": {k: _finite(e) for k, e in self.standard_errors.items()},
            "plant": self.plant.to_dict(),
        }


def _finite(value: float) -> float | None:
    """``value``, or ``None`` (JSON ``null``: unbounded) when it is not finite."""
    return value if np.isfinite(value) else None


@dataclass(frozen=True)
class _Layout:
    """How the parameter vector ``x`` maps to a plant, a command and an offset."""

    names: tuple[str, ...]
    order: int
    timeline: Timeline | None       # None: a bare step, start time fitted
    step_levels: int | None         # the bare step's size (None with a timeline)
    rest_levels: tuple[int, ...]    # levels with a fitted angle (level table), else ()
    large: bool                     # a second (large-stroke) frequency is fitted

    def value(self, x: np.ndarray, name: str) -> float:
        return float(x[self.names.index(name)])

    def plant(self, x: np.ndarray, lo: int, hi: int) -> Plant:
        fn = self.value(x, "natural_frequency_hz")
        fields: dict[str, Any] = {}
        if self.order == 3:  # kept inside the range Plant accepts while the solver explores
            low, high = TIME_CONSTANT_PERIODS
            tau = self.value(x, "time_constant_s")
            fields["time_constant_s"] = min(max(tau, 1.0001 * low / fn), 0.9999 * high / fn)
        if self.large:
            fields["large_stroke_frequency_hz"] = self.value(x, "large_stroke_frequency_hz")
        if self.rest_levels:
            table = level_table(self.rest_levels, [self.value(x, _angle_name(p)) for p in
                                                    self.rest_levels], lo, hi)
            top = max(self.rest_levels, key=abs)
            fields["level_angles_deg"] = table
            fields["degrees_per_level"] = table[top - lo] / top
        else:
            fields["degrees_per_level"] = self.value(x, "gain_deg_per_level")
        return Plant(natural_frequency_hz=fn, damping_ratio=self.value(x, "damping_ratio"),
                     min_level=lo, max_level=hi, **fields)

    def command(self, x: np.ndarray) -> Timeline:
        if self.timeline is not None:
            return self.timeline
        start = self.value(x, "start_time_s")
        n = self.step_levels
        return Timeline(times=[start], deltas=[n], initial_level=max(0, -n),
                        min_level=0, max_level=max(abs(n), 16))


def _finite(value: float) -> float | None:
    return value if np.isfinite(value) else None


def _angle_name(level: int) -> str:
    return f"level_angle_deg[{level}]"


def _samples(times: Any, angles: Any) -> tuple[np.ndarray, np.ndarray]:
    t = np.asarray(times, dtype=float).reshape(-1)
    y = np.asarray(angles, dtype=float).reshape(-1)
    if t.size != y.size:
        raise ValueError(f"times has {t.size} samples but angles has {y.size}")
    if t.size < MIN_SAMPLES:
        raise ValueError(f"times has {t.size} samples; at least {MIN_SAMPLES} are needed")
    for name, values in (("times", t), ("angles", y)):
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:
            raise ValueError(f"{name}[{bad[0]}]={float(values[bad[0]])!r} is not finite")
    bad = np.flatnonzero(np.diff(t) <= 0)
    if bad.size:
        i = int(bad[0])
        raise ValueError(f"times must increase strictly: times[{i + 1}]={float(t[i + 1])!r} is not "
                         f"after times[{i}]={float(t[i])!r}")
    return t, y


def _refuse_misfit(rms: float, y: np.ndarray, order: int, timeline: Timeline | None) -> None:
    """Raise when the best fit leaves far more than the noise: the data is not this command's
    response (several moves fitted as one step, a timeline on another clock, ...)."""
    noise, span = noise_level(y), float(np.ptp(y))
    if rms > MISFIT_NOISE * noise and rms > MISFIT_RANGE * span:
        cause = ("one step (several moves? pass their timeline)" if timeline is None else
                 "this timeline (are its switch instants on the data's clock?)")
        raise ValueError(f"the best order-{order} model leaves a residual RMS of {rms:.3g} deg, "
                         f"{rms / max(noise, 1e-300):.3g} x the noise ({noise:.3g} deg) and "
                         f"{rms / span:.0%} of the response's range: the data is not the "
                         f"response to {cause}")


def identify(times: Any, angles: Any, timeline: Timeline | None = None, order: int = 2, *,
             step_levels: int | None = None, move_gap_s: float = 0.1,
             confidence: float = 0.95) -> Identification:
    """Fit ``fn``, ``ζ``, ``Ψ`` (and ``τ``) to a measured response (§3.2.1, Fig 9).

    Parameters
    ----------
    times, angles : array_like
        Samples of the measured response: strictly increasing seconds, degrees.
    timeline : Timeline, optional
        The command that produced it (switch instants known).  Without one the data is one
        step whose start time and size are found from the data.
    order : {2, 3}
        Model fitted: eq 5 (2nd order) or eq 40 (with the lag ``τ``).
    step_levels : int, optional
        Size in levels of the bare step (no ``timeline``): ``Ψ`` = its height / ``step_levels``;
        negative for a step down.  Default: one level, up or down as the data goes (``Ψ`` is
        then the step's height).  Only without a ``timeline`` (which says the levels).
    move_gap_s : float
        Events separated by a longer rest are separate moves, each simulated on the plant its
        amplitude picks (§3.2.2); several moves fit a level table too.
    confidence : float
        Level of the intervals (Student-t on the linearised covariance ``s² (JᵀJ)⁻¹``).

    Returns
    -------
    Identification

    Examples
    --------
    >>> import numpy as np, qcontrol as qc
    >>> rng = np.random.default_rng(0)
    >>> t = np.arange(0.0, 1.0, 1e-3)                                  # 1 kHz, 1 s
    >>> y = qc.simulate(qc.Plant.thesis(), qc.Timeline.step(0, 4, at=0.1), t)
    >>> fit = qc.identify(t, y + rng.normal(0.0, 0.01, t.size), step_levels=4)
    >>> lo, hi = fit.intervals["natural_frequency_hz"]
    >>> bool(lo < 14.4 < hi), round(fit.damping_ratio, 2), round(fit.gain_deg_per_level, 3)
    (True, 0.19, 0.64)
    """
    from scipy.optimize import least_squares
    from scipy.stats import t as student

    t, y = _samples(times, angles)
    if order not in (2, 3) or isinstance(order, bool):
        raise ValueError(f"order={order!r} must be 2 or 3")
    if step_levels is not None:
        step_levels = integer("step_levels", step_levels)
        if step_levels == 0 or abs(step_levels) > 16:
            raise ValueError(f"step_levels={step_levels!r} must be a nonzero level count within "
                             "+-16")
        if timeline is not None:
            raise ValueError(f"step_levels={step_levels!r} is only for a bare step: the timeline "
                             "gives the levels")
    move_gap_s = real("move_gap_s", move_gap_s)
    if not move_gap_s > 0:
        raise ValueError(f"move_gap_s={move_gap_s!r} must be > 0 seconds")
    confidence = real("confidence", confidence)
    if not 0 < confidence < 1:
        raise ValueError(f"confidence={confidence!r} must be in (0, 1)")
    if timeline is not None and not isinstance(timeline, Timeline):
        raise TypeError(f"timeline={timeline!r} must be a qcontrol.Timeline or None")

    names = ["natural_frequency_hz", "damping_ratio"]
    lows, highs = [FREQUENCY_RANGE_HZ[0], DAMPING_RANGE[0]], [FREQUENCY_RANGE_HZ[1], DAMPING_RANGE[1]]
    rest: tuple[int, ...] = ()
    large = False
    if timeline is None:
        g = step_guess(t, y)
        if step_levels is None:
            step_levels = 1 if g.after > g.before else -1
        psi = abs(g.after - g.before) / abs(step_levels)
        offset = g.before if step_levels > 0 else g.after
        fn, zeta, moves = g.frequency_hz, g.damping, ()
        lo, hi = 0, max(abs(step_levels), 16)  # a step down is modelled |n| -> 0
        if (g.after - g.before) * step_levels < 0:
            raise ValueError(f"the step goes {'up' if g.after > g.before else 'down'} but "
                             f"step_levels={step_levels} says the opposite (the gain is positive; "
                             "or the record starts mid-motion: it must start at rest before the "
                             "step, else pass the timeline)")
    else:
        if timeline.n_events == 0:
            raise ValueError("timeline has no events: a response at rest identifies nothing")
        if not timeline.times[0] < t[-1]:
            raise ValueError(f"the timeline's first event at {timeline.times[0]:g} s is after the "
                             f"data's last sample at {t[-1]:g} s: are they on one clock?")
        moves = split_moves(timeline, move_gap_s)
        fn, zeta, psi, offset = grid_guess(t, y, timeline, moves)
        lo, hi = timeline.min_level, timeline.max_level
        if len(moves) > 1:
            fraction = Plant.large_stroke_fraction  # the §3.2.2 rule's default threshold
            kinds = {abs(m.final_level - m.initial_level) >= fraction * Plant.units_per_actuator
                     for m in moves}
            large = len(kinds) == 2  # both classes of move measured: fit both frequencies
            rest = tuple(sorted(({m.final_level for m in moves} | {timeline.initial_level}) - {0}))
    x0 = [fn, zeta]
    if order == 3:
        names.append("time_constant_s")
        x0.append(0.05 / fn)
        lows.append(0.0)
        highs.append(np.inf)
    if large:
        names.append("large_stroke_frequency_hz")
        x0.append(fn)
        lows.append(FREQUENCY_RANGE_HZ[0])
        highs.append(FREQUENCY_RANGE_HZ[1])
    if rest:
        names += [_angle_name(p) for p in rest]
        x0 += [psi * p for p in rest]
        lows += [-np.inf] * len(rest)
        highs += [np.inf] * len(rest)
    else:
        names.append("gain_deg_per_level")
        x0.append(psi)
        lows.append(0.0)
        highs.append(np.inf)
    names.append("offset_deg")
    x0.append(offset)
    lows.append(-np.inf)
    highs.append(np.inf)
    if timeline is None:
        names.append("start_time_s")
        x0.append(g.start - (0.05 / fn if order == 3 else 0.0))
        lows.append(-np.inf)
        highs.append(np.inf)
    layout = _Layout(tuple(names), order, timeline, step_levels, rest, large)
    if t.size <= len(names):
        raise ValueError(f"{t.size} samples cannot fit {len(names)} parameters")

    def residuals(x: np.ndarray) -> np.ndarray:
        command = layout.command(x)
        plant = layout.plant(x, lo, hi)
        return predict(plant, command, moves or (command,), layout.value(x, "offset_deg"), t) - y

    x0 = np.clip(np.array(x0, dtype=float), np.nextafter(lows, np.inf), np.nextafter(highs, -np.inf))
    solution = least_squares(residuals, x0, bounds=(lows, highs), jac="2-point", x_scale="jac",
                             xtol=1e-10, ftol=1e-10, gtol=1e-10, max_nfev=2000)
    x = solution.x
    dof = t.size - len(names)
    r = solution.fun
    s2 = float(r @ r) / dof
    norms = np.linalg.norm(solution.jac, axis=0)   # columns scaled to 1: rank by direction
    scale = np.where(norms > 0, norms, 1.0)
    _, sv, vt = np.linalg.svd(solution.jac / scale, full_matrices=False)
    keep = sv > sv[0] * 1e-10
    cov = (vt[keep].T / sv[keep] ** 2) @ vt[keep] * s2 / np.outer(scale, scale)
    se = np.sqrt(np.maximum(np.diag(cov), 0.0))
    # a parameter the data do not determine (no effect, or only in a combination with others,
    # e.g. τ held at the plant's range) has no finite interval, not the pseudo-inverse's 0
    se[(norms == 0) | np.any(np.abs(vt[~keep]) > 1e-6, axis=0)] = np.inf
    quantile = float(student.ppf(0.5 + confidence / 2, dof))
    plant = layout.plant(x, lo, hi)
    estimates = x.copy()
    if order == 3:  # the reported τ (kept inside the plant's range) is the interval's centre
        estimates[names.index("time_constant_s")] = plant.time_constant_s
    intervals = {n: (float(v - quantile * e), float(v + quantile * e))
                 for n, v, e in zip(names, estimates, se, strict=True)}
    errors = {n: float(e) for n, e in zip(names, se, strict=True)}
    if rest:  # Ψ reported = angle of the farthest rest level / that level (linear in x)
        top = max(rest, key=abs)
        k = names.index(_angle_name(top))
        errors["gain_deg_per_level"] = float(se[k] / abs(top))
        value = plant.degrees_per_level
        intervals["gain_deg_per_level"] = (value - quantile * errors["gain_deg_per_level"],
                                           value + quantile * errors["gain_deg_per_level"])
    _refuse_misfit(float(np.sqrt(np.mean(r**2))), y, order, timeline)
    command = layout.command(x)
    frozen_t, frozen_y = t.copy(), y.copy()
    frozen_t.setflags(write=False)
    frozen_y.setflags(write=False)
    return Identification(
        plant=plant.replace(name=f"identified {order}{'nd' if order == 2 else 'rd'} order"),
        natural_frequency_hz=plant.natural_frequency_hz,
        damping_ratio=plant.damping_ratio,
        gain_deg_per_level=plant.degrees_per_level,
        time_constant_s=plant.time_constant_s,
        large_stroke_frequency_hz=plant.large_stroke_frequency_hz,
        offset_deg=layout.value(x, "offset_deg"),
        start_time_s=None if timeline is not None else layout.value(x, "start_time_s"),
        intervals=MappingProxyType(intervals),
        standard_errors=MappingProxyType(errors),
        residual_rms_deg=float(np.sqrt(np.mean(r**2))),
        timeline=command,
        times=frozen_t,
        angles=frozen_y,
        degrees_of_freedom=dof,
        confidence=confidence,
        move_gap_s=move_gap_s,
    )
