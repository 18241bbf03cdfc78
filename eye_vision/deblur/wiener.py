"""Wiener deconvolution (eqs 25–27) with a constant noise-to-signal ratio.

``G = H* / (|H|² + NSR · |R|²)`` (eq 26 with ``N/S`` a constant times ``|R|²``), then
``Î = G ⊙ B`` (eq 27).  ``R`` is the identity (classic Wiener) or the discrete Laplacian
(the smoothness-weighted variant scikit-image uses by default), which damps the high
frequencies where natural images carry little power.

With ``nsr="auto"`` the ratio is frequency-dependent, estimated per frame:
``N/S(f) = MODEL_ERROR · |R(f)|² + (σ²/var ∂x) · |D(f)|²`` — the noise term is ``σ²/S(f)``
for a natural image's ``1/f²`` spectrum (:func:`estimate_nsr`), the model-error term a
measured constant (the rendered frames' kernel and resampling error, which no noise
estimate sees).  A constant NSR taken from the noise alone cannot serve both a long motion
kernel and a near-delta one: it shrinks every frequency of a still frame alike.

The zero frequency is never regularised (``|R(0)|² = 0`` for both): the mean of a frame
is measured by every pixel, so its noise-to-signal ratio is ~0, and a normalised PSF has
``H(0) = 1``; the gain at DC is then exactly 1 for every NSR (a flat frame stays flat at
its own level; the identity regulariser taken literally would scale the mean by
``1 / (1 + NSR)``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from eye_vision.deblur.grid import Grid, kernel_extent

__all__ = ["MODEL_ERROR", "WienerSolver", "estimate_noise", "estimate_nsr", "taper_weights"]

#: The automatic filter's model-error term: the kernel, the shift model of a rotation and the
#: frame's resampling and 8 bits leave a relative error at every frequency that no noise
#: estimate sees; 0.01 (≈ 10 % amplitude) measured best on rendered frames (docs/vision.md:
#: 0.005 / 0.01 / 0.02 tried, 0.01 within 0.7 dB of the best of them in all 14 cases).
MODEL_ERROR = 0.01

_LAPLACIAN_2D = np.array([[0.0, -1.0, 0.0], [-1.0, 4.0, -1.0], [0.0, -1.0, 0.0]])


def estimate_noise(stack: np.ndarray) -> float:
    """Noise standard deviation of a ``(C, rows, cols)`` stack from the median absolute
    diagonal (Haar HH) detail, robust to edges: ``σ = median|d| / 0.6745``.

    Exactly-zero coefficients are left out (as scikit-image's ``estimate_sigma`` does): in a
    quantised frame they are flat patches where the noise fell below one level, not noise-free
    pixels, and counting them would report no noise at all.

    Examples
    --------
    >>> import numpy as np
    >>> from eye_vision.deblur.wiener import estimate_noise
    >>> noise = np.random.default_rng(1).normal(0, 0.05, (1, 256, 256))
    >>> round(estimate_noise(noise), 2)
    0.05
    """
    x = np.asarray(stack, dtype=np.float32)
    rows, cols = (x.shape[1] // 2) * 2, (x.shape[2] // 2) * 2
    x = x[:, :rows, :cols]
    # orthonormal Haar HH coefficients of the non-overlapping 2 x 2 blocks
    detail = np.abs(x[:, 0::2, 0::2] - x[:, 0::2, 1::2] - x[:, 1::2, 0::2] + x[:, 1::2, 1::2]).ravel()
    detail = detail[detail > 0]
    if detail.size == 0:
        return 0.0
    middle = detail.size // 2
    return float(np.partition(detail, middle)[middle]) * 0.5 / 0.6745


def _variance(values: np.ndarray) -> float:
    flat = values.reshape(-1)
    if flat.size == 0:   # a frame one pixel wide has no difference along that axis
        return 0.0
    mean = float(flat.mean(dtype=np.float64))
    return float(np.vdot(flat, flat)) / flat.size - mean * mean


def estimate_nsr(stack: np.ndarray) -> float:
    """Noise-to-signal ratio of the gradient, ``σ² / var(∂x)``: the weight of the noise term
    of the automatic Wiener filter (:class:`WienerSolver`, ``nsr="auto"``).

    Natural images have a power spectrum ``S(f) ≈ c / f²``, so the Wiener ratio ``σ²/S(f)``
    is ``(σ²/c)·f²``, i.e. ``(σ² / var ∂x) · |D(f)|²`` with ``D`` the finite difference
    (``var ∂x = Σ_f |D(f)|² S(f)``).  ``σ`` is :func:`estimate_noise`; the gradient is taken
    across the blur (the larger of the two axes' finite-difference variances, which the blur
    leaves intact for a pan or a tilt), less its noise ``2σ²``.  A frame without signal
    gradient gets 1e6 (all noise).

    Examples
    --------
    >>> import numpy as np
    >>> from eye_vision.deblur.wiener import estimate_nsr
    >>> rng = np.random.default_rng(2)
    >>> smooth = np.cumsum(rng.normal(size=(1, 200, 200)), axis=2) / 20
    >>> quiet, noisy = estimate_nsr(smooth), estimate_nsr(smooth + rng.normal(0, 1, smooth.shape))
    >>> bool(quiet < 0.01 < 1 < noisy)
    True
    """
    x = np.asarray(stack, dtype=np.float32)
    sigma = estimate_noise(x)
    # the signal's gradient power: a difference of two pixels carries 2σ² of noise (every other
    # row / column is the same statistic at half the cost)
    power = max(_variance(x[:, ::2, 1:] - x[:, ::2, :-1]), _variance(x[:, 1:, ::2] - x[:, :-1, ::2]))
    power -= 2.0 * sigma ** 2
    if not power > 0:
        return 1e6
    return float(min(sigma ** 2 / power, 1e6))


def taper_weights(grid: Grid, kernel: np.ndarray) -> np.ndarray:
    """Weight 1 on the frame falling linearly to 0 over one kernel extent into the pad
    (distance measured both ways round the periodic grid); broadcasts over the stack.

    Examples
    --------
    >>> import numpy as np
    >>> from eye_vision.deblur.grid import Grid
    >>> from eye_vision.deblur.wiener import taper_weights
    >>> k = np.zeros((5, 5)); k[2, :4] = 0.25                  # extent 4 columns
    >>> w = taper_weights(Grid(4, 10, pad=(0, 4), axes=(-1,), workers=1), k)
    >>> w.shape, w[0, 0].round(2).tolist()                      # 18 columns: pad 4, frame 10, pad 4
    ((1, 4, 18), [0.0, 0.25, 0.5, 0.75, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 0.75, 0.5, 0.25, 0.0])
    """
    (rows, cols), (r0, c0) = grid.shape, grid.offset
    extent = kernel_extent(kernel)
    weights = []
    for n, start, size, k in ((rows, r0, grid.rows, extent[0]), (cols, c0, grid.cols, extent[1])):
        index = np.arange(n)
        distance = np.minimum((index - (start + size - 1)) % n, (start - index) % n)
        distance[(index >= start) & (index < start + size)] = 0
        weights.append(np.clip(1.0 - distance / max(k, 1), 0.0, 1.0).astype(np.float32))
    return (weights[0][:, None] * weights[1][None, :])[None]


@dataclass(frozen=True, eq=False)
class WienerSolver:
    """Precomputed Wiener gains for one PSF on one :class:`Grid`.

    Examples
    --------
    >>> import numpy as np
    >>> from eye_vision.deblur.grid import Grid, kernel_extent
    >>> from eye_vision.deblur.wiener import WienerSolver
    >>> grid = Grid(32, 32, pad=(0, 4), axes=(-1,), workers=1)
    >>> solver = WienerSolver.build(grid, np.array([[0.0, 0.0, 0.0], [0.5, 0.5, 0.0], [0.0, 0.0, 0.0]]),
    ...                             nsr=1e-3, regularization="identity")
    >>> solver.gain.shape
    (1, 1, 21)
    >>> frame = np.ones((1, 32, 32), np.float32)
    >>> bool(np.allclose(grid.crop(solver(grid.pad_frame(frame))), 1.0, atol=1e-6))  # DC gain 1
    True
    """

    grid: Grid
    conj_otf: np.ndarray
    power: np.ndarray
    penalty: np.ndarray
    gain: np.ndarray | None
    nsr: float | None
    taper: np.ndarray | None
    gradient: np.ndarray | None = None   # |D(f)|² on the transformed axes, for nsr="auto"

    scale_invariant = True   # output scales with the input (no 0..1 normalisation needed)

    @classmethod
    def build(cls, grid: Grid, kernel: np.ndarray, *, nsr: float | str = "auto",
              regularization: str = "identity", boundary: str = "mirror") -> WienerSolver:
        """Precompute ``H*``, ``|H|²``, the penalty and (fixed ``nsr``) the gain of eq 26.

        Examples
        --------
        >>> import numpy as np
        >>> from eye_vision.deblur.grid import Grid
        >>> from eye_vision.deblur.wiener import WienerSolver
        >>> s = WienerSolver.build(Grid(8, 8, pad=(0, 2), axes=(-1,), workers=1), np.ones((1, 3)), nsr=0.1)
        >>> s.nsr, s.gain.dtype
        (0.1, dtype('complex64'))
        """
        if boundary not in ("taper", "mirror"):
            raise ValueError(f"boundary={boundary!r} must be 'taper' or 'mirror'")
        if regularization not in ("laplacian", "identity"):
            raise ValueError(f"regularization={regularization!r} must be 'laplacian' or 'identity'")
        fixed = None
        if nsr != "auto":
            if isinstance(nsr, bool) or not isinstance(nsr, (int, float)) or not (
                    math.isfinite(nsr) and nsr > 0):
                raise ValueError(f"nsr={nsr!r} must be a positive number or 'auto'")
            fixed = float(nsr)
        otf = grid.transfer(kernel)
        if regularization == "identity":
            penalty = np.ones(otf.shape, dtype=np.float32)
        else:
            lap = _LAPLACIAN_2D.copy()
            if grid.axes == (-1,):
                lap = np.array([[0.0, 0.0, 0.0], [-1.0, 2.0, -1.0], [0.0, 0.0, 0.0]])
            elif grid.axes == (-2,):
                lap = np.array([[0.0, -1.0, 0.0], [0.0, 2.0, 0.0], [0.0, -1.0, 0.0]])
            penalty = (np.abs(grid.transfer(lap)) ** 2).astype(np.float32)
        penalty.reshape(-1)[0] = 0.0   # DC (index 0 on every real-FFT axis): gain exactly 1/H(0) = 1
        power = (otf.real ** 2 + otf.imag ** 2).astype(np.float32)
        conj = np.conj(otf)
        gain = None if fixed is None else (conj / (power + np.float32(fixed) * penalty)).astype(np.complex64)
        taper = taper_weights(grid, kernel) if boundary == "taper" else None
        gradient = None
        if fixed is None:   # |D(f)|² = Σ over the transformed axes of 2 − 2 cos(2π k / n)
            rows, cols = grid.shape
            gradient = np.zeros(power.shape, np.float32)
            if -1 in grid.axes:
                gradient += (2.0 - 2.0 * np.cos(2 * np.pi * np.arange(cols // 2 + 1) / cols)).astype(np.float32)
            if -2 in grid.axes:
                along = 2.0 - 2.0 * np.cos(2 * np.pi * np.arange(rows) / rows)
                gradient += along.astype(np.float32)[:, None]
        for array in (conj, power, penalty, otf) + tuple(a for a in (gain, taper, gradient) if a is not None):
            array.setflags(write=False)
        return cls(grid, conj, power, penalty, gain, fixed, taper, gradient)

    def gain_for(self, nsr: float) -> np.ndarray:
        """Eq 26 with a constant noise-to-signal ratio ``nsr``.

        Examples
        --------
        >>> import numpy as np
        >>> from eye_vision.deblur.grid import Grid
        >>> from eye_vision.deblur.wiener import WienerSolver
        >>> s = WienerSolver.build(Grid(8, 8, pad=(0, 2), axes=(-1,), workers=1), np.ones((1, 3)))
        >>> round(float(s.gain_for(1.0)[0, 0, 0].real), 6)      # DC, unregularised: 1 / H(0) = 1 / 3
        0.333333
        >>> round(float(s.gain_for(1.0)[0, 0, 1].real), 6)      # H* / (|H|² + 1), H = 1 + 2 cos(2π/12)
        0.322781
        """
        return (self.conj_otf / (self.power + np.float32(nsr) * self.penalty)).astype(np.complex64)

    def prepare(self, planes: np.ndarray, scale: float = 1.0) -> np.ndarray:
        """Per-frame state: the gain, estimated from the unpadded ``planes · scale`` if ``nsr="auto"``.

        Examples
        --------
        >>> import numpy as np
        >>> from eye_vision.deblur.grid import Grid
        >>> from eye_vision.deblur.wiener import WienerSolver
        >>> s = WienerSolver.build(Grid(8, 8, pad=(0, 2), axes=(-1,), workers=1), np.ones((1, 3)))
        >>> s.prepare(np.random.default_rng(0).random((1, 8, 8))).shape
        (1, 1, 7)
        """
        if self.gain is not None:
            return self.gain
        middle = planes[planes.shape[0] // 2][np.newaxis]    # one channel (G of RGB) speaks for all
        ratio = estimate_nsr(middle.astype(np.float32) * np.float32(scale))
        # σ²/S(f) for a 1/f² image spectrum, plus the model error (DC: both terms are 0)
        regulariser = np.float32(MODEL_ERROR) * self.penalty + np.float32(ratio) * self.gradient
        return (self.conj_otf / (self.power + regulariser)).astype(np.complex64)

    def __call__(self, padded: np.ndarray, gain: np.ndarray | None = None) -> np.ndarray:
        """Deconvolve a padded ``(C, rows, cols)`` float32 stack with ``gain`` (default: the fixed one)."""
        if gain is None:
            if self.gain is None:
                raise ValueError("nsr='auto' needs the frame: call prepare(frame) and pass its gain")
            gain = self.gain
        spectrum = self.grid.forward(padded)
        if self.taper is not None:
            # pad region -> blend of the mirror copy and its blurred version (K ⊗ pad): data
            # that the blur model can explain, so the inverse filter does not ring at the border
            blurred = self.grid.inverse(spectrum * np.conj(self.conj_otf))
            padded = blurred + self.taper * (padded - blurred)
            spectrum = self.grid.forward(padded)
        spectrum *= gain                              # eq 27: Î(f) = G(f) ⊙ B(f)
        return self.grid.inverse(spectrum)
