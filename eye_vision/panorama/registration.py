"""Sub-pixel phase correlation searched only inside a band of shifts.

The normalised cross-power spectrum of two patches is inverted to the correlation
surface, its peak is looked for only among the shifts the caller allows (the model's
uncertainty band: a match outside it is not believed, e.g. on periodic texture), and the
whole-pixel peak is refined to sub-pixel by scikit-image's upsampled-DFT registration
(``skimage.registration.phase_cross_correlation``) on the patches re-cut at that shift.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.fft
from skimage.registration import phase_cross_correlation

__all__ = ["Registration", "band_limited_shift"]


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
        Peak height in standard deviations of the correlation surface.

    Examples
    --------
    >>> from eye_vision.panorama.registration import Registration
    >>> Registration((0.5, -1.25), 0.8, 40.0).shift
    (0.5, -1.25)
    """

    shift: tuple[float, float]
    peak: float
    significance: float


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
    spectrum = scipy.fft.rfft2(b, workers=-1) * np.conj(scipy.fft.rfft2(a, workers=-1))
    spectrum /= np.maximum(np.abs(spectrum), 1e-12)
    surface = scipy.fft.irfft2(spectrum, s=reference.shape, workers=-1)   # peak at +shift
    dr = np.fft.fftfreq(rows, 1.0 / rows)
    dc = np.fft.fftfreq(cols, 1.0 / cols)
    inside = (np.abs(dr)[:, None] <= max_shift[0]) & (np.abs(dc)[None, :] <= max_shift[1])
    masked = np.where(inside, surface, -np.inf)
    r, c = np.unravel_index(int(np.argmax(masked)), surface.shape)
    peak = float(surface[r, c])
    significance = float((peak - surface.mean()) / max(float(surface.std()), 1e-12))
    sr, sc = int(dr[r]), int(dc[c])
    # re-cut both patches at the whole-pixel shift: moving(x + s) ≈ reference(x)
    r0, r1 = max(0, -sr), min(rows, rows - sr)
    c0, c1 = max(0, -sc), min(cols, cols - sc)
    ref_cut = reference[r0:r1, c0:c1]
    mov_cut = moving[r0 + sr:r1 + sr, c0 + sc:c1 + sc]
    sub = (0.0, 0.0)
    if min(ref_cut.shape) >= 8:
        cut_weight = window[r0:r1, c0:c1] if weight is None else (
            _hann(ref_cut.shape) * np.minimum(weight[r0:r1, c0:c1], weight[r0 + sr:r1 + sr, c0 + sc:c1 + sc]))
        found, _, _ = phase_cross_correlation(_prepared(ref_cut, cut_weight), _prepared(mov_cut, cut_weight),
                                              upsample_factor=upsample, normalization=None)
        # skimage returns the shift that registers moving onto reference: minus ours
        if abs(found[0]) <= 1.0 and abs(found[1]) <= 1.0:
            sub = (-float(found[0]), -float(found[1]))
    return Registration((sr + sub[0], sc + sub[1]), peak, significance)
