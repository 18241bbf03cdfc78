"""Scan planning (§5.1, Figs 52–54): the shortest scan whose frames meet a blur bound.

The camera runs on a frame clock (exposures open only at multiples of ``frame_period_s``).
Frame 0 is taken at rest; every move starts when the previous exposure ends, and for each
move every allowed method (MSDSVS with the fewest switches, the time-optimal MSDSVS,
a plain step) is tried: the next frame is the first clock tick whose exposure meets the
bound — content motion at most ``max_blur_px`` (peak to peak, eq 20), if given a minimum
quality after deblurring ``min_psnr_db`` (:func:`predicted_psnr_db`: the PSNR the ideal
Wiener filter reaches on a frame blurred by the exposure's PSF, from the PSF's MTF, a
natural-image spectrum and the sensor noise), and, if given, an ``accept(timeline,
exposure)`` test of the caller's.
The method giving the earliest such frame is kept (ties: fewer switches, then the order
given), its residual motion carried into the later moves.  The plan is greedy, move by
move: optimal for each move given the ones before it, and globally whenever the moves
leave no residual vibration (MSDSVS).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from eye_vision.camera import Camera
from eye_vision.motion import exposure_path
from eye_vision.psf import psf_from_timeline
from qcontrol.plant import Plant
from qcontrol.synth import get_method
from qcontrol.synth.base import SaccadeTask, ScanTask
from qcontrol.synth.scan import scan_plant
from qcontrol.timeline import Exposure, Timeline

__all__ = ["MOVE_METHODS", "ScanPlan", "plan_scan", "predicted_psnr_db"]

#: Per-move choices: name -> (registered synthesis method, options).
MOVE_METHODS = {
    "msdsvs": ("msdsvs", {"objective": "min_switches"}),
    "time_optimal": ("msdsvs", {"objective": "min_time"}),
    "step": ("step", {}),
}


@dataclass(frozen=True, eq=False)
class ScanPlan:
    """Outcome of :func:`plan_scan`.

    Attributes
    ----------
    timeline : Timeline or None
        The scan command with one exposure per position (``None`` on failure).
    success : bool
        Whether every frame met the bound.
    message : str
        What was achieved, or which move found no frame and what to relax.
    move_methods : tuple of str
        The method chosen for each move.
    frame_ticks : tuple of int
        Clock tick at which each exposure opens.
    blur_px : tuple of float
        Content motion (peak to peak, px) during each exposure.
    psnr_db : tuple of float
        :func:`predicted_psnr_db` of each frame (with ``min_psnr_db``; else empty).

    Examples
    --------
    >>> from eye_vision.panorama.planning import ScanPlan
    >>> ScanPlan(None, False, "no frame meets the bound").total_time_s
    nan
    """

    timeline: Timeline | None
    success: bool
    message: str
    move_methods: tuple[str, ...] = ()
    frame_ticks: tuple[int, ...] = ()
    blur_px: tuple[float, ...] = ()
    psnr_db: tuple[float, ...] = ()

    @property
    def total_time_s(self) -> float:
        """End of the last exposure (``nan`` on failure).

        Examples
        --------
        >>> import qcontrol as qc, eye_vision as ev
        >>> from eye_vision.panorama.planning import plan_scan
        >>> cam = ev.Camera(640, 480, 686.0)
        >>> round(plan_scan(qc.Plant.thesis(), [0, 4], cam, frame_period_s=0.04).total_time_s, 3)
        0.05
        """
        return self.timeline.exposures[-1].end if self.timeline is not None else math.nan


def predicted_psnr_db(psf: np.ndarray, *, noise_sigma: float = 0.01, image_sigma: float = 0.2,
                      size: int = 128) -> float:
    """PSNR (dB, full scale 1) of a frame blurred by ``psf`` after the ideal Wiener filter.

    The scene is a stationary natural image — power spectrum ``∝ 1/(|f|² + f₀²)`` (the
    1/f amplitude law), ``f₀`` one cycle per ``size`` px, pixel standard deviation
    ``image_sigma`` — and the sensor adds white noise of ``noise_sigma`` (both fractions of
    full scale).  At each frequency the Wiener estimate's mean squared error is
    ``S σ² / (|H|² S + σ²)`` (``H`` the PSF's transfer function, its modulus the MTF); the
    mean over a ``size × size`` grid is the pixel MSE.  A sharp frame scores about
    ``-20 log10(noise_sigma)`` plus what denoising adds; motion blur lowers the MTF, so
    the score, where it zeroes frequencies.

    Examples
    --------
    >>> import numpy as np
    >>> from eye_vision.panorama.planning import predicted_psnr_db
    >>> point = np.ones((1, 1))
    >>> smear = np.full((1, 15), 1 / 15)                    # a 15-px pan smear
    >>> round(predicted_psnr_db(point), 1), round(predicted_psnr_db(smear), 1)
    (40.0, 21.8)
    """
    kernel = np.asarray(psf, dtype=float)
    if kernel.ndim != 2 or kernel.shape[0] > size or kernel.shape[1] > size or not np.all(np.isfinite(kernel)):
        raise ValueError(f"psf of shape {kernel.shape} must be a finite 2-D kernel of at most {size} x {size}")
    if not kernel.sum() > 0:
        raise ValueError("psf must have a positive sum")
    if not (noise_sigma > 0 and image_sigma > 0):
        raise ValueError(f"noise_sigma={noise_sigma!r} and image_sigma={image_sigma!r} must be positive")
    mtf2 = np.abs(np.fft.fft2(kernel / kernel.sum(), s=(size, size))) ** 2
    f = np.fft.fftfreq(size)
    spectrum = 1.0 / (f[:, None] ** 2 + f[None, :] ** 2 + (1.0 / size) ** 2)
    spectrum[0, 0] = 0.0                                   # the mean is not part of the contrast
    spectrum *= image_sigma ** 2 / spectrum.mean()
    noise = noise_sigma ** 2
    mse = float(np.mean(spectrum * noise / (mtf2 * spectrum + noise)))
    return -10.0 * math.log10(mse)


def _blur(plant: Plant, timeline: Timeline, window: Exposure, camera: Camera, axis: str) -> float:
    rows, cols = exposure_path(plant, timeline, window, camera, axis=axis).extent_px
    return max(rows, cols)


def plan_scan(
    plant: Plant,
    levels: Sequence[int],
    camera: Camera,
    *,
    frame_period_s: float = 1 / 30,
    exposure_s: float = 0.010,
    max_blur_px: float = 1.0,
    min_psnr_db: float | None = None,
    noise_sigma: float = 0.01,
    methods: Sequence[str] = ("msdsvs", "time_optimal", "step"),
    accept: Callable[[Timeline, Exposure], bool] | None = None,
    axis: str = "pan",
    max_wait_frames: int = 60,
) -> ScanPlan:
    """Shortest frame-clocked scan of ``levels`` whose frames meet the blur bound.

    Parameters
    ----------
    plant : Plant
        The model (the scan's linear model is the one its largest move picks, §3.2.2).
    levels : sequence of int
        Positions to visit, a frame at each.
    camera : Camera
        Converts motion to pixels.
    frame_period_s, exposure_s : float
        Frame clock and exposure (``exposure_s <= frame_period_s``).
    max_blur_px : float
        Largest content motion allowed during an exposure, pixels.
    min_psnr_db : float or None
        Smallest :func:`predicted_psnr_db` allowed after deblurring (``None``: no bound).
    noise_sigma : float
        Sensor noise for that prediction, fraction of full scale.
    methods : sequence of {"msdsvs", "time_optimal", "step"}
        Per-move choices (:data:`MOVE_METHODS`).
    accept : callable(timeline, exposure) -> bool, optional
        Extra test of a candidate frame (e.g. quality after deblurring).
    axis : {"pan", "tilt"}
        The mechanism's rotation.
    max_wait_frames : int
        Frames to wait at most after a move before giving up.

    Examples
    --------
    >>> import qcontrol as qc, eye_vision as ev
    >>> from eye_vision.panorama.planning import plan_scan
    >>> cam = ev.Camera.from_field_of_view(640, 480, horizontal_fov_deg=50.0)
    >>> plan = plan_scan(qc.Plant.thesis(), [0, 4, 8], cam, max_blur_px=1.0)
    >>> plan.success, plan.move_methods, plan.frame_ticks
    (True, ('time_optimal', 'time_optimal'), (0, 1, 2))
    >>> step_only = plan_scan(qc.Plant.thesis(), [0, 4, 8], cam, methods=["step"])
    >>> step_only.total_time_s > plan.total_time_s
    True
    """
    levels = tuple(int(v) for v in levels)
    if min_psnr_db is not None and not (isinstance(min_psnr_db, (int, float)) and math.isfinite(min_psnr_db)):
        raise ValueError(f"min_psnr_db={min_psnr_db!r} must be a finite number of dB or None")
    if not 0 < exposure_s <= frame_period_s:
        raise ValueError(f"exposure_s={exposure_s!r} must be in (0, frame_period_s={frame_period_s!r}]")
    if not max_blur_px >= 0:
        raise ValueError(f"max_blur_px={max_blur_px!r} must be >= 0 pixels")
    unknown = [m for m in methods if m not in MOVE_METHODS]
    if unknown or not methods:
        raise ValueError(f"methods={list(methods)!r} must be a non-empty subset of {sorted(MOVE_METHODS)}")
    model = scan_plant(plant, ScanTask(levels, exposure_s, frame_period_s))
    timeline = Timeline.step(levels[0], levels[0], min_level=model.min_level, max_level=model.max_level,
                             plant=model)
    def quality(candidate: Timeline, window: Exposure) -> float:
        if min_psnr_db is None:
            return math.inf
        return predicted_psnr_db(psf_from_timeline(model, candidate, window, camera, axis=axis),
                                 noise_sigma=noise_sigma)

    def meets(candidate: Timeline, window: Exposure) -> tuple[bool, float, float]:
        blur = _blur(model, candidate, window, camera, axis)
        if blur > max_blur_px:
            return False, blur, math.nan
        psnr = quality(candidate, window)
        if min_psnr_db is not None and psnr < min_psnr_db:
            return False, blur, psnr
        return accept is None or accept(candidate, window), blur, psnr

    first = Exposure(0.0, exposure_s, "frame 0")
    ok, blur0, psnr0 = meets(timeline, first)
    windows, ticks, blurs, psnrs, chosen = [first], [0], [blur0], [psnr0], []
    if not ok:
        return ScanPlan(None, False, "frame 0 (at rest) fails the bound: nothing can be planned")
    for j, (start, target) in enumerate(zip(levels, levels[1:], strict=False)):
        move_start = ticks[-1] * frame_period_s + exposure_s
        best = None
        for name in methods:
            method, options = MOVE_METHODS[name]
            try:
                move = get_method(method)(model, SaccadeTask(start, target), **options)
            except ValueError:
                continue    # no such command for this move (e.g. a constraint): try the others
            move = move.shifted(move_start).replace(exposures=())
            candidate = timeline.then(move)
            earliest = max(ticks[-1] + 1, math.ceil((candidate.end_time - exposure_s) / frame_period_s - 1e-9))
            for k in range(earliest, earliest + max_wait_frames):
                window = Exposure(k * frame_period_s, k * frame_period_s + exposure_s, f"frame {j + 1}")
                ok, blur, psnr = meets(candidate, window)
                if ok:
                    key = (k, candidate.n_switches - timeline.n_switches)
                    if best is None or key < best[0]:
                        best = (key, name, candidate, window, blur, psnr)
                    break
        if best is None:
            bound = f"{max_blur_px} px" + ("" if min_psnr_db is None else f" and {min_psnr_db} dB")
            return ScanPlan(None, False, f"move {j} ({start}->{target}): no frame within {max_wait_frames} "
                            f"frames meets {bound} with {list(methods)}; allow more blur, a "
                            f"shorter exposure or more waiting", tuple(chosen), tuple(ticks), tuple(blurs))
        (k, _), name, timeline, window, blur, psnr = best
        chosen.append(name)
        ticks.append(k)
        windows.append(window)
        blurs.append(blur)
        psnrs.append(psnr)
    timeline = timeline.replace(exposures=tuple(windows),
                                meta={"task": "scan plan", "methods": list(chosen)})
    total = windows[-1].end
    quality_note = "" if min_psnr_db is None else f", predicted PSNR >= {min(psnrs):.1f} dB"
    return ScanPlan(timeline, True, f"{len(levels)} frames in {total * 1e3:.1f} ms (last frame at "
                    f"tick {ticks[-1]}), blur <= {max(blurs):.2f} px{quality_note}",
                    tuple(chosen), tuple(ticks), tuple(blurs),
                    tuple(psnrs) if min_psnr_db is not None else ())
