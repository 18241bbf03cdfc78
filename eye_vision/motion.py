"""Camera motion predicted from a command timeline during one exposure (eq 2 + eq 20).

This is the bridge between ``qcontrol`` and the vision side: the angle trajectory is
the exact simulated response of the plant to the timeline (no sensor, no image
analysis); the pixel path follows the geometry convention of :mod:`eye_vision.camera`.

Sampling follows the motion: the window ``[start, end]`` (both ends included) is cut
into equal time steps, as many as it takes for the content to move at most
``max_step_px`` pixels per step at the fastest point of the window, and every sample
carries its trapezoid-rule share of the exposure time (the dwell-time weights of
eqs 8–10).  A long, slow exposure thus costs no more samples than its motion needs,
and a short, fast one is resolved finely.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from eye_vision.camera import Camera
from qcontrol.plant import Plant
from qcontrol.simulate import Command, Response
from qcontrol.timeline import Exposure

__all__ = ["ExposurePath", "exposure_path"]

_PROBES = 64            # coarse probes per window (plus the switch instants) to find the peak speed
_MAX_SAMPLES = 200_000  # a guard: 200 000 samples resolve 4 000 px of motion at the default 0.02 px


def _frozen(values) -> np.ndarray:
    array = np.array(values, dtype=float)
    array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False)
class ExposurePath:
    """Sampled camera motion in one exposure (read-only arrays).

    Attributes
    ----------
    times : ndarray
        Sample instants in seconds, uniformly spaced, ``times[0]`` = window start and
        ``times[-1]`` = window end.
    weights : ndarray
        Share of the exposure time each sample stands for (trapezoid rule), sums to 1.
    pan_deg, tilt_deg : ndarray
        Camera angles at each sample.
    shift_rows, shift_cols : ndarray
        Content shift in pixels at the frame centre relative to the exposure start,
        ``−f tan(θ − θ₀)`` (eq 20 with the rotation since the start).
    axis : {"pan", "tilt", "both"}
        Which angles move (``"both"`` after :meth:`combine`).

    Examples
    --------
    >>> import qcontrol as qc, eye_vision as ev
    >>> p, cam = qc.Plant.thesis(), ev.Camera(640, 480, 554.3)
    >>> moving = ev.exposure_path(p, qc.Timeline.step(0, 4), (0.0, 0.01), cam)
    >>> still = ev.exposure_path(p, qc.saccade(p, 0, 4), (0.05, 0.06), cam)
    >>> [round(v, 3) for v in moving.extent_px], [round(v, 3) for v in still.extent_px]  # (rows, cols)
    ([0.0, 8.491], [0.0, 0.0])
    >>> float(moving.times[0]), float(moving.times[-1]), round(float(moving.weights.sum()), 12)
    (0.0, 0.01, 1.0)
    """

    times: np.ndarray
    weights: np.ndarray
    pan_deg: np.ndarray
    tilt_deg: np.ndarray
    shift_rows: np.ndarray
    shift_cols: np.ndarray
    axis: str = "pan"

    def __post_init__(self) -> None:
        n = np.asarray(self.times).size
        for name in ("times", "weights", "pan_deg", "tilt_deg", "shift_rows", "shift_cols"):
            value = _frozen(getattr(self, name)).reshape(-1)
            if value.size != n:
                raise ValueError(f"{name} has {value.size} samples, times has {n}")
            if not np.all(np.isfinite(value)):
                raise ValueError(f"{name} must be finite")
            value.setflags(write=False)
            object.__setattr__(self, name, value)
        if self.axis not in ("pan", "tilt", "both"):
            raise ValueError(f"axis={self.axis!r} must be 'pan', 'tilt' or 'both'")

    @property
    def angles_deg(self) -> np.ndarray:
        """Angles of the moving axis (pan or tilt); a combined path has two, so it raises."""
        if self.axis == "both":
            raise ValueError("a combined path moves pan and tilt: use pan_deg / tilt_deg")
        return self.pan_deg if self.axis == "pan" else self.tilt_deg

    @property
    def extent_px(self) -> tuple[float, float]:
        """Peak-to-peak extent ``(rows, cols)`` of the path in pixels."""
        return (float(np.ptp(self.shift_rows)), float(np.ptp(self.shift_cols)))

    def combine(self, other: ExposurePath) -> ExposurePath:
        """Pan of one path with the tilt of another over the same window: a 2-D path.

        The two mechanisms move independently (for example one plant and timeline per
        axis); samples are merged (union of both time grids, each path linearly
        interpolated, which at their sub-pixel spacing is exact to well below 1e-3 px),
        and shifts add (eq 20 per axis).

        Examples
        --------
        >>> import qcontrol as qc, eye_vision as ev
        >>> p, cam = qc.Plant.thesis(), ev.Camera(640, 480, 554.3)
        >>> pan = ev.exposure_path(p, qc.Timeline.step(0, 4), (0.0, 0.01), cam)
        >>> tilt = ev.exposure_path(p, qc.Timeline.step(0, 2), (0.0, 0.01), cam, axis="tilt")
        >>> both = pan.combine(tilt)
        >>> both.axis, [round(v, 3) for v in both.extent_px]
        ('both', [4.245, 8.491])
        """
        if not isinstance(other, ExposurePath):
            raise TypeError(f"other={type(other).__name__} must be an ExposurePath")
        if {self.axis, other.axis} != {"pan", "tilt"}:
            raise ValueError(f"combine needs one pan and one tilt path, got {self.axis!r} and "
                             f"{other.axis!r} (two paths of one axis are one mechanism, not two)")
        if not (math.isclose(self.times[0], other.times[0], abs_tol=1e-12)
                and math.isclose(self.times[-1], other.times[-1], abs_tol=1e-12)):
            raise ValueError(f"other covers [{other.times[0]}, {other.times[-1]}] s, this path "
                             f"[{self.times[0]}, {self.times[-1]}] s: windows must match")
        times = np.union1d(self.times, other.times)
        times = times[np.concatenate(([True], np.diff(times) > 1e-15))]
        a, b = self, other

        def merged(name: str) -> np.ndarray:
            return (np.interp(times, a.times, getattr(a, name))
                    + np.interp(times, b.times, getattr(b, name)))

        return ExposurePath(times, _trapezoid_weights(times), merged("pan_deg"), merged("tilt_deg"),
                            merged("shift_rows"), merged("shift_cols"), axis="both")


def _trapezoid_weights(times: np.ndarray) -> np.ndarray:
    """Dwell-time share of each sample (trapezoid rule over ``[times[0], times[-1]]``)."""
    if times.size == 1:
        return np.ones(1)
    gaps = np.diff(times)
    weights = np.zeros(times.size)
    weights[:-1] += gaps / 2
    weights[1:] += gaps / 2
    return weights / weights.sum()


def _sample_count(response: Response, window: Exposure, camera: Camera, max_step_px: float) -> int:
    """Steps so that no step moves the content more than ``max_step_px`` (from the peak speed)."""
    probes = np.linspace(window.start, window.end, _PROBES + 1)
    inside = response.breakpoints[(response.breakpoints > window.start)
                                  & (response.breakpoints < window.end)]
    probes = np.union1d(probes, inside)
    # the fastest motion follows a switch within about one period: probe that stretch densely
    # after every switch that reaches into the window (a long window's coarse probes alone
    # would miss the whole move and under-sample it)
    try:
        period = float(response.plant.period)
    except (ValueError, AttributeError, ZeroDivisionError):   # no oscillatory mode: the window's probes
        period = math.nan
    if math.isfinite(period) and period > 0:
        dense = np.linspace(0.0, 1.5 * period, _PROBES + 1)
        for switch in response.breakpoints[(response.breakpoints < window.end)
                                           & (response.breakpoints + 1.5 * period > window.start)]:
            extra = switch + dense
            probes = np.union1d(probes, extra[(extra > window.start) & (extra < window.end)])
    angles = np.radians(response.angle(probes))
    rates = np.abs(np.radians(response.velocity(probes))) / np.cos(angles) ** 2  # d/dt tan θ
    peak_px_per_s = camera.focal_length_px * float(np.max(rates))
    needed = peak_px_per_s * window.duration / max_step_px
    if not needed <= _MAX_SAMPLES:   # never truncated: fewer samples would not resolve the motion
        shift = camera.focal_length_px * np.abs(np.tan(angles - angles[0]))
        raise ValueError(
            f"exposure [{window.start:g}, {window.end:g}] s needs {needed:.3g} samples (content at up to "
            f"{peak_px_per_s:.3g} px/s, at least {float(shift.max()):.3g} px of blur, sampled every "
            f"max_step_px={max_step_px:g} px), more than the limit of {_MAX_SAMPLES}: shorten the "
            "exposure, or raise max_step_px")
    return max(math.ceil(needed), 1) + 1


def exposure_path(
    plant: Plant,
    command: Command,
    exposure: Exposure | tuple[float, float],
    camera: Camera,
    *,
    axis: str = "pan",
    samples: int | None = None,
    max_step_px: float = 0.02,
) -> ExposurePath:
    """Predict where scene content moves during ``exposure``.

    Parameters
    ----------
    plant, command
        The model and the timeline driving it (angles via :class:`qcontrol.Response`).
    exposure : Exposure or (start, end)
        Window in seconds.
    camera : Camera
        Pinhole model converting angles to pixels.
    axis : {"pan", "tilt"}
        Which rotation the mechanism's single degree of freedom produces.
    samples : int or None
        Number of samples including both window ends; ``None`` picks it from the motion
        so that consecutive samples are at most ``max_step_px`` apart.  Sampling is never
        truncated: a window whose motion needs more than 200 000 samples (a 1e9 s window,
        an absurd focal length) is refused with a ``ValueError`` saying what it needs.
    max_step_px : float
        Largest content motion between two samples when ``samples`` is ``None``.

    Examples
    --------
    >>> import qcontrol as qc, eye_vision as ev
    >>> plant = qc.Plant.thesis()
    >>> path = ev.exposure_path(plant, qc.Timeline.step(0, 4), (0.0, 0.01), ev.Camera(640, 480, 554.3))
    >>> bool(path.shift_cols[-1] < 0)  # positive pan: content moves toward lower columns
    True
    >>> path.times.size   # peak 1490 px/s over 10 ms at <= 0.02 px per step, plus the end
    748
    """
    window = exposure if isinstance(exposure, Exposure) else Exposure(*exposure)
    if axis not in ("pan", "tilt"):
        raise ValueError(f"axis={axis!r} must be 'pan' or 'tilt'")
    if not (isinstance(max_step_px, (int, float)) and math.isfinite(max_step_px) and max_step_px > 0):
        raise ValueError(f"max_step_px={max_step_px!r} must be a positive number of pixels")
    response = Response(plant, command)
    if samples is None:
        samples = _sample_count(response, window, camera, max_step_px)
    elif isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or samples < 2:
        raise ValueError(f"samples={samples!r} must be an integer >= 2 (both window ends)")
    t = np.linspace(window.start, window.end, int(samples))
    angles = response.angle(t)
    zeros = np.zeros_like(angles)
    pan, tilt = (angles, zeros) if axis == "pan" else (zeros, angles)
    # eq 20 with θ the rotation since the exposure start (t[0] is the start itself): the
    # frame-centre content moves by f tan(θ − θ₀), not f (tan θ − tan θ₀)
    rows, cols = camera.content_shift_px(pan - pan[0], tilt - tilt[0])
    return ExposurePath(t, _trapezoid_weights(t), pan, tilt, rows + 0.0, cols + 0.0, axis=axis)
