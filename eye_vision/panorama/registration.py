"""Sub-pixel phase correlation searched only inside a band of shifts.

The normalised cross-power spectrum of two patches is inverted to the correlation
surface, its peak is looked for only among the shifts the caller allows (the model's
uncertainty band: a match outside it is not believed, e.g. on periodic texture), and the
whole-pixel peak is refined to sub-pixel by an upsampled DFT of the same cross-power
spectrum around it (the method of scikit-image's ``phase_cross_correlation``), so the
shift is sub-pixel over the whole band; a peak on the band's edge is flagged (``at_edge``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.fft

__all__ = ["Registration", "band_limited_shift", "chance_level"]


@dataclass(frozen=True)
class Registration:
    """Outcome of :func:`band_limited_shift`.

    Attributes
    ----------
    shift : (float, float)
        ``(rows, cols)`` displacement of the moving patch's content relative to the
        reference: ``moving(x) ≈ reference(x − shift)``.
    peak : float
        Height of the phase-correlation peak (1 for a perfect match).
    significance : float
        Peak height above the surface's median in robust standard deviations (1.4826 × the
        median absolute deviation) of the correlation surface inside the band (at least
        ±8 px), the peak's 3 × 3 neighbourhood left out: the surface's noise where the
        peak was looked for.
    candidates : int
        Whole-pixel shifts searched (inside the band): the number of chances noise had to
        make a peak (:func:`chance_level`).
    at_edge : bool
        The peak lies on the band's edge: the true shift may be larger (saturated).

    Examples
    --------
    >>> from eye_vision.panorama.registration import Registration
    >>> Registration((0.5, -1.25), 0.8, 40.0, 121).shift
    (0.5, -1.25)
    """

    shift: tuple[float, float]
    peak: float
    significance: float
    candidates: int = 1
    at_edge: bool = False


def chance_level(candidates: int, *, margin_sigma: float = 3.0) -> float:
    """Significance a true peak must reach among ``candidates`` searched shifts: the
    expected largest of that many standard-normal noise samples, ``sqrt(2 ln n)``, plus
    ``margin_sigma`` (a pure-noise surface exceeds it with probability below ~1 %).

    Examples
    --------
    >>> from eye_vision.panorama.registration import chance_level
    >>> round(chance_level(21 * 21), 2), round(chance_level(1), 2)
    (6.49, 4.18)
    """
    return math.sqrt(2.0 * math.log(max(int(candidates), 2))) + float(margin_sigma)


_MIN_NOISE_REACH = 8.0   # px: the smallest neighbourhood of zero shift the noise is measured on


def _hann(shape: tuple[int, int]) -> np.ndarray:
    return np.outer(np.hanning(shape[0]), np.hanning(shape[1])).astype(np.float32)


def _prepared(patch: np.ndarray, weight: np.ndarray) -> np.ndarray:
    values = patch.astype(np.float32)
    mean = float((values * weight).sum() / max(float(weight.sum()), 1e-12))
    return (values - mean) * weight


def band_limited_shift(reference: np.ndarray, moving: np.ndarray, *, max_shift: tuple[float, float],
                       weight: np.ndarray | None = None, upsample: int = 20) -> Registration:
    """Shift of ``moving`` against ``reference`` within ``±max_shift`` (rows, cols) pixels.

    Parameters
    ----------
    reference, moving : (M, N) ndarray
        Grey patches of one shape (the same canvas region).
    max_shift : (float, float)
        Largest ``|shift|`` searched along rows and columns.
    weight : (M, N) ndarray or None
        Where the patches are valid (0..1); a Hann window is applied on top.
    upsample : int
        Sub-pixel resolution ``1/upsample`` px.

    Examples
    --------
    >>> import numpy as np, scipy.ndimage as ndi
    >>> from eye_vision.panorama.registration import band_limited_shift
    >>> rng = np.random.default_rng(1)
    >>> ref = ndi.gaussian_filter(rng.random((96, 128)), 2)
    >>> mov = ndi.shift(ref, (1.3, -4.6), order=3, mode="reflect")
    >>> [round(v, 1) for v in band_limited_shift(ref, mov, max_shift=(8, 8)).shift]
    [1.3, -4.6]
    """
    reference = np.asarray(reference, dtype=np.float32)
    moving = np.asarray(moving, dtype=np.float32)
    if reference.ndim != 2 or reference.shape != moving.shape:
        raise ValueError(f"reference {reference.shape} and moving {moving.shape} must be 2-D and "
                         f"of one shape")
    rows, cols = reference.shape
    if rows < 8 or cols < 8:
        raise ValueError(f"patches of {reference.shape} are too small to register (>= 8 x 8)")
    window = _hann(reference.shape) * (1.0 if weight is None else weight.astype(np.float32))
    a, b = _prepared(reference, window), _prepared(moving, window)
    spectrum = scipy.fft.fft2(b, workers=-1) * np.conj(scipy.fft.fft2(a, workers=-1))
    spectrum /= np.maximum(np.abs(spectrum), 1e-12)
    surface = scipy.fft.ifft2(spectrum, workers=-1).real   # peak at +shift
    dr = np.fft.fftfreq(rows, 1.0 / rows)
    dc = np.fft.fftfreq(cols, 1.0 / cols)
    inside = (np.abs(dr)[:, None] <= max_shift[0]) & (np.abs(dc)[None, :] <= max_shift[1])
    masked = np.where(inside, surface, -np.inf)
    r, c = np.unravel_index(int(np.argmax(masked)), surface.shape)
    peak = float(surface[r, c])
    # the noise where the peak was looked for (the window concentrates the surface's noise
    # near zero shift, so the whole surface would understate it): the band, at least ±8 px
    away = (np.abs(dr)[:, None] <= max(max_shift[0], _MIN_NOISE_REACH)) & \
        (np.abs(dc)[None, :] <= max(max_shift[1], _MIN_NOISE_REACH))
    away[np.ix_(np.arange(r - 1, r + 2) % rows, np.arange(c - 1, c + 2) % cols)] = False
    rest = surface[away]
    centre = float(np.median(rest))
    noise = 1.4826 * float(np.median(np.abs(rest - centre)))
    significance = float((peak - centre) / max(noise, 1e-12))
    sr, sc = int(dr[r]), int(dc[c])
    # sub-pixel: the patches re-cut at the whole-pixel shift (moving(x + s) ≈ reference(x)),
    # so their windows coincide, and the plain cross-correlation of the two evaluated on a
    # fine grid within ±1.5 px of zero (unbiased for smooth content, unlike the whitened one)
    r0, r1 = max(0, -sr), min(rows, rows - sr)
    c0, c1 = max(0, -sc), min(cols, cols - sc)
    fine_r, fine_c = float(sr), float(sc)
    if r1 - r0 >= 8 and c1 - c0 >= 8:
        cut = _hann((r1 - r0, c1 - c0))
        if weight is not None:
            cut = cut * np.minimum(weight[r0:r1, c0:c1], weight[r0 + sr:r1 + sr, c0 + sc:c1 + sc])
        ref_cut = _prepared(reference[r0:r1, c0:c1], cut)
        mov_cut = _prepared(moving[r0 + sr:r1 + sr, c0 + sc:c1 + sc], cut)
        cross = scipy.fft.fft2(mov_cut, workers=-1) * np.conj(scipy.fft.fft2(ref_cut, workers=-1))
        sub_r, sub_c = _upsampled_peak(cross, 0.0, 0.0, upsample)
        fine_r, fine_c = sr + sub_r, sc + sub_c
    # held to the band: a peak on its edge is reported there, flagged by at_edge
    fine_r = float(np.clip(fine_r, -max_shift[0], max_shift[0]))
    fine_c = float(np.clip(fine_c, -max_shift[1], max_shift[1]))
    at_edge = bool(abs(dr[r]) + 1 > max_shift[0] and abs(dr[r]) > 0) or \
        bool(abs(dc[c]) + 1 > max_shift[1] and abs(dc[c]) > 0)
    return Registration((fine_r, fine_c), peak, significance, int(inside.sum()), at_edge)


def _upsampled_peak(spectrum: np.ndarray, row: float, col: float, upsample: int) -> tuple[float, float]:
    """Sub-pixel peak of the correlation surface near the whole-pixel ``(row, col)``: the
    inverse DFT of ``spectrum`` evaluated on a ``1/upsample`` grid of ±1.5 px around it
    (matrix-multiply DFT, Guizar-Sicairos et al. 2008 — the method behind scikit-image's
    ``phase_cross_correlation``), so the same surface gives whole and fractional parts."""
    rows, cols = spectrum.shape
    offsets = np.arange(-1.5 * upsample, 1.5 * upsample + 1) / upsample
    ys, xs = row + offsets, col + offsets
    kr = np.fft.fftfreq(rows, 1.0 / rows)
    kc = np.fft.fftfreq(cols, 1.0 / cols)
    er = np.exp(2j * np.pi * np.outer(ys, kr) / rows)
    ec = np.exp(2j * np.pi * np.outer(kc, xs) / cols)
    fine = (er @ spectrum @ ec).real
    i, j = np.unravel_index(int(np.argmax(fine)), fine.shape)
    return float(ys[i]), float(xs[j])
