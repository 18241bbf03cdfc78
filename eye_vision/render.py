"""Physically rendered frames: the ground truth for tests, demos and benchmarks.

A frame is the scene seen through the rotating pinhole camera.  The scene is a planar
image seen at angle 0 with the same focal length, its centre ``((w−1)/2, (h−1)/2)`` on
the optical axis; a frame taken at ``(pan, tilt)`` samples it through the rotation
homography (eq 28), warped with OpenCV.  A blurry frame is the average of such views at
many instants of the *true* simulated motion during the exposure — the sensor integrates
light over time — which is a code path independent of the PSF builder (no kernels, no
small-angle shift model): it is what the PSF model is tested against.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from eye_vision.camera import Camera
from qcontrol.plant import Plant
from qcontrol.simulate import Command, Response
from qcontrol.timeline import Exposure

__all__ = ["SensorNoise", "render_blurred", "render_view", "sub_exposure_angles"]

_INTERPOLATION = {"linear": cv2.INTER_LINEAR, "cubic": cv2.INTER_CUBIC}


@dataclass(frozen=True)
class SensorNoise:
    """Shot + read noise and 8-bit quantisation of a simulated sensor.

    Parameters
    ----------
    full_well : float
        Photo-electrons at full scale (white); shot noise is Poisson in electrons.
    read_noise : float
        Standard deviation of the Gaussian read noise, electrons.
    quantize : bool
        Round to 8 bits (256 levels over the full scale).

    Examples
    --------
    >>> from eye_vision import SensorNoise
    >>> SensorNoise(full_well=2000.0, read_noise=5.0).quantize
    True
    """

    full_well: float = 4000.0
    read_noise: float = 4.0
    quantize: bool = True

    def __post_init__(self) -> None:
        if not (math.isfinite(self.full_well) and self.full_well > 0):
            raise ValueError(f"full_well={self.full_well!r} must be a positive number of electrons")
        if not (math.isfinite(self.read_noise) and self.read_noise >= 0):
            raise ValueError(f"read_noise={self.read_noise!r} must be >= 0 electrons")

    def apply(self, image: np.ndarray, full_scale: float, rng: np.random.Generator) -> np.ndarray:
        """Noisy copy of ``image`` (float, ``0..full_scale``), clipped to the full scale.

        Examples
        --------
        >>> import numpy as np
        >>> from eye_vision import SensorNoise
        >>> grey = np.full((100, 100), 128.0)
        >>> noisy = SensorNoise(full_well=1000.0, read_noise=0.0).apply(grey, 255.0, np.random.default_rng(0))
        >>> round(float(noisy.std()), 0)      # shot noise: sqrt(502 e-) / 1000 e- * 255 DN
        6.0
        """
        electrons = np.clip(image, 0, full_scale) * (self.full_well / full_scale)
        noisy = rng.poisson(electrons).astype(float) + rng.normal(0.0, self.read_noise, image.shape)
        out = np.clip(noisy * (full_scale / self.full_well), 0, full_scale)
        if self.quantize:
            out = np.round(out * (255.0 / full_scale)) * (full_scale / 255.0)
        return out


def _scene_homography(scene_shape: tuple[int, ...], camera: Camera, pan_deg: float,
                      tilt_deg: float) -> np.ndarray:
    """Frame pixel -> scene pixel: ``T · C R C⁻¹`` (eq 28, then the scene's own centre)."""
    col, row = camera.principal_point
    shift = np.array([[1.0, 0.0, (scene_shape[1] - 1) / 2.0 - col],
                      [0.0, 1.0, (scene_shape[0] - 1) / 2.0 - row], [0.0, 0.0, 1.0]])
    return shift @ camera.homography(pan_deg, tilt_deg)


def _check_scene(scene: np.ndarray) -> np.ndarray:
    scene = np.asarray(scene)
    if scene.ndim not in (2, 3) or (scene.ndim == 3 and scene.shape[2] not in (1, 3, 4)):
        raise ValueError(f"scene shape {scene.shape} must be (rows, cols) or (rows, cols, 1|3|4)")
    if scene.dtype not in (np.uint8, np.uint16, np.float32, np.float64):
        raise TypeError(f"scene dtype {scene.dtype} must be uint8, uint16, float32 or float64")
    if scene.size == 0:
        raise ValueError(f"scene shape {scene.shape} must not be empty")
    if scene.dtype.kind == "f" and not np.all(np.isfinite(scene)):
        raise ValueError("scene contains NaN or infinite values")
    return scene


def _warp(scene: np.ndarray, camera: Camera, pan_deg: float, tilt_deg: float,
          interpolation: str) -> np.ndarray:
    if not (np.isfinite(pan_deg) and np.isfinite(tilt_deg)):
        raise ValueError(f"pan_deg={pan_deg!r}, tilt_deg={tilt_deg!r} must be finite")
    matrix = _scene_homography(scene.shape, camera, pan_deg, tilt_deg)
    corners = np.array([[0.0, camera.width - 1.0, 0.0, camera.width - 1.0],
                        [0.0, 0.0, camera.height - 1.0, camera.height - 1.0], [1.0, 1.0, 1.0, 1.0]])
    if np.any((matrix @ corners)[2] <= 0):   # a corner's ray misses the plane (behind the camera)
        raise ValueError(f"pan_deg={pan_deg!r}, tilt_deg={tilt_deg!r}: the frame's field of view "
                         "reaches 90 deg or more off the scene plane's axis, so part of the view "
                         "does not see the scene")
    flags = _INTERPOLATION[interpolation] | cv2.WARP_INVERSE_MAP
    out = cv2.warpPerspective(scene, matrix, (camera.width, camera.height), flags=flags,
                              borderMode=cv2.BORDER_REFLECT)
    return out.reshape((camera.height, camera.width) + scene.shape[2:])


def render_view(scene: np.ndarray, camera: Camera, pan_deg: float = 0.0, tilt_deg: float = 0.0, *,
                interpolation: str = "linear") -> np.ndarray:
    """Sharp frame seen at absolute angles ``(pan_deg, tilt_deg)``.

    Parameters
    ----------
    scene : ndarray, (rows, cols[, channels])
        The planar scene (larger than the frame, or the borders reflect it).
    camera : Camera
        The frame's size and focal length (also the scene's focal length).
    pan_deg, tilt_deg : float
        Camera orientation.
    interpolation : {"linear", "cubic"}
        OpenCV resampling.

    Returns
    -------
    ndarray, (camera.height, camera.width[, channels]), the scene's dtype.

    Examples
    --------
    >>> import numpy as np, eye_vision as ev
    >>> scene = np.zeros((200, 300)); scene[:, 160:] = 1.0     # an edge right of the centre
    >>> cam = ev.Camera(64, 48, 100.0)
    >>> a, b = ev.render_view(scene, cam), ev.render_view(scene, cam, pan_deg=5.0)
    >>> int(np.argmax(a[24] > 0.5)), int(np.argmax(b[24] > 0.5))   # panning right moves it left
    (42, 33)
    """
    scene = _check_scene(scene)
    if interpolation not in _INTERPOLATION:
        raise ValueError(f"interpolation={interpolation!r} must be one of {sorted(_INTERPOLATION)}")
    return _warp(scene, camera, float(pan_deg), float(tilt_deg), interpolation)


def sub_exposure_angles(plant: Plant, timeline: Command, exposure: Exposure | tuple[float, float],
                        *, axis: str = "pan", samples: int = 256):
    """The renderer's instants and true angles: midpoints of ``samples`` equal sub-intervals.

    Returns ``(times, pan_deg, tilt_deg)`` arrays (the renderer averages one view per instant).

    Examples
    --------
    >>> import qcontrol as qc, eye_vision as ev
    >>> t, pan, tilt = ev.sub_exposure_angles(qc.Plant.thesis(), qc.Timeline.step(0, 4), (0.0, 0.01),
    ...                                       samples=4)
    >>> t.round(5).tolist(), bool(pan[-1] > pan[0]), float(tilt.max())
    ([0.00125, 0.00375, 0.00625, 0.00875], True, 0.0)
    """
    window = exposure if isinstance(exposure, Exposure) else Exposure(*exposure)
    if axis not in ("pan", "tilt"):
        raise ValueError(f"axis={axis!r} must be 'pan' or 'tilt'")
    if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or samples < 1:
        raise ValueError(f"samples={samples!r} must be a positive integer")
    times = window.start + (np.arange(samples) + 0.5) * (window.duration / samples)
    angles = Response(plant, timeline).angle(times)
    zeros = np.zeros_like(angles)
    return (times, angles, zeros) if axis == "pan" else (times, zeros, angles)


_MAX_DEFAULT_SAMPLES = 4096   # views the default may average (a VGA frame: ~4 s); more is an error


def _default_samples(pan: np.ndarray, tilt: np.ndarray, camera: Camera) -> int:
    """Enough instants that consecutive views differ by <= 0.1 px at the image centre; never
    silently fewer: a motion needing more than the limit is refused, naming what it needs."""
    rows, cols = camera.content_shift_px(pan, tilt)
    step = float(max(np.max(np.abs(np.diff(rows)), initial=0), np.max(np.abs(np.diff(cols)), initial=0)))
    needed = max(math.ceil(step * pan.size / 0.1), 16)
    if needed > _MAX_DEFAULT_SAMPLES:
        extent = float(max(np.ptp(rows), np.ptp(cols)))
        raise ValueError(f"samples=None: the {extent:.4g} px blur needs {needed} views for <= 0.1 px between "
                         f"them, more than the default's limit of {_MAX_DEFAULT_SAMPLES}; pass samples= "
                         "explicitly (fewer views average coarser steps), or check the focal length and "
                         "the exposure")
    return needed


def render_blurred(
    scene: np.ndarray,
    camera: Camera,
    plant: Plant,
    timeline: Command,
    exposure: Exposure | tuple[float, float],
    *,
    axis: str = "pan",
    samples: int | None = None,
    noise: SensorNoise | None = None,
    seed: int | np.random.Generator | None = None,
    interpolation: str = "linear",
) -> np.ndarray:
    """Frame integrated over ``exposure`` while the camera follows the true motion.

    Parameters
    ----------
    scene : ndarray
        The planar scene (see :func:`render_view`).
    camera : Camera
        Frame geometry.
    plant, timeline
        The *true* dynamics and command (a PSF may assume another plant).
    exposure : Exposure or (start, end)
        Window in seconds.
    axis : {"pan", "tilt"}
        The rotation the mechanism produces.
    samples : int or None
        Views averaged (midpoints of equal sub-intervals, :func:`sub_exposure_angles`);
        ``None`` picks enough for <= 0.1 px between views.
    noise : SensorNoise or None
        Shot + read noise and quantisation (``None``: the exact average).
    seed : int, Generator or None
        Seeds the noise.
    interpolation : {"linear", "cubic"}
        OpenCV resampling of each view.

    Returns
    -------
    ndarray, (camera.height, camera.width[, channels]), the scene's dtype (rounded for integers).
    The matching sharp ground truth is ``render_view(scene, camera, angle at exposure start)``.

    Examples
    --------
    >>> import numpy as np, qcontrol as qc, eye_vision as ev
    >>> scene = np.zeros((200, 300), np.float32); scene[:, 150:] = 1.0
    >>> cam, plant = ev.Camera(64, 48, 100.0), qc.Plant.thesis()
    >>> blurry = ev.render_blurred(scene, cam, plant, qc.Timeline.step(0, 4), (0.0, 0.03))
    >>> blurry.shape, blurry.dtype, 0.0 < float(blurry[24, 28]) < 1.0   # the edge is smeared
    ((48, 64), dtype('float32'), True)
    """
    scene = _check_scene(scene)
    if interpolation not in _INTERPOLATION:
        raise ValueError(f"interpolation={interpolation!r} must be one of {sorted(_INTERPOLATION)}")
    if noise is not None and not isinstance(noise, SensorNoise):
        raise TypeError(f"noise={type(noise).__name__} must be a SensorNoise or None")
    if samples is None:
        _, pan, tilt = sub_exposure_angles(plant, timeline, exposure, axis=axis, samples=64)
        samples = _default_samples(pan, tilt, camera)
    _, pan, tilt = sub_exposure_angles(plant, timeline, exposure, axis=axis, samples=samples)
    work = scene.astype(np.float32)
    total = np.zeros((camera.height, camera.width) + scene.shape[2:], dtype=np.float64)
    for p, t in zip(pan.tolist(), tilt.tolist(), strict=True):
        total += _warp(work, camera, p, t, interpolation)
    image = total / len(pan)
    integer = np.issubdtype(scene.dtype, np.integer)
    full_scale = float(np.iinfo(scene.dtype).max) if integer else max(float(np.max(scene)), 1.0)
    if noise is not None:
        image = noise.apply(image, full_scale, np.random.default_rng(seed))
    if integer:
        return np.clip(np.round(image), 0, full_scale).astype(scene.dtype)
    return image.astype(scene.dtype)
