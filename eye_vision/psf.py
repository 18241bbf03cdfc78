"""Blur kernel (PSF) from the predicted camera motion (eqs 8–11, 21–24, 30).

The kernel is the time the image of a point spends at each pixel offset during the
exposure: every sample of the :class:`~eye_vision.motion.ExposurePath` deposits its
dwell-time weight at its sub-pixel offset by bilinear splatting (eqs 22–23 with
fractional positions).  The layout is the thesis's ``(2q+1) × (2q+1)`` matrix whose
centre is the exposure-start position (§4.2.2), normalised to sum 1 (eq 24); ``q``
follows from the motion (eq 21): the smallest half-width that holds the whole path.

It is a true convolution kernel: ``blurry = sharp ∗ psf`` with ``sharp`` the frame at
the exposure start, so positive pan (content moving to lower columns) puts the mass left
of the centre.
"""

from __future__ import annotations

import math

import numpy as np

from eye_vision.camera import Camera
from eye_vision.motion import ExposurePath, _trapezoid_weights, exposure_path
from qcontrol.plant import Plant
from qcontrol.simulate import Command
from qcontrol.timeline import Exposure

__all__ = ["MAX_KERNEL_SIDE", "psf_centroid", "psf_from_path", "psf_from_timeline"]

#: Largest kernel side (pixels) built: 2049² float64 is 34 MB; a blur wider than 1024 px each
#: way is a typo (focal length, exposure window), not a camera's (the thesis's largest: 93 px).
MAX_KERNEL_SIDE = 2049


def _split_at_pixel_lines(times: np.ndarray, rows: np.ndarray, cols: np.ndarray):
    """Insert the points where the path crosses a pixel line (integer row or column).

    Between two such points the bilinear weights are linear in the position, so the
    trapezoid rule over the samples has no kinks to miss: its error drops from O(h) at
    every crossing to O(h²·curvature).  Crossing instants are interpolated linearly.
    """
    extra_t, extra_r, extra_c = [times], [rows], [cols]
    for coord in (rows, cols):
        cell = np.floor(coord)
        lo, hi = np.minimum(cell[:-1], cell[1:]), np.maximum(cell[:-1], cell[1:])
        steps = np.flatnonzero(hi > lo)
        if steps.size == 0:
            continue
        # a segment crosses lines lo+1 .. hi (usually one); expand the rare multi-line ones
        counts = (hi[steps] - lo[steps]).astype(np.intp)
        seg = np.repeat(steps, counts)
        line = lo[seg] + 1 + (np.arange(seg.size) - np.repeat(np.cumsum(counts) - counts, counts))
        a, b = coord[seg], coord[seg + 1]
        frac = (line - a) / (b - a)
        extra_t.append(times[seg] + frac * (times[seg + 1] - times[seg]))
        extra_r.append(rows[seg] + frac * (rows[seg + 1] - rows[seg]))
        extra_c.append(cols[seg] + frac * (cols[seg + 1] - cols[seg]))
        target = extra_r if coord is rows else extra_c
        target[-1] = line.astype(float)   # exactly on the line
    if len(extra_t) == 1:
        return times, rows, cols
    t = np.concatenate(extra_t)
    order = np.argsort(t, kind="stable")
    return t[order], np.concatenate(extra_r)[order], np.concatenate(extra_c)[order]


