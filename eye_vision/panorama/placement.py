"""Where each frame goes: its camera orientation, from given angles or from the model.

A frame deblurred with a PSF centred on its exposure start is the view at the *start*
angle (§4.2.2); a frame left blurry is best placed at the centre of gravity of its PSF
(eqs 30–32), the time-average of the content shift during the exposure.  Both come from
the simulated response of the plant to the command (no image analysis).

Eq 31 writes ``θ̄ = arctan(K_cog / (f s)) + θ₀``; the PSF measures the frame-centre
content shift since the exposure start, ``−f tan(θ − θ₀)`` (eq 20 with the rotation since
the start, :func:`eye_vision.exposure_path`), so here ``θ̄ = θ₀ + arctan(−K_cog / f)``:
eq 31 with the image-plane sign, exact for that kernel and, as a pure rotation must be,
independent of ``θ₀`` (``arctan(tan θ₀ − K_cog / f)`` would be right only for a shift
``−f (tan θ − tan θ₀)``; 25° off axis it misplaces a 5° blur by 0.6°).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from eye_vision.camera import Camera
from qcontrol.plant import Plant
from qcontrol.simulate import Command, Response
from qcontrol.timeline import Exposure

__all__ = ["ANCHORS", "Placement", "placements_from_angles", "placements_from_model"]

ANCHORS = ("start", "centroid")


@dataclass(frozen=True)
class Placement:
    """Camera orientation a frame is projected from.

    Attributes
    ----------
    pan_deg, tilt_deg : float
        Orientation ``R = R_pan · R_tilt`` (:meth:`eye_vision.Camera.rotation`).
    source : str
        ``"given"`` (an angle list), ``"start"`` (model angle at the exposure start),
        ``"centroid"`` (PSF centre of gravity, eqs 30–32) or ``"refined"`` (corrected by
        image registration).

    Examples
    --------
    >>> from eye_vision.panorama import Placement
    >>> p = Placement(1.5, -0.5)
    >>> p.source, p.moved(0.25).pan_deg, p.moved(0.25).source
    ('given', 1.75, 'refined')
    """

    pan_deg: float
    tilt_deg: float = 0.0
    source: str = "given"

    def __post_init__(self) -> None:
        for name in ("pan_deg", "tilt_deg"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)) \
                    or not math.isfinite(value):
                raise ValueError(f"{name}={value!r} must be a finite number of degrees")
            object.__setattr__(self, name, float(value))

    def rotation(self) -> np.ndarray:
        """Camera-to-world rotation of this orientation (eq 29).

        Examples
        --------
        >>> import numpy as np
        >>> from eye_vision.panorama import Placement
        >>> np.round(Placement(90.0).rotation() @ [0, 0, 1], 6).tolist()   # optical axis -> +x
        [1.0, 0.0, 0.0]
        """
        return Camera.rotation(self.pan_deg, self.tilt_deg)

    def moved(self, d_pan_deg: float = 0.0, d_tilt_deg: float = 0.0) -> Placement:
        """This orientation corrected by ``(d_pan_deg, d_tilt_deg)``; source ``"refined"``.

        Examples
        --------
        >>> from eye_vision.panorama import Placement
        >>> Placement(2.0, 1.0, "start").moved(-0.5, 0.25)
        Placement(pan_deg=1.5, tilt_deg=1.25, source='refined')
        """
        return Placement(self.pan_deg + d_pan_deg, self.tilt_deg + d_tilt_deg, "refined")


def placements_from_angles(angles: Sequence[Sequence[float]] | np.ndarray) -> tuple[Placement, ...]:
    """Placements from a list of ``(pan_deg, tilt_deg)`` pairs (or bare pan angles).

    Examples
    --------
    >>> from eye_vision.panorama import placements_from_angles
    >>> [(p.pan_deg, p.tilt_deg) for p in placements_from_angles([(0, 0), (2.5, 1.0)])]
    [(0.0, 0.0), (2.5, 1.0)]
    >>> [p.pan_deg for p in placements_from_angles([0.0, 1.0])]     # pan only
    [0.0, 1.0]
    """
    try:
        array = np.asarray(angles, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"angles must be numbers, (pan, tilt) pairs in degrees: {exc}") from None
    if array.ndim == 1:
        array = np.stack([array, np.zeros_like(array)], axis=1)
    if array.ndim != 2 or array.shape[1] != 2 or array.shape[0] == 0:
        raise ValueError(f"angles shape {np.shape(angles)} must be (n_frames, 2) pairs "
                         f"(pan_deg, tilt_deg) or (n_frames,) pan angles, n_frames >= 1")
    if not np.all(np.isfinite(array)):
        raise ValueError("angles must be finite (degrees)")
    return tuple(Placement(float(p), float(t), "given") for p, t in array)


def _windows(exposures: Sequence[Exposure | tuple[float, float]]) -> list[Exposure]:
    return [e if isinstance(e, Exposure) else Exposure(*e) for e in exposures]


def _oriented(axis: str, angle: float, source: str) -> Placement:
    return Placement(angle, 0.0, source) if axis == "pan" else Placement(0.0, angle, source)


def placements_from_model(
    plant: Plant,
    timeline: Command,
    exposures: Sequence[Exposure | tuple[float, float]],
    camera: Camera,
    *,
    anchor: str = "start",
    axis: str = "pan",
) -> tuple[Placement, ...]:
    """Predicted orientation of every exposure (eqs 29–32), one per window.

    Parameters
    ----------
    plant, timeline
        The prediction model and the command driving it (angles via
        :class:`qcontrol.simulate.Response`, which applies the plant-per-move rule).
    exposures : sequence of Exposure or (start, end)
        One window per frame, in frame order.
    camera : Camera
        Converts the PSF's pixel centroid back to an angle.
    anchor : {"start", "centroid"}
        ``"start"`` for frames deblurred with a start-centred PSF; ``"centroid"`` for
        frames left blurry (eqs 30–32).
    axis : {"pan", "tilt"}
        The rotation the mechanism's degree of freedom produces.

    Examples
    --------
    >>> import qcontrol as qc, eye_vision as ev
    >>> from eye_vision.panorama import placements_from_model
    >>> plant, cam = qc.Plant.thesis(), ev.Camera(640, 480, 554.3)
    >>> tl = qc.Timeline.step(0, 4)
    >>> start, = placements_from_model(plant, tl, [(0.0, 0.01)], cam)
    >>> cog, = placements_from_model(plant, tl, [(0.0, 0.01)], cam, anchor="centroid")
    >>> start.pan_deg, 0.0 < cog.pan_deg < float(qc.simulate(plant, tl, 0.01))
    (0.0, True)
    """
    if anchor not in ANCHORS:
        raise ValueError(f"anchor={anchor!r} must be one of {ANCHORS}")
    if axis not in ("pan", "tilt"):
        raise ValueError(f"axis={axis!r} must be 'pan' or 'tilt'")
    windows = _windows(exposures)
    if not windows:
        raise ValueError("exposures is empty: one window per frame is needed")
    response = Response(plant, timeline)
    starts = [float(response.angle(w.start)) for w in windows]
    if anchor == "start":
        return tuple(_oriented(axis, a, "start") for a in starts)
    from eye_vision.psf import psf_centroid, psf_from_timeline

    f = camera.focal_length_px
    placed = []
    for window, theta0 in zip(windows, starts, strict=True):
        cog_rows, cog_cols = psf_centroid(psf_from_timeline(plant, timeline, window, camera, axis=axis))
        cog = cog_cols if axis == "pan" else cog_rows            # eq 30, along the moving axis
        # eqs 31–32: θ̄ = θ₀ + arctan(−K_cog / f), the kernel's shift being −f tan(θ − θ₀)
        theta = theta0 + math.degrees(math.atan(-cog / f))
        placed.append(_oriented(axis, theta, "centroid"))
    return tuple(placed)
