"""Validation of deconvolution inputs: one-line errors naming the argument, the rule, the value."""

from __future__ import annotations

import numpy as np

__all__ = ["check_frame", "check_psf", "frame_geometry"]


def check_psf(psf: np.ndarray) -> np.ndarray:
    """``psf`` as a float64 2-D kernel normalised to sum 1 (eq 24).

    Examples
    --------
    >>> from eye_vision.deblur.checks import check_psf
    >>> check_psf([[1, 3]]).tolist()
    [[0.25, 0.75]]
    """
    if np.iscomplexobj(psf):
        raise TypeError(f"psf dtype {np.asarray(psf).dtype} must be real (a kernel is an intensity)")
    try:
        kernel = np.array(psf, dtype=np.float64)
    except (TypeError, ValueError):
        raise TypeError(f"psf of type {type(psf).__name__} must be a numeric 2-D array") from None
    if kernel.ndim != 2:
        raise ValueError(f"psf must be 2-D (rows, cols), one kernel for every channel; "
                         f"got shape {kernel.shape}")
    if kernel.size == 0:
        raise ValueError(f"psf is empty (shape {kernel.shape})")
    if not np.all(np.isfinite(kernel)):
        raise ValueError("psf contains NaN or infinite values")
    if np.any(kernel < 0):
        raise ValueError(f"psf must be non-negative (min {float(kernel.min())!r})")
    total = float(kernel.sum())
    if not total > 0:
        raise ValueError(f"psf sums to {total!r} and cannot be normalised to 1")
    return kernel / total


def frame_geometry(shape: tuple[int, ...], name: str = "image") -> tuple[int, int, int]:
    """``(rows, cols, channels)`` of a ``(rows, cols)`` or ``(rows, cols, channels)`` frame.

    Examples
    --------
    >>> from eye_vision.deblur.checks import frame_geometry
    >>> frame_geometry((480, 640)), frame_geometry((480, 640, 3))
    ((480, 640, 0), (480, 640, 3))
    """
    if len(shape) not in (2, 3):
        raise ValueError(f"{name} shape {tuple(shape)} must be (rows, cols) or (rows, cols, channels)")
    if min(shape) < 1:
        raise ValueError(f"{name} shape {tuple(shape)} must not be empty")
    return (int(shape[0]), int(shape[1]), int(shape[2]) if len(shape) == 3 else 0)


def check_frame(image: np.ndarray, psf_shape: tuple[int, int]) -> np.ndarray:
    """``image`` as an array after the shape, dtype and finiteness rules.

    Examples
    --------
    >>> import numpy as np
    >>> from eye_vision.deblur.checks import check_frame
    >>> check_frame(np.zeros((4, 4), np.uint8), (3, 3)).dtype
    dtype('uint8')
    """
    array = np.asarray(image)
    if array.dtype == np.bool_ or not (np.issubdtype(array.dtype, np.integer)
                                        or np.issubdtype(array.dtype, np.floating)):
        raise TypeError(f"image dtype {array.dtype} must be an integer or floating type")
    rows, cols, _ = frame_geometry(array.shape)
    if psf_shape[0] > rows or psf_shape[1] > cols:
        raise ValueError(f"psf shape {tuple(psf_shape)} is larger than the image ({rows}, {cols})")
    if np.issubdtype(array.dtype, np.floating) and not np.all(np.isfinite(array)):
        raise ValueError("image contains NaN or infinite values")
    return array