def psf_from_path(path: ExposurePath) -> np.ndarray:
    """Kernel of an exposure path (1-D for one axis, 2-D for a combined pan + tilt path).

    Parameters
    ----------
    path : ExposurePath
        Sampled content shifts and their dwell-time weights.

    Returns
    -------
    ndarray, float64, shape ``(2q+1, 2q+1)``
        Sums to 1; element ``[q, q]`` is the exposure-start position.  A side over
        :data:`MAX_KERNEL_SIDE` is refused with a ``ValueError`` saying the size.

    Examples
    --------
    >>> import qcontrol as qc, eye_vision as ev
    >>> p, cam = qc.Plant.thesis(), ev.Camera(640, 480, 554.3)
    >>> k = ev.psf_from_path(ev.exposure_path(p, qc.Timeline.step(0, 4), (0.0, 0.01), cam))
    >>> k.shape, round(float(k.sum()), 12), bool(ev.psf_centroid(k)[1] < -2.5)  # mass left
    ((19, 19), 1.0, True)
    """
    if not isinstance(path, ExposurePath):
        raise TypeError(f"path={type(path).__name__} must be an ExposurePath")
    times, rows, cols = _split_at_pixel_lines(path.times, path.shift_rows, path.shift_cols)
    weights = _trapezoid_weights(times)
    # eq 21: the kernel size follows from the motion; the start sits at the centre (§4.2.2)
    q = max(math.ceil(float(np.max(np.abs(rows)))), math.ceil(float(np.max(np.abs(cols)))))
    size = 2 * q + 1
    if size > MAX_KERNEL_SIDE:
        raise ValueError(f"the blur kernel would be {size}x{size} px (path extent "
                         f"{float(np.ptp(rows)):.4g} rows x {float(np.ptp(cols)):.4g} cols), more than "
                         f"the limit of {MAX_KERNEL_SIDE} px per side: check the focal length and the exposure")
    r, c = rows + q, cols + q
    r0 = np.minimum(np.floor(r), size - 2 if size > 1 else 0).astype(np.intp)
    c0 = np.minimum(np.floor(c), size - 2 if size > 1 else 0).astype(np.intp)
    fr, fc = r - r0, c - c0
    if size == 1:
        return np.ones((1, 1))
    kernel = np.zeros(size * size)
    # eqs 22–23 with sub-pixel positions: each sample's dwell weight, split bilinearly
    base = r0 * size + c0
    for offset, share in ((0, (1 - fr) * (1 - fc)), (1, (1 - fr) * fc),
                          (size, fr * (1 - fc)), (size + 1, fr * fc)):
        kernel += np.bincount(base + offset, weights * share, minlength=size * size)
    kernel /= kernel.sum()   # eq 24
    return kernel.reshape(size, size)


def psf_from_timeline(
    plant: Plant,
    timeline: Command,
    exposure: Exposure | tuple[float, float],
    camera: Camera,
    *,
    axis: str = "pan",
    max_step_px: float = 0.02,
) -> np.ndarray:
    """Blur kernel of ``exposure`` predicted from the plant and its command.

    Parameters
    ----------
    plant, timeline
        The model and the command (the plant-per-move rule is applied by the simulation).
    exposure : Exposure or (start, end)
        Window in seconds.
    camera : Camera
        Converts angles to pixels (eq 20).
    axis : {"pan", "tilt"}
        The rotation the mechanism produces.
    max_step_px : float
        Sampling density of the path (content motion between samples).

    Returns
    -------
    ndarray, float64, shape ``(2q+1, 2q+1)``, sums to 1, centre = exposure start.

    Examples
    --------
    >>> import qcontrol as qc, eye_vision as ev
    >>> plant, cam = qc.Plant.thesis(), ev.Camera(640, 480, 694.0)
    >>> k = ev.psf_from_timeline(plant, qc.Timeline.step(0, 4), (0.005, 0.038), cam)
    >>> k.shape, round(float(k.sum()), 12)
    ((93, 93), 1.0)
    >>> [round(v, 2) for v in ev.psf_centroid(k)]   # (rows, cols): left of centre
    [0.0, -27.9]
    """
    return psf_from_path(exposure_path(plant, timeline, exposure, camera, axis=axis,
                                       max_step_px=max_step_px))


def psf_centroid(kernel: np.ndarray) -> tuple[float, float]:
    """Centre of gravity of ``kernel`` relative to its centre pixel, ``(rows, cols)`` (eq 30).

    A blurry frame is best placed at its start position plus this offset (eqs 31–32).

    Examples
    --------
    >>> import numpy as np, eye_vision as ev
    >>> k = np.zeros((5, 5)); k[2, 0] = k[2, 1] = 0.5
    >>> ev.psf_centroid(k)
    (0.0, -1.5)
    """
    k = np.asarray(kernel, dtype=float)
    if k.ndim != 2 or k.shape[0] != k.shape[1] or k.shape[0] % 2 != 1:
        raise ValueError(f"kernel shape {k.shape} must be square with an odd side (2q+1)")
    total = float(k.sum())
    if not math.isfinite(total) or total <= 0:
        raise ValueError(f"kernel sum {total!r} must be positive and finite")
    q = k.shape[0] // 2
    offsets = np.arange(k.shape[0]) - q
    # eq 30: K_cog = Σ K(u, v) [u, v], taken about the centre (the exposure start)
    return (float(k.sum(axis=1) @ offsets / total), float(k.sum(axis=0) @ offsets / total))
