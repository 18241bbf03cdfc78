"""Seam removal through OpenCV's ``cv2.detail`` blenders.

``"feather"`` weights every frame by its distance to its own border (``FeatherBlender``,
weights ramp over ``1 / sharpness`` pixels), ``"multiband"`` blends each Laplacian band
over a width matched to its scale (``MultiBandBlender``, Burt & Adelson), and ``"none"``
pastes each frame over the ones before it, as the thesis did (§5.4: "a newly obtained
image was stitched on top of the existing panoramic image").  Feather and multi-band are
weighted sums, so their result does not depend on the order frames arrive in.

The blenders take 3-channel ``int16`` images and accumulate the weighted sum of every
frame covering a pixel in ``int16`` too (weights reach 1 inside each frame), so the gain
from frame units (:func:`gain_for`) is ``32767 / (1.1 · value_range · max_overlap)``: the
sum of ``max_overlap`` frames with 10 % overshoot (deblurring ringing) cannot saturate.
:func:`to_blend_input` applies it, :func:`from_blend_output` undoes it; the blenders'
rounding is about one int16 unit, 0.15 grey levels for 17 overlapping 8-bit frames.
"""

from __future__ import annotations

import cv2
import numpy as np

__all__ = ["BLENDS", "from_blend_output", "gain_for", "make_blender", "to_blend_input"]

BLENDS = ("feather", "multiband", "none")
_FULL_SCALE = 32767.0
_OVERSHOOT = 1.1       # deconvolution may overshoot the frames' range a little


def make_blender(blend: str, *, sharpness: float = 0.02, bands: int = 5) -> cv2.detail.Blender:
    """A fresh ``cv2.detail`` blender of kind ``blend``.

    Examples
    --------
    >>> from eye_vision.panorama.blending import make_blender
    >>> type(make_blender("feather")).__name__, type(make_blender("multiband")).__name__
    ('FeatherBlender', 'MultiBandBlender')
    """
    if blend == "feather":
        if not (isinstance(sharpness, (int, float)) and sharpness > 0):
            raise ValueError(f"sharpness={sharpness!r} must be a positive number (1/pixels)")
        return cv2.detail.FeatherBlender(float(sharpness))
    if blend == "multiband":
        if isinstance(bands, bool) or not isinstance(bands, int) or not 1 <= bands <= 10:
            raise ValueError(f"bands={bands!r} must be an integer in [1, 10]")
        return cv2.detail.MultiBandBlender(0, bands)
    if blend == "none":
        return cv2.detail.Blender_createDefault(cv2.detail.Blender_NO)
    raise ValueError(f"blend={blend!r} must be one of {BLENDS}")


def gain_for(dtype: np.dtype, value_range: float | None, max_overlap: int = 1) -> float:
    """Gain from frame units to the blenders' int16 units.

    Examples
    --------
    >>> import numpy as np
    >>> from eye_vision.panorama.blending import gain_for
    >>> round(gain_for(np.dtype(np.uint8), None, 17), 3), round(gain_for(np.dtype(np.float32), 1.0), 1)
    (6.872, 29788.2)
    """
    if value_range is None:
        if not np.issubdtype(dtype, np.integer):
            raise ValueError(f"value_range=None: float frames ({dtype}) need the value range "
                             f"(e.g. 1.0 or 255.0) to be given")
        value_range = float(np.iinfo(dtype).max)
    if not (np.isfinite(value_range) and value_range > 0):
        raise ValueError(f"value_range={value_range!r} must be a positive number")
    if isinstance(max_overlap, bool) or not isinstance(max_overlap, int) or max_overlap < 1:
        raise ValueError(f"max_overlap={max_overlap!r} must be a positive integer (frames)")
    return _FULL_SCALE / (_OVERSHOOT * float(value_range) * max_overlap)


def to_blend_input(frame: np.ndarray, gain: float) -> np.ndarray:
    """``frame`` (rows, cols[, 1|3]) as a 3-channel int16 image times ``gain``.

    Examples
    --------
    >>> import numpy as np
    >>> from eye_vision.panorama.blending import to_blend_input
    >>> x = to_blend_input(np.full((2, 3), 0.5, np.float32), 100.0)
    >>> x.shape, x.dtype, int(x[0, 0, 0])
    ((2, 3, 3), dtype('int16'), 50)
    """
    image = frame[..., 0] if frame.ndim == 3 and frame.shape[2] == 1 else frame
    if image.ndim == 2:   # the blenders are 3-channel: one plane, three times
        plane = cv2.multiply(np.ascontiguousarray(image), float(gain), dtype=cv2.CV_16S)
        return cv2.merge([plane, plane, plane])
    return cv2.multiply(np.ascontiguousarray(image), (float(gain),) * 3 + (0.0,), dtype=cv2.CV_16S)


def from_blend_output(image: np.ndarray, gain: float, channels: int, dtype: np.dtype) -> np.ndarray:
    """Undo :func:`to_blend_input`: ``channels`` 1 gives (rows, cols); integers are rounded
    and held to their range, floats come back as float32 (float64 stays float64).

    Examples
    --------
    >>> import numpy as np
    >>> from eye_vision.panorama.blending import from_blend_output
    >>> y = from_blend_output(np.full((2, 3, 3), 50, np.int16), 100.0, 1, np.dtype(np.float32))
    >>> y.shape, y.dtype, float(y[0, 0])
    ((2, 3), dtype('float32'), 0.5)
    """
    work = image[..., 0] if channels == 1 else image
    values = work.astype(np.float32) / np.float32(gain)
    if np.issubdtype(dtype, np.integer):
        info = np.iinfo(dtype)
        return np.clip(np.rint(values), info.min, info.max).astype(dtype)
    return values.astype(np.float64) if dtype == np.float64 else values
