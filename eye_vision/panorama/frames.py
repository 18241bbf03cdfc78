"""Validation of the frames handed to the stitcher (one rule set for the API and the CLI)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from eye_vision.camera import Camera

__all__ = ["FrameSet", "check_frames"]

_DTYPES = (np.uint8, np.uint16, np.float32, np.float64)


@dataclass(frozen=True, eq=False)
class FrameSet:
    """Validated frames: same shape and dtype, 1 or 3 channels, finite.

    Attributes
    ----------
    frames : tuple of ndarray
        The frames, in exposure order (not copied).
    channels : int
        1 (``(rows, cols)`` or ``(rows, cols, 1)``) or 3.
    dtype : numpy.dtype
        Their common dtype.
    value_range : float
        Integer dtypes: the dtype's maximum; floats: the largest magnitude found.

    Examples
    --------
    >>> import numpy as np
    >>> from eye_vision.panorama.frames import check_frames
    >>> check_frames([np.full((2, 2, 3), 0.5, np.float32)]).value_range
    0.5
    """

    frames: tuple[np.ndarray, ...]
    channels: int
    dtype: np.dtype
    value_range: float


def check_frames(frames: Sequence[np.ndarray], camera: Camera | None = None) -> FrameSet:
    """Check ``frames`` and describe them, or raise naming the rule broken.

    Examples
    --------
    >>> import numpy as np
    >>> from eye_vision.panorama.frames import check_frames
    >>> fs = check_frames([np.zeros((4, 6), np.uint8)] * 2)
    >>> fs.channels, fs.dtype, fs.value_range
    (1, dtype('uint8'), 255.0)
    >>> check_frames([np.zeros((4, 6)), np.zeros((4, 5))])
    Traceback (most recent call last):
    ...
    ValueError: frames[1] has shape (4, 5) but frames[0] has (4, 6): all frames must have one size
    """
    if isinstance(frames, np.ndarray) and frames.ndim in (3, 4) and frames.dtype != object:
        frames = list(frames)
    try:
        frames = tuple(frames)
    except TypeError:
        raise TypeError(f"frames={type(frames).__name__} must be a sequence of images") from None
    if not frames:
        raise ValueError("frames is empty: at least one image is needed")
    for i, frame in enumerate(frames):
        if not isinstance(frame, np.ndarray):
            raise TypeError(f"frames[{i}] is a {type(frame).__name__}, not a numpy array")
        if frame.dtype not in _DTYPES:
            raise TypeError(f"frames[{i}] has dtype {frame.dtype}; use uint8, uint16, float32 "
                            f"or float64")
        if frame.ndim not in (2, 3) or (frame.ndim == 3 and frame.shape[2] not in (1, 3)):
            raise ValueError(f"frames[{i}] has shape {frame.shape}; an image is (rows, cols) or "
                             f"(rows, cols, 1|3)")
        if frame.shape != frames[0].shape:
            raise ValueError(f"frames[{i}] has shape {frame.shape} but frames[0] has "
                             f"{frames[0].shape}: all frames must have one size")
        if frame.dtype != frames[0].dtype:
            raise TypeError(f"frames[{i}] has dtype {frame.dtype} but frames[0] has "
                            f"{frames[0].dtype}: all frames must have one dtype")
    rows, cols = frames[0].shape[:2]
    if camera is not None and (cols, rows) != (camera.width, camera.height):
        raise ValueError(f"frames are {cols}x{rows} (cols x rows) but the camera is "
                         f"{camera.width}x{camera.height}")
    dtype = frames[0].dtype
    if np.issubdtype(dtype, np.integer):
        value_range = float(np.iinfo(dtype).max)
    else:
        peaks = [float(np.max(np.abs(f))) for f in frames]
        for i, peak in enumerate(peaks):
            if not np.isfinite(peak):
                raise ValueError(f"frames[{i}] has non-finite pixels (NaN or inf)")
        value_range = max(peaks) if max(peaks) > 0 else 1.0   # all-black frames: any scale
    channels = 1 if frames[0].ndim == 2 else frames[0].shape[2]
    return FrameSet(frames, channels, np.dtype(dtype), value_range)
