"""Camera motion predicted from a command timeline during one exposure (eq 2 + eq 20).

This is the bridge between ``qcontrol`` and the vision side: the angle trajectory is
the exact simulated response of the plant to the timeline (no sensor, no image
analysis); the pixel path follows the geometry convention of :mod:`eye_vision.camera`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from eye_vision.camera import Camera
from qcontrol.plant import Plant
from qcontrol.simulate import Command, Response
from qcontrol.timeline import Exposure

__all__ = ["ExposurePath", "exposure_path"]


@dataclass(frozen=True, eq=False)
class ExposurePath:
    """Sampled camera motion in one exposure.

    Attributes
    ----------
    times : ndarray
        Sample instants in seconds, uniformly spaced over the window.
    angles_deg : ndarray
        Mechanism angle at each sample.
    shift_rows, shift_cols : ndarray
        Content shift in pixels relative to the exposure start (eq 20).

    Examples
    --------
    >>> import qcontrol as qc, eye_vision as ev
    >>> p, cam = qc.Plant.thesis(), ev.Camera(640, 480, 554.3)
    >>> moving = ev.exposure_path(p, qc.Timeline.step(0, 4), (0.0, 0.01), cam, samples=100)
    >>> still = ev.exposure_path(p, qc.saccade(p, 0, 4), (0.05, 0.06), cam, samples=100)
    >>> [round(v, 3) for v in moving.extent_px], [round(v, 3) for v in still.extent_px]  # (rows, cols)
    ([0.0, 8.416], [0.0, 0.0])
    """

    times: np.ndarray
    angles_deg: np.ndarray
    shift_rows: np.ndarray
    shift_cols: np.ndarray

    @property
    def extent_px(self) -> tuple[float, float]:
        """Peak-to-peak extent ``(rows, cols)`` of the path in pixels."""
        return (float(np.ptp(self.shift_rows)), float(np.ptp(self.shift_cols)))


def exposure_path(
    plant: Plant,
    command: Command,
    exposure: Exposure | tuple[float, float],
    camera: Camera,
    *,
    axis: str = "pan",
    samples: int = 1000,
) -> ExposurePath:
    """Predict where scene content moves during ``exposure``.

    Parameters
    ----------
    plant, command
        The model and the timeline driving it.
    exposure : Exposure or (start, end)
        Window in seconds.
    camera : Camera
        Pinhole model converting angles to pixels.
    axis : {"pan", "tilt"}
        Which rotation the mechanism's single degree of freedom produces.
    samples : int
        Number of uniformly spaced samples (midpoints of equal sub-intervals).

    Examples
    --------
    >>> import qcontrol as qc, eye_vision as ev
    >>> plant = qc.Plant.thesis()
    >>> path = ev.exposure_path(plant, qc.Timeline.step(0, 4), (0.0, 0.01), ev.Camera(640, 480, 554.3))
    >>> bool(path.shift_cols[-1] < 0)  # positive pan: content moves toward lower columns
    True
    """
    window = exposure if isinstance(exposure, Exposure) else Exposure(*exposure)
    if axis not in ("pan", "tilt"):
        raise ValueError(f"axis={axis!r} must be 'pan' or 'tilt'")
    if samples < 1:
        raise ValueError(f"samples={samples!r} must be >= 1")
    t = window.start + (np.arange(samples) + 0.5) * window.duration / samples
    angles = Response(plant, command).angle(t)
    start_angle = float(Response(plant, command).angle(window.start))
    pan = angles if axis == "pan" else np.zeros_like(angles)
    tilt = angles if axis == "tilt" else np.zeros_like(angles)
    rows, cols = camera.content_shift_px(pan, tilt)
    rows0, cols0 = camera.content_shift_px(start_angle if axis == "pan" else 0.0,
                                           start_angle if axis == "tilt" else 0.0)
    return ExposurePath(t, angles, rows - rows0, cols - cols0)
