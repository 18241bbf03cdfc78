"""Deconvolution with a sparse-gradient (hyper-Laplacian) prior, after Krishnan & Fergus (2009).

Beyond the thesis.  Minimises ``(λ/2)‖M ⊙ (K ⊗ x − B)‖² + Σ |∇x|^α`` (``α = 2/3``:
natural-image gradients are heavy-tailed; ``M`` marks the observed pixels, so the mirror
pad is estimated instead of trusted) by splitting:

* ``w ≈ ∇x`` with a penalty ``(β/2)‖∇x − w‖²``, ``β`` raised stage by stage (×2√2, the
  half-quadratic continuation of Krishnan & Fergus); the ``w`` step is pixel-wise,
  ``min_w |w|^α + (β/2)(w − v)²``, solved by generalised soft thresholding (zero below a
  threshold, else fixed-point steps; Zuo et al. 2013);
* ``u ≈ K ⊗ x`` with a penalty ``(μ/2)‖K ⊗ x − u + d‖²`` and a scaled dual ``d`` (ADMM for
  unknown boundaries, Almeida & Figueiredo 2013): the ``u`` step is pixel-wise,
  ``u = (λ M B + μ (K⊗x + d)) / (λ M + μ)``;
* the ``x`` step is exact in the frequency domain,
  ``X = (μ H* F(u − d) + β F(∇ᵀw)) / (μ |H|² + β (|Dx|² + |Dy|²))``.

Motion kernels have near-zeros in ``H``; Wiener fills them with ringing, the gradient prior
with flat, edge-preserving content, which is why this method rings far less.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from eye_vision.deblur.grid import Grid

__all__ = ["SparseSolver", "shrink"]


def shrink(v: np.ndarray, beta: float, alpha: float, *, steps: int = 2) -> np.ndarray:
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
    v = np.ascontiguousarray(v)
    flat = v.reshape(-1)
    dtype = flat.dtype.type
    # below the threshold τ the minimiser is 0 — at the β of the later stages that is most
    # pixels of a natural image, so only the rest is solved (gathered, then scattered back)
    keep = np.flatnonzero(np.abs(flat) > dtype(threshold))
    out = np.zeros_like(v)
    if keep.size == 0:
        return out
    value = flat[keep]
    magnitude = np.abs(value)
    # the fixed point s = |v| − λα s^(α−1) starts at |v| and stays above `base` for |v| > τ
    s = magnitude.copy()
    t = np.empty_like(s)
    c = dtype(lam * alpha)
    for _ in range(steps):
        if alpha == 2 / 3:
            np.cbrt(s, out=t)                       # s^(−1/3) without a general power
            np.divide(c, t, out=t)
        else:
            np.power(s, dtype(alpha - 1.0), out=t)
            np.multiply(t, c, out=t)
        np.subtract(magnitude, t, out=s)
        np.maximum(s, dtype(base), out=s)
    out.reshape(-1)[keep] = np.copysign(s, value, out=s)
    return out


def _gradients(x: np.ndarray, out: np.ndarray) -> None:
    """Periodic forward differences of ``x`` along columns (``out[0]``) and rows (``out[1]``)."""
    np.subtract(x[..., 1:], x[..., :-1], out=out[0, ..., :-1])
    np.subtract(x[..., :1], x[..., -1:], out=out[0, ..., -1:])
    np.subtract(x[..., 1:, :], x[..., :-1, :], out=out[1, ..., :-1, :])
    np.subtract(x[..., :1, :], x[..., -1:, :], out=out[1, ..., -1:, :])


def _divergence(w: np.ndarray, out: np.ndarray) -> None:
    """``Dxᵀ w[0] + Dyᵀ w[1]`` for the periodic forward differences of :func:`_gradients`."""
    wx, wy = w[0], w[1]
    np.subtract(wx[..., :-1], wx[..., 1:], out=out[..., 1:])
    np.subtract(wx[..., -1:], wx[..., :1], out=out[..., :1])
    out[..., 1:, :] += wy[..., :-1, :]
    out[..., 1:, :] -= wy[..., 1:, :]
    out[..., :1, :] += wy[..., -1:, :]
    out[..., :1, :] -= wy[..., :1, :]


@dataclass(frozen=True, eq=False)
class SparseSolver:
    """Hyper-Laplacian deconvolution of one PSF on one (2-D) :class:`Grid`.

    Examples
    --------
    >>> import numpy as np
    >>> from eye_vision.deblur.grid import Grid
    >>> from eye_vision.deblur.sparse import SparseSolver
    >>> grid = Grid(32, 32, pad=(8, 8), axes=(-2, -1), workers=1)
    >>> k = np.zeros((3, 3)); k[1, :2] = 0.5
    >>> solver = SparseSolver.build(grid, k)
    >>> [round(b, 2) for b in solver.betas], solver.inner
    ([8.0, 22.63, 64.0, 181.02], 2)
    """

    grid: Grid
    otf: np.ndarray
    conj_otf: np.ndarray
    observed: np.ndarray
    weight: float
    mu: float
    alpha: float
    betas: tuple[float, ...]
    inverse_denominators: tuple[np.ndarray, ...]
    inner: int

    scale_invariant = False   # |∇x|^α is not homogeneous: the plan runs it on the frame / its peak

    @classmethod
    def build(cls, grid: Grid, kernel: np.ndarray, *, weight: float = 1000.0, alpha: float = 2 / 3,
              beta_max: float = 256.0, inner: int = 2, mu_ratio: float = 0.3,
              beta_min: float = 8.0, beta_rate: float = 2 * math.sqrt(2)) -> SparseSolver:
        """Precompute transfer functions and the x-step denominators of every stage.

        ``weight`` is λ (for a frame normalised to a peak of 1, as the plan does),
        ``mu_ratio`` = μ/λ, ``inner`` the iterations per β stage, β runs
        ``beta_min · beta_rate^i < beta_max``; the defaults are those measured in
        docs/vision.md (starting at β = 8 instead of Krishnan &
        Fergus's 1 loses < 0.05 dB on the rendered frames and saves a third of the time).

        Examples
        --------
        >>> import numpy as np
        >>> from eye_vision.deblur.grid import Grid
        >>> from eye_vision.deblur.sparse import SparseSolver
        >>> s = SparseSolver.build(Grid(16, 16, pad=(4, 4), axes=(-2, -1), workers=1), np.ones((1, 3)),
        ...                        beta_min=1.0, beta_rate=4.0, beta_max=100.0)
        >>> s.betas, len(s.inverse_denominators)
        ((1.0, 4.0, 16.0, 64.0), 4)
        """
        if grid.axes != (-2, -1):
            raise ValueError(f"the sparse prior couples rows and columns: grid axes {grid.axes} "
                             "must be (-2, -1)")
        for name, value, low in (("weight", weight, 0.0), ("beta_max", beta_max, 0.0),
                                 ("mu_ratio", mu_ratio, 0.0), ("beta_min", beta_min, 0.0),
                                 ("beta_rate", beta_rate, 1.0)):
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
                    math.isfinite(value) and value > low):
                raise ValueError(f"{name}={value!r} must be a number > {low:g}")
        if isinstance(alpha, bool) or not isinstance(alpha, (int, float)) or not 0 < alpha < 1:
            raise ValueError(f"alpha={alpha!r} must be in (0, 1)")
        if isinstance(inner, bool) or not isinstance(inner, (int, np.integer)) or inner < 1:
            raise ValueError(f"inner={inner!r} must be a positive integer (iterations per stage)")
        otf = grid.transfer(kernel)
        conj = np.conj(otf)
        power = otf.real ** 2 + otf.imag ** 2
        rows, cols = grid.shape
        fy = 2.0 - 2.0 * np.cos(2 * np.pi * np.arange(rows) / rows)           # |Dy|², forward difference
        fx = 2.0 - 2.0 * np.cos(2 * np.pi * np.arange(cols // 2 + 1) / cols)  # |Dx|², half spectrum
        gradient_power = (fy[:, None] + fx[None, :])[None]
        mu = weight * mu_ratio
        betas, beta = [], float(beta_min)
        while beta < beta_max:   # the continuation β_min, β_min·rate, … < β_max
            betas.append(beta)
            beta *= beta_rate
        inverse = []
        for b in betas:
            array = (1.0 / (mu * power + b * gradient_power)).astype(np.float32)
            array.setflags(write=False)
            inverse.append(array)
        observed = np.zeros((1,) + grid.shape, np.float32)
        r0, c0 = grid.offset
        observed[:, r0:r0 + grid.rows, c0:c0 + grid.cols] = 1.0
        for array in (otf, conj, observed):
            array.setflags(write=False)
        return cls(grid, otf, conj, observed, float(weight), float(mu), float(alpha), tuple(betas),
                   tuple(inverse), int(inner))

    def prepare(self, planes: np.ndarray, scale: float = 1.0) -> None:
        """No per-frame state.

        Examples
        --------
        >>> import numpy as np
        >>> from eye_vision.deblur.grid import Grid
        >>> from eye_vision.deblur.sparse import SparseSolver
        >>> solver = SparseSolver.build(Grid(8, 8, pad=(2, 2), axes=(-2, -1), workers=1), np.ones((3, 3)))
        >>> solver.prepare(np.zeros((1, 8, 8))) is None
        True
        """
        return None

    def __call__(self, padded: np.ndarray, state: None = None) -> np.ndarray:
        """Deconvolve a padded ``(C, rows, cols)`` float32 stack."""
        grid, lam, mu = self.grid, np.float32(self.weight), np.float32(self.mu)
        data = (lam * self.observed) * padded
        scale = np.float32(1.0) / (lam * self.observed + mu)
        mu_conj = self.conj_otf * mu
        x = padded
        spectrum = grid.forward(x)
        dual = np.zeros_like(padded)
        u = np.empty_like(padded)
        gradients = np.empty((2,) + x.shape, np.float32)
        divergence = np.empty_like(x)
        for beta, inverse in zip(self.betas, self.inverse_denominators, strict=True):
            for _ in range(self.inner):
                spectrum *= self.otf
                blurred = grid.inverse(spectrum)                                 # K ⊗ x
                np.add(blurred, dual, out=u)                                     # u step:
                u *= mu                                                          # (λMB + μ(Kx + d))
                u += data                                                        #   / (λM + μ)
                u *= scale
                dual += blurred                                                  # d += Kx − u
                dual -= u
                u -= dual
                _gradients(x, gradients)
                w = shrink(gradients, beta, self.alpha)                          # w step
                _divergence(w, divergence)                                       # ∇ᵀw
                spectrum = grid.forward(u)
                spectrum *= mu_conj
                extra = grid.forward(divergence)
                extra *= np.float32(beta)
                spectrum += extra
                spectrum *= inverse                                              # x step
                x = grid.inverse(spectrum)
        return x
