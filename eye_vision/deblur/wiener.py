"""Wiener deconvolution (eqs 25–27) with a constant noise-to-signal ratio.

``G = H* / (|H|² + NSR · |R|²)`` (eq 26 with ``N/S`` a constant times ``|R|²``), then
``Î = G ⊙ B`` (eq 27).  ``R`` is the identity (classic Wiener) or the discrete Laplacian
(the smoothness-weighted variant scikit-image uses by default), which damps the high
frequencies where natural images carry little power.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from eye_vision.deblur.grid import Grid

__all__ = ["WienerSolver", "estimate_nsr", "estimate_noise"]

_LAPLACIAN_2D = np.array([[0.0, -1.0, 0.0], [-1.0, 4.0, -1.0], [0.0, -1.0, 0.0]])
_NSR_FLOOR = 1e-3   # model error (interpolation, homography vs shift, 8-bit levels) dominates below


def estimate_noise(stack: np.ndarray) -> float:
    """Noise standard deviation of a ``(C, rows, cols)`` stack from the median absolute
    diagonal (Haar HH) detail, robust to edges: ``σ = median|d| / 0.6745``.

    Examples
    --------
    >>> import numpy as np
    >>> from eye_vision.deblur.wiener import estimate_noise
    >>> noise = np.random.default_rng(1).normal(0, 0.05, (1, 256, 256))
    >>> round(estimate_noise(noise), 2)
    0.05
    """
    x = np.asarray(stack, dtype=np.float32)
    detail = (x[:, 1:, 1:] - x[:, :-1, 1:] - x[:, 1:, :-1] + x[:, :-1, :-1]) * 0.5
    return float(np.median(np.abs(detail))) / 0.6745


def estimate_nsr(stack: np.ndarray) -> float:
    """Automatic noise-to-signal ratio: ``σ_noise² / var(image)``, floored at 1e-3.

    Examples
    --------
    >>> import numpy as np
    >>> from eye_vision.deblur.wiener import estimate_nsr
    >>> rng = np.random.default_rng(2)
    >>> smooth = np.cumsum(rng.normal(size=(1, 200, 200)), axis=2) / 20
    >>> estimate_nsr(smooth) >= 1e-3, estimate_nsr(smooth + rng.normal(0, 1, smooth.shape)) > 0.1
    (True, True)
    """
    variance = float(np.var(stack))
    if not variance > 0:
        return 1.0
    return max(estimate_noise(stack) ** 2 / variance, _NSR_FLOOR)


@dataclass(frozen=True, eq=False)
class WienerSolver:
    """Precomputed Wiener gains for one PSF on one :class:`Grid`.

    Examples
    --------
    >>> import numpy as np
    >>> from eye_vision.deblur.grid import Grid
    >>> from eye_vision.deblur.wiener import WienerSolver
    >>> grid = Grid(32, 32, pad=(0, 4), axes=(-1,), workers=1)
    >>> solver = WienerSolver.build(grid, np.array([[0.0, 0.0, 0.0], [0.5, 0.5, 0.0], [0.0, 0.0, 0.0]]),
    ...                             nsr=1e-3, regularization="identity")
    >>> solver.gain.shape
    (1, 1, 21)
    """

    grid: Grid
    conj_otf: np.ndarray
    power: np.ndarray
    penalty: np.ndarray
    gain: np.ndarray | None
    nsr: float | None

    @classmethod
    def build(cls, grid: Grid, kernel: np.ndarray, *, nsr: float | str = "auto",
              regularization: str = "laplacian") -> WienerSolver:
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
            penalty = np.ones(1, dtype=np.float32)
        else:
            lap = _LAPLACIAN_2D.copy()
            if grid.axes == (-1,):
                lap = np.array([[0.0, 0.0, 0.0], [-1.0, 2.0, -1.0], [0.0, 0.0, 0.0]])
            elif grid.axes == (-2,):
                lap = np.array([[0.0, -1.0, 0.0], [0.0, 2.0, 0.0], [0.0, -1.0, 0.0]])
            penalty = (np.abs(grid.transfer(lap)) ** 2).astype(np.float32)
        power = (otf.real ** 2 + otf.imag ** 2).astype(np.float32)
        conj = np.conj(otf)
        gain = None if fixed is None else (conj / (power + np.float32(fixed) * penalty)).astype(np.complex64)
        for array in (conj, power, penalty) + (() if gain is None else (gain,)):
            array.setflags(write=False)
        return cls(grid, conj, power, penalty, gain, fixed)

    def gain_for(self, nsr: float) -> np.ndarray:
        """Eq 26 with a constant noise-to-signal ratio ``nsr``."""
        return (self.conj_otf / (self.power + np.float32(nsr) * self.penalty)).astype(np.complex64)

    def __call__(self, padded: np.ndarray, frame: np.ndarray) -> np.ndarray:
        """Deconvolve a padded ``(C, rows, cols)`` float32 stack (``frame``: the unpadded one)."""
        gain = self.gain if self.gain is not None else self.gain_for(estimate_nsr(frame))
        spectrum = self.grid.forward(padded)
        spectrum *= gain                              # eq 27: Î(f) = G(f) ⊙ B(f)
        return self.grid.inverse(spectrum)
