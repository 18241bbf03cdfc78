"""Set-up shared by the experiments: the thesis plant, a VGA camera, exposure windows,
every deblurring method on one frame, and pictures for the written figures."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np
from scipy.optimize import brentq

from eye_vision.camera import Camera
from eye_vision.deblur import METHODS, deblur
from eye_vision.image_files import as_uint8, kernel_picture
from qcontrol.simulate import Command, Response

__all__ = ["FrameStudy", "Progress", "as_uint8", "deblur_all", "mean_rate", "psf_picture", "study_frame",
           "vga_camera", "window_for_mean_rate"]

Progress = Callable[[str], None] | None

#: The methods of :func:`eye_vision.deblur` the experiments compare (whatever the package offers).
DEBLUR_METHODS = tuple(METHODS)


def vga_camera() -> Camera:
    """The experiments' camera: VGA, 60° horizontal field of view (f = 554.3 px, 9.67 px/deg).

    Examples
    --------
    >>> from eye_vision.experiments.common import vga_camera
    >>> round(vga_camera().pixels_per_degree(), 2)
    9.67
    """
    return Camera.from_field_of_view(640, 480, horizontal_fov_deg=60.0)


def mean_rate(plant, command: Command, window: tuple[float, float], *, samples: int = 4001) -> float:
    """Mean angular speed over ``window``: path length (total variation) / duration, deg/s.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from eye_vision.experiments.common import mean_rate
    >>> p = qc.Plant.thesis()
    >>> round(mean_rate(p, qc.saccade(p, 0, 2), (0.1, 0.2)), 6)     # at rest after the saccade
    0.0
    """
    t = np.linspace(window[0], window[1], samples)
    return float(np.abs(np.diff(Response(plant, command).angle(t))).sum() / (window[1] - window[0]))


def window_for_mean_rate(plant, command: Command, duration: float, rate_deg_s: float, *,
                         latest_start: float) -> tuple[float, float]:
    """The exposure ``(t0, t0 + duration)`` with the earliest ``t0`` in ``[0, latest_start]``
    whose :func:`mean_rate` equals ``rate_deg_s`` (§3.9's 32.5 deg/s), found by Brent's method.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from eye_vision.experiments.common import mean_rate, window_for_mean_rate
    >>> p = qc.Plant.thesis(); tl = qc.Timeline.step(0, 2)
    >>> w = window_for_mean_rate(p, tl, 1 / 30, 32.5, latest_start=0.03)
    >>> round(mean_rate(p, tl, w), 6)
    32.5
    """
    def excess(t0: float) -> float:
        return mean_rate(plant, command, (t0, t0 + duration)) - rate_deg_s

    grid = np.linspace(0.0, latest_start, 61)
    values = [excess(t) for t in grid]
    for a, b, fa, fb in zip(grid[:-1], grid[1:], values[:-1], values[1:], strict=True):
        if fa == 0.0:
            return (float(a), float(a) + duration)
        if fa * fb < 0:
            t0 = brentq(excess, a, b, xtol=1e-9)
            return (float(t0), float(t0) + duration)
    raise ValueError(f"no exposure of {duration} s starting in [0, {latest_start}] s has a mean rate of "
                     f"{rate_deg_s} deg/s for this command")


def psf_picture(kernel: np.ndarray, *, size: int = 168) -> np.ndarray:
    """A kernel enlarged (nearest neighbour) to about ``size`` pixels, peak white.

    Examples
    --------
    >>> import numpy as np
    >>> from eye_vision.experiments.common import psf_picture
    >>> psf_picture(np.eye(3) / 3, size=12).shape
    (12, 12)
    """
    return kernel_picture(kernel, zoom=max(1, size // max(kernel.shape)))


def deblur_all(blurry: np.ndarray, kernel: np.ndarray, *, methods: tuple[str, ...] = DEBLUR_METHODS,
               peer: bool = False, seed: int = 0) -> tuple[dict[str, np.ndarray], dict[str, float]]:
    """Every method of ``methods`` on ``blurry`` (+ scikit-image's ``unsupervised_wiener`` when
    ``peer``), returning ``({method: image}, {method: seconds})``; images keep ``blurry``'s dtype.

    ``unsupervised_wiener`` (Orieux et al. 2010) estimates its own regularisation by Gibbs
    sampling — the "no tuning" peer of §3.9; its circular boundary is left as scikit-image has it.

    Examples
    --------
    >>> import numpy as np
    >>> from eye_vision.experiments.common import deblur_all
    >>> frame = np.random.default_rng(0).integers(0, 256, (40, 50), dtype=np.uint8)
    >>> images, seconds = deblur_all(frame, np.full((1, 3), 1 / 3), peer=True)
    >>> sorted(images) == sorted(seconds), images["unsupervised_wiener"].dtype
    (True, dtype('uint8'))
    """
    from skimage.restoration import unsupervised_wiener

    images: dict[str, np.ndarray] = {}
    seconds: dict[str, float] = {}
    for method in methods:
        start = time.perf_counter()
        images[method] = deblur(blurry, kernel, method=method)
        seconds[method] = time.perf_counter() - start
    if peer:
        scale = 255.0 if blurry.dtype == np.uint8 else 1.0
        start = time.perf_counter()
        planes = blurry[..., None] if blurry.ndim == 2 else blurry
        out = np.stack([unsupervised_wiener(planes[..., c] / scale, kernel, rng=np.random.default_rng(seed))[0]
                        for c in range(planes.shape[2])], axis=-1)
        out = np.clip(out.reshape(blurry.shape), 0.0, 1.0) * scale
        images["unsupervised_wiener"] = np.rint(out).astype(blurry.dtype) if scale == 255.0 else \
            out.astype(blurry.dtype)
        seconds["unsupervised_wiener"] = time.perf_counter() - start
    return images, seconds


@dataclass(frozen=True, eq=False)
class FrameStudy:
    """One blurry frame, its ground truth, the timeline PSF and every method's result and scores
    (read-only arrays and mappings).

    Attributes
    ----------
    blurry, sharp : ndarray
        Rendered frame (true plant, homography) and the sharp view at the exposure start.
    kernel : ndarray
        PSF predicted from the timeline with the *assumed* plant.
    restored : dict of str -> ndarray
        Deblurred frames by method.
    seconds : dict of str -> float
        Deblurring time per method.
    psnr, ssim, difference, peak_gradient : dict of str -> float
        Scores per variant (``"blurry"``, each method, ``"sharp"`` for the gradient).

    Examples
    --------
    >>> import dataclasses
    >>> from eye_vision.experiments.common import FrameStudy
    >>> [f.name for f in dataclasses.fields(FrameStudy)][:3]
    ['blurry', 'sharp', 'kernel']
    """

    blurry: np.ndarray
    sharp: np.ndarray
    kernel: np.ndarray
    restored: dict
    seconds: dict
    psnr: dict
    ssim: dict
    difference: dict
    peak_gradient: dict


def study_images(prefix: str, study: FrameStudy) -> dict[str, np.ndarray]:
    """The pictures of one study, keyed as the experiments write them: ``<prefix>_blurry``,
    ``<prefix>_<method>`` for every restored frame and ``<prefix>_psf``.

    Examples
    --------
    >>> import numpy as np, types
    >>> from eye_vision.experiments.common import study_images
    >>> study = types.SimpleNamespace(blurry=np.zeros((4, 4)), kernel=np.ones((3, 3)) / 9,
    ...                               restored={"wiener": np.ones((4, 4))})
    >>> sorted(study_images("step", study))
    ['step_blurry', 'step_psf', 'step_wiener']
    """
    images = {f"{prefix}_blurry": as_uint8(study.blurry)}
    images.update({f"{prefix}_{m}": as_uint8(image) for m, image in study.restored.items()})
    images[f"{prefix}_psf"] = psf_picture(study.kernel)
    return images


def study_frame(scene: np.ndarray, camera: Camera, plant, timeline: Command, window: tuple[float, float], *,
                psf_plant=None, methods: tuple[str, ...] = DEBLUR_METHODS, seed: int = 1,
                scores: bool = True) -> FrameStudy:
    """Render, deblur with the timeline PSF and score one exposure.

    ``plant`` is the true dynamics (the renderer); ``psf_plant`` (default ``plant``) the model
    the PSF assumes. PSNR/SSIM are taken on the central 80 % (the thesis trims 10 % per border,
    §3.5.2), the difference value (eqs 14–15) with its own alignment and trim.

    Examples
    --------
    >>> from eye_vision import Camera
    >>> from eye_vision.experiments.common import study_frame
    >>> from eye_vision.experiments.scenes import natural_scene
    >>> from qcontrol.plant import Plant
    >>> from qcontrol.timeline import Timeline
    >>> st = study_frame(natural_scene("camera", size=(120, 160), grey=True), Camera(96, 72, 90.0),
    ...                  Plant.thesis(), Timeline.step(0, 4), (0.0, 0.03))
    >>> st.kernel.shape, bool(st.psnr["richardson_lucy"] > st.psnr["blurry"])
    ((13, 13), True)
    """
    from eye_vision import quality
    from eye_vision.psf import psf_from_timeline
    from eye_vision.render import SensorNoise, render_blurred, render_view

    kernel = psf_from_timeline(psf_plant or plant, timeline, window, camera)
    blurry = render_blurred(scene, camera, plant, timeline, window, noise=SensorNoise(), seed=seed)
    sharp = render_view(scene, camera, float(Response(plant, timeline).angle(window[0])))
    restored, seconds = deblur_all(blurry, kernel, methods=methods)
    variants = {"blurry": blurry, **restored}
    psnr, ssim, diff, grad = {}, {}, {}, {}
    if scores:
        for name, image in variants.items():
            psnr[name] = quality.psnr(image, sharp, trim=0.1)
            ssim[name] = quality.ssim(image, sharp, trim=0.1)
            diff[name] = quality.difference_value(image, sharp).value
            grad[name] = quality.mean_peak_gradient(image)
        grad["sharp"] = quality.mean_peak_gradient(sharp)
    for array in (blurry, sharp, kernel, *restored.values()):
        array.setflags(write=False)
    ro = MappingProxyType
    return FrameStudy(blurry, sharp, kernel, ro(restored), ro(seconds), ro(psnr), ro(ssim), ro(diff), ro(grad))
