"""Deconvolution with a sparse-gradient (hyper-Laplacian) prior, Krishnan & Fergus (2009).

Beyond the thesis.  Minimises ``(λ/2)‖K ⊗ x − B‖² + Σ |∇x|^α`` (``α = 2/3``: natural-image
gradients are heavy-tailed) by half-quadratic splitting: auxiliary gradients ``w`` with a
penalty ``(β/2)‖∇x − w‖²`` and ``β`` raised stage by stage (×2√2).  Each stage solves

* the ``w`` sub-problem pixel by pixel, ``min_w |w|^α + (β/2)(w − v)²`` — generalised
  soft thresholding (Zuo et al. 2013): zero below a threshold, else three fixed-point steps;
* the ``x`` sub-problem exactly in the frequency domain,
  ``x = F⁻¹[(λ H* F(B) + β F(∇ᵀw)) / (λ|H|² + β(|Dx|² + |Dy|²))]``.

Motion kernels have near-zeros in ``H``; Wiener fills them with ringing, the gradient prior
with flat, edge-preserving content, which is why this method rings far less.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from eye_vision.deblur.grid import Grid
from eye_vision.deblur.wiener import taper_weights

__all__ = ["SparseSolver", "shrink"]


def shrink(v: np.ndarray, beta: float, alpha: float) -> np.ndarray:
    """``argmin_w |w|^α + (β/2)(w − v)²`` elementwise (generalised soft thresholding, 0 < α < 1).

    Examples
    --------
    >>> import numpy as np
    >>> from eye_vision.deblur.sparse import shrink
    >>> w = shrink(np.array([0.05, -2.0, 3.0]), beta=8.0, alpha=2 / 3)
    >>> w.round(4).tolist()      # small gradients vanish, large ones shrink a little
    [0.0, -1.9331, 2.9418]
    >>> v = 3.0; grid = np.linspace(0, 4, 400001)   # brute force for the last one
    >>> round(float(grid[np.argmin(grid ** (2 / 3) + 4.0 * (grid - v) ** 2)]), 4)
    2.9418
    """
    lam = 1.0 / beta
    base = (2.0 * lam * (1.0 - alpha)) ** (1.0 / (2.0 - alpha))
    threshold = base + lam * alpha * base ** (alpha - 1.0)
    magnitude = np.abs(v)
    out = np.zeros_like(v)
    keep = magnitude > threshold
    m = magnitude[keep]
    s = m.copy()
    for _ in range(3):
        s = m - (lam * alpha) * s ** (alpha - 1.0)
    out[keep] = np.copysign(s, v[keep])
    return out


@dataclass(frozen=True, eq=False)
class SparseSolver:
    """Hyper-Laplacian HQS deconvolution of one PSF on one (2-D) :class:`Grid`.

    Examples
    --------
    >>> import numpy as np
    >>> from eye_vision.deblur.grid import Grid
    >>> from eye_vision.deblur.sparse import SparseSolver
    >>> grid = Grid(32, 32, pad=(4, 4), axes=(-2, -1), workers=1)
    >>> k = np.zeros((3, 3)); k[1, :2] = 0.5
    >>> solver = SparseSolver.build(grid, k, weight=2000.0)
    >>> [round(b, 2) for b in solver.betas]
    [1.0, 2.83, 8.0, 22.63, 64.0, 181.02]
    """

    grid: Grid
    otf: np.ndarray
    conj_otf: np.ndarray
    weight: float
    alpha: float
    betas: tuple[float, ...]
    inverse_denominators: tuple[np.ndarray, ...]
    taper: np.ndarray | None
    observed: np.ndarray | None

    @classmethod
    def build(cls, grid: Grid, kernel: np.ndarray, *, weight: float = 3000.0, alpha: float = 2 / 3,
              beta_max: float = 256.0, boundary: str = "masked") -> SparseSolver:
        if boundary not in ("masked", "taper"):
            raise ValueError(f"boundary={boundary!r} must be 'masked' or 'taper'")
        if grid.axes != (-2, -1):
            raise ValueError(f"the sparse prior couples rows and columns: grid axes {grid.axes} "
                             "must be (-2, -1)")
        for name, value, low in (("weight", weight, 0.0), ("beta_max", beta_max, 1.0)):
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
                    math.isfinite(value) and value > low):
                raise ValueError(f"{name}={value!r} must be a number > {low:g}")
        if isinstance(alpha, bool) or not isinstance(alpha, (int, float)) or not 0 < alpha < 1:
            raise ValueError(f"alpha={alpha!r} must be in (0, 1)")
        otf = grid.transfer(kernel)
        conj = np.conj(otf)
        power = otf.real ** 2 + otf.imag ** 2
        rows, cols = grid.shape
        fy = 2.0 - 2.0 * np.cos(2 * np.pi * np.arange(rows) / rows)           # |Dy|², forward difference
        fx = 2.0 - 2.0 * np.cos(2 * np.pi * np.arange(cols // 2 + 1) / cols)  # |Dx|², half spectrum
        gradient_power = (fy[:, None] + fx[None, :])[None]
        betas, beta = [], 1.0
        while beta < beta_max:
            betas.append(beta)
            beta *= 2.0 * math.sqrt(2.0)
        inverse = []
        for b in betas:
            array = (1.0 / (weight * power + b * gradient_power)).astype(np.float32)
            array.setflags(write=False)
            inverse.append(array)
        taper = observed = None
        if boundary == "taper":
            taper = taper_weights(grid, kernel)
        else:
            observed = np.zeros(grid.shape, np.float32)
            r0, c0 = grid.offset
            observed[r0:r0 + grid.rows, c0:c0 + grid.cols] = 1.0
            observed = observed[None]
        for array in (otf, conj) + tuple(a for a in (taper, observed) if a is not None):
            array.setflags(write=False)
        return cls(grid, otf, conj, float(weight), float(alpha), tuple(betas), tuple(inverse), taper,
                   observed)

    def __call__(self, padded: np.ndarray, frame: np.ndarray) -> np.ndarray:
        """Deconvolve a padded ``(C, rows, cols)`` float32 stack."""
        grid = self.grid
        if self.observed is not None:
            return self._masked(padded)
        spectrum = grid.forward(padded)
        blurred = grid.inverse(spectrum * self.otf)
        padded = blurred + self.taper * (padded - blurred)       # the Wiener border taper
        data = grid.forward(padded) * (self.conj_otf * np.float32(self.weight))   # λ H* F(B)
        x = padded
        for beta, inverse in zip(self.betas, self.inverse_denominators, strict=True):
            wx = shrink(np.roll(x, -1, axis=-1) - x, beta, self.alpha)   # w sub-problem
            wy = shrink(np.roll(x, -1, axis=-2) - x, beta, self.alpha)
            divergence = (np.roll(wx, 1, axis=-1) - wx) + (np.roll(wy, 1, axis=-2) - wy)   # ∇ᵀw
            x = grid.inverse((data + np.float32(beta) * grid.forward(divergence)) * inverse)  # x sub-problem
        return x


    def _masked(self, padded: np.ndarray) -> np.ndarray:
        """Unknown boundaries: data only on observed pixels via ``u = K ⊗ x`` (Almeida &
        Figueiredo 2013); the pad is estimated, not assumed.  With ``μ = λ``:
        ``u = (M B + K⊗x) / (M + 1)`` per pixel, then the usual ``w`` and ``x`` steps."""
        grid, lam = self.grid, np.float32(self.weight)
        mask = self.observed
        data = mask * padded
        scale = np.float32(1.0) / (mask + np.float32(1.0))
        x = padded
        spectrum = grid.forward(x)
        for beta, inverse in zip(self.betas, self.inverse_denominators, strict=True):
            u = (data + grid.inverse(spectrum * self.otf)) * scale                   # u sub-problem
            wx = shrink(np.roll(x, -1, axis=-1) - x, beta, self.alpha)               # w sub-problem
            wy = shrink(np.roll(x, -1, axis=-2) - x, beta, self.alpha)
            divergence = (np.roll(wx, 1, axis=-1) - wx) + (np.roll(wy, 1, axis=-2) - wy)
            spectrum = (grid.forward(u) * (self.conj_otf * lam)
                        + np.float32(beta) * grid.forward(divergence)) * inverse     # x sub-problem
            x = grid.inverse(spectrum)
        return x
