"""Richardson–Lucy deconvolution (eq 13) with FFT convolutions on the padded grid.

``Iⁿ⁺¹ = ((B ⊘ (Iⁿ ⊗ K)) ⊗ K̂) ⊙ Iⁿ``: the correlation with the flipped kernel ``K̂`` is
the product with ``conj(H)`` in the frequency domain.  The estimate starts from the
blurry frame itself (as MATLAB's ``deconvlucy``, which the thesis used) or from a flat
image (as scikit-image).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from eye_vision.deblur.grid import Grid

__all__ = ["RichardsonLucySolver"]

_TINY = np.float32(1e-6)   # relative: the plan runs RL on frame / peak; a float32 floor of 1e-12
# let a bright pixel beside an exactly black region divide by round-off (chaotic, NaN at 16-bit scale)


@dataclass(frozen=True, eq=False)
class RichardsonLucySolver:
    """``iterations`` RL updates of one PSF on one :class:`Grid`.

    Examples
    --------
    >>> import numpy as np
    >>> from eye_vision.deblur.grid import Grid
    >>> from eye_vision.deblur.richardson_lucy import RichardsonLucySolver
    >>> grid = Grid(16, 16, pad=(0, 4), axes=(-1,), workers=1)
    >>> k = np.zeros((3, 3)); k[1, :2] = 0.5
    >>> solver = RichardsonLucySolver.build(grid, k, iterations=5)
    >>> flat = np.full((1, 16, 16), 0.25, np.float32)
    >>> bool(np.allclose(grid.crop(solver(grid.pad_frame(flat))), 0.25, atol=1e-6))  # fixed point
    True
    """

    grid: Grid
    otf: np.ndarray
    conj_otf: np.ndarray
    iterations: int
    start: str
    normaliser: np.ndarray | None

    # homogeneous in exact arithmetic, but not in float32: the ratio's floor (_TINY) and round-off
    # are absolute, so on raw 16-bit values the iteration overflowed to inf / NaN near dark pixels.
    # The plan runs it on the frame / its peak and multiplies back.
    scale_invariant = False

    @classmethod
    def build(cls, grid: Grid, kernel: np.ndarray, *, iterations: int = 10,
              start: str = "blurry", boundary: str = "masked") -> RichardsonLucySolver:
        """Precompute ``H``, ``H*`` and, for the masked boundary, ``1 ⊘ (K̂ ⊗ M)``.

        Examples
        --------
        >>> import numpy as np
        >>> from eye_vision.deblur.grid import Grid
        >>> from eye_vision.deblur.richardson_lucy import RichardsonLucySolver
        >>> s = RichardsonLucySolver.build(Grid(8, 8, pad=(0, 3), axes=(-1,), workers=1), np.ones((1, 3)))
        >>> s.iterations, s.normaliser.shape      # observed-pixel weights on the padded grid
        (10, (1, 8, 15))
        """
        if isinstance(iterations, bool) or not isinstance(iterations, (int, np.integer)) or iterations < 1:
            raise ValueError(f"iterations={iterations!r} must be a positive integer")
        if start not in ("blurry", "flat"):
            raise ValueError(f"start={start!r} must be 'blurry' or 'flat'")
        if boundary not in ("masked", "mirror"):
            raise ValueError(f"boundary={boundary!r} must be 'masked' or 'mirror'")
        otf = grid.transfer(kernel)
        conj = np.conj(otf)
        normaliser = None
        if boundary == "masked":
            observed = grid.pad_frame(np.ones((1, grid.rows, grid.cols), np.float32))
            observed[:] = 0
            r0, c0 = grid.offset
            observed[:, r0:r0 + grid.rows, c0:c0 + grid.cols] = 1
            reach = grid.inverse(grid.forward(observed) * conj)        # K̂ ⊗ M
            # a pixel whose blur barely reaches the observed frame is not constrained by the data:
            # it is dropped (0) rather than divided by ~0, which would amplify FFT round-off
            normaliser = np.where(reach > 1e-2, 1.0 / np.maximum(reach, 1e-2), 0.0).astype(np.float32)
            normaliser.setflags(write=False)
        for array in (otf, conj):
            array.setflags(write=False)
        return cls(grid, otf, conj, int(iterations), start, normaliser)

    def prepare(self, planes: np.ndarray, scale: float = 1.0) -> None:
        """No per-frame state.

        Examples
        --------
        >>> import numpy as np
        >>> from eye_vision.deblur.grid import Grid
        >>> from eye_vision.deblur.richardson_lucy import RichardsonLucySolver
        >>> grid = Grid(8, 8, pad=(2, 2), axes=(-2, -1), workers=1)
        >>> solver = RichardsonLucySolver.build(grid, np.ones((3, 3)))
        >>> solver.prepare(np.zeros((1, 8, 8))) is None
        True
        """
        return None

    def __call__(self, padded: np.ndarray, state: None = None) -> np.ndarray:
        """Deconvolve a padded non-negative ``(C, rows, cols)`` float32 stack."""
        grid = self.grid
        estimate = padded.copy() if self.start == "blurry" else np.full_like(padded, 0.5)
        if self.normaliser is not None:   # only observed pixels are data: zero the ratio outside
            r0, c0 = grid.offset
            inside = (slice(None), slice(r0, r0 + grid.rows), slice(c0, c0 + grid.cols))
        for _ in range(self.iterations):
            blurred = grid.inverse(grid.forward(estimate) * self.otf)      # Iⁿ ⊗ K
            np.maximum(blurred, _TINY, out=blurred)
            ratio = np.divide(padded, blurred, out=blurred)                 # B ⊘ (Iⁿ ⊗ K)
            if self.normaliser is not None:
                kept = ratio[inside].copy()
                ratio[:] = 0
                ratio[inside] = kept
            estimate *= grid.inverse(grid.forward(ratio) * self.conj_otf)   # (…) ⊗ K̂ ⊙ Iⁿ, eq 13
            if self.normaliser is not None:
                estimate *= self.normaliser                                 # ⊘ (M ⊗ K̂)
            np.maximum(estimate, 0, out=estimate)   # FFT round-off must not make it negative
        return estimate
