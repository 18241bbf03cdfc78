"""The tests' brute-force splat: bilinear, equal weights, written once (independent of eye_vision.psf).

Imported by the vision tests (``from vision_splat import ...``; pytest puts ``tests/`` on the path).
"""

from __future__ import annotations

import math

import numpy as np


def bilinear_splat(rows: np.ndarray, cols: np.ndarray, *, margin: int = 1) -> tuple[np.ndarray, float]:
    """Equal-weight bilinear splat of content shifts into the ``(2q+1)²`` layout centred on zero shift.

    Returns the kernel (the share of the samples on each pixel, summing to 1 less the spill)
    and the spill: the share that fell in a ``margin`` beyond the layout (0 when q is right).
    """
    rows, cols = np.asarray(rows, float), np.asarray(cols, float)
    q = max(math.ceil(np.abs(rows).max()), math.ceil(np.abs(cols).max()))
    size = 2 * q + 1
    big = np.zeros((size + margin, size + margin))
    r, c = rows + q, cols + q
    r0, c0 = np.floor(r).astype(int), np.floor(c).astype(int)
    fr, fc = r - r0, c - c0
    for dr, dc, share in ((0, 0, (1 - fr) * (1 - fc)), (0, 1, (1 - fr) * fc),
                          (1, 0, fr * (1 - fc)), (1, 1, fr * fc)):
        np.add.at(big, (r0 + dr, c0 + dc), share / rows.size)
    kernel = big[:size, :size].copy()
    return kernel, float(big.sum() - kernel.sum())


def renderer_kernel(pan_deg: np.ndarray, start_deg: float, focal_length_px: float) -> np.ndarray:
    """The renderer's own pan kernel: its sub-exposure angles, eq 20 at the centre, sum 1."""
    shift = -focal_length_px * np.tan(np.radians(np.asarray(pan_deg) - start_deg))
    kernel, _ = bilinear_splat(np.zeros_like(shift), shift)
    return kernel / kernel.sum()
