"""Running weighted sums that blend warped frames onto the canvas, one frame at a time.

Each accumulator is fed a frame's tile (its image, its coverage mask and its corner on the
canvas) and can give the panorama of the frames fed so far at any time, without being
consumed: feeding costs the tile's size, whatever the number of frames before it, so an
incremental panorama is as cheap as a batch one and gives the same image.  The weights
and pyramids are OpenCV's (``cv2.detail.createWeightMap``, the feather weights of
``cv2.detail.FeatherBlender``; ``cv2.detail.createLaplacePyr`` /
``restoreImageFromLaplacePyr``, the pyramids of ``cv2.detail.MultiBandBlender``); the sums
are float32 (the ``cv2.detail`` blenders sum in int16 and truncate every weighted frame).

* :class:`FeatherSum` — each frame weighted by ``min(1, sharpness · distance to its border)``;
* :class:`BandSum` — multi-band (Burt & Adelson): each Laplacian level blended with the
  weights smoothed to its scale; the weights are the feathered masks (default) or the
  binary masks (``cv2.detail.MultiBandBlender``'s, which give a hard step at every frame
  border in the finest band — the reason it scored below feathering, docs/vision.md);
* :class:`PasteOver` — later frames over earlier ones, as the thesis did (§5.4).
"""

from __future__ import annotations

import cv2
import numpy as np

__all__ = ["BLENDS", "BandSum", "FeatherSum", "PasteOver", "feather_weight", "make_accumulator"]

_EPS = 1e-5            # weights below this leave a pixel uncovered (FeatherBlender's WEIGHT_EPS)


def _as_float(image: np.ndarray) -> np.ndarray:
    """(rows, cols, channels) float32 view or copy of a tile image."""
    work = image.astype(np.float32, copy=False)
    return work if work.ndim == 3 else work[..., None]


def feather_weight(mask: np.ndarray, sharpness: float) -> np.ndarray:
    """``cv2.detail.createWeightMap`` of ``mask`` framed by one empty pixel:
    ``min(1, sharpness · L1 distance to the edge of the coverage)`` — the tile's own border
    counts as an edge (``FeatherBlender`` alone would weight a tile covering its whole box
    1 everywhere, a hard seam).

    Examples
    --------
    >>> import numpy as np
    >>> from eye_vision.panorama.accumulators import feather_weight
    >>> feather_weight(np.full((3, 7), 255, np.uint8), 0.25)[1].tolist()
    [0.25, 0.5, 0.5, 0.5, 0.5, 0.5, 0.25]
    """
    framed = cv2.copyMakeBorder(mask, 1, 1, 1, 1, cv2.BORDER_CONSTANT, value=0)
    weight = cv2.detail.createWeightMap(framed, float(sharpness), np.empty(framed.shape, np.float32))
    return np.ascontiguousarray(weight[1:-1, 1:-1])


class FeatherSum:
    """Feathered running sum on a ``(rows, cols)`` canvas with ``channels`` channels.

    Examples
    --------
    >>> import numpy as np
    >>> from eye_vision.panorama.accumulators import FeatherSum
    >>> acc = FeatherSum((4, 6), 1, sharpness=0.5)
    >>> acc.feed(np.full((4, 4), 10.0), np.full((4, 4), 255, np.uint8), (0, 0))
    >>> acc.feed(np.full((4, 4), 20.0), np.full((4, 4), 255, np.uint8), (2, 0))
    >>> image, covered = acc.result()
    >>> image[1, :, 0].round(1).tolist(), bool(covered.all())     # ramps of 1/sharpness px
    ([10.0, 10.0, 13.3, 16.7, 20.0, 20.0], True)
    """

    def __init__(self, shape: tuple[int, int], channels: int, *, sharpness: float = 0.02) -> None:
        self.sum = np.zeros((*shape, channels), np.float32)
        self.weight = np.zeros(shape, np.float32)
        self.sharpness = float(sharpness)
        self._buffer = np.empty((0, 0, channels), np.float32)

    def feed(self, image: np.ndarray, mask: np.ndarray, corner: tuple[int, int]) -> None:
        """Add ``image`` (rows, cols[, channels]) where ``mask`` (uint8) is set, top-left at ``corner``.

        Examples
        --------
        >>> import numpy as np
        >>> from eye_vision.panorama.accumulators import FeatherSum
        >>> acc = FeatherSum((8, 8), 1)
        >>> acc.feed(np.full((8, 4), 3.0), np.full((8, 4), 255, np.uint8), (4, 0))
        >>> image, covered = acc.result()
        >>> float(image[4, 5, 0]), int(covered.sum()), image.shape
        (3.0, 32, (8, 8, 1))
        """
        x, y = corner
        rows, cols = mask.shape
        weight = feather_weight(mask, self.sharpness)
        box = (slice(y, y + rows), slice(x, x + cols))
        scratch = self._scratch(rows, cols)
        scratch[...] = image.reshape(rows, cols, -1)         # cast once (accumulateProduct wants one type)
        channels = self.sum.shape[2]
        weights = weight if channels == 1 else cv2.merge((weight,) * channels)
        # sum += image · weight in one OpenCV pass, in place on the tile's box of the canvas
        cv2.accumulateProduct(scratch[..., 0] if channels == 1 else scratch, weights,
                              self.sum[box][..., 0] if channels == 1 else self.sum[box])
        cv2.accumulate(weight, self.weight[box])

    def _scratch(self, rows: int, cols: int) -> np.ndarray:
        """A reused float32 buffer of at least ``(rows, cols, channels)``."""
        if self._buffer.shape[0] < rows or self._buffer.shape[1] < cols:
            self._buffer = np.empty((max(rows, self._buffer.shape[0]), max(cols, self._buffer.shape[1]),
                                     self.sum.shape[2]), np.float32)
        return self._buffer[:rows, :cols]

    def result(self) -> tuple[np.ndarray, np.ndarray]:
        """``(image, covered)``: the normalised sum (float32, zero where uncovered) and the mask.

        Examples
        --------
        >>> import numpy as np
        >>> from eye_vision.panorama.accumulators import FeatherSum
        >>> acc = FeatherSum((8, 8), 1)
        >>> acc.feed(np.full((8, 4), 3.0), np.full((8, 4), 255, np.uint8), (4, 0))
        >>> image, covered = acc.result()
        >>> float(image[4, 5, 0]), int(covered.sum()), image.shape
        (3.0, 32, (8, 8, 1))
        """
        covered = self.weight > _EPS
        image = np.zeros_like(self.sum)
        np.divide(self.sum, self.weight[..., None], out=image, where=covered[..., None])
        return image, covered


class PasteOver:
    """Later frames pasted over earlier ones (no blending; the thesis's §5.4).

    Examples
    --------
    >>> import numpy as np
    >>> from eye_vision.panorama.accumulators import PasteOver
    >>> acc = PasteOver((2, 3), 1)
    >>> acc.feed(np.ones((2, 2)), np.full((2, 2), 255, np.uint8), (0, 0))
    >>> acc.feed(np.full((2, 2), 5.0), np.full((2, 2), 255, np.uint8), (1, 0))
    >>> acc.result()[0][0, :, 0].tolist()
    [1.0, 5.0, 5.0]
    """

    def __init__(self, shape: tuple[int, int], channels: int) -> None:
        self.image = np.zeros((*shape, channels), np.float32)
        self.covered = np.zeros(shape, bool)

    def feed(self, image: np.ndarray, mask: np.ndarray, corner: tuple[int, int]) -> None:
        """Paste ``image`` where ``mask`` is set, top-left at ``corner``.

        Examples
        --------
        >>> import numpy as np
        >>> from eye_vision.panorama.accumulators import PasteOver
        >>> acc = PasteOver((8, 8), 1)
        >>> acc.feed(np.full((8, 4), 3.0), np.full((8, 4), 255, np.uint8), (4, 0))
        >>> image, covered = acc.result()
        >>> float(image[4, 5, 0]), int(covered.sum()), image.shape
        (3.0, 32, (8, 8, 1))
        """
        x, y = corner
        rows, cols = mask.shape
        box = (slice(y, y + rows), slice(x, x + cols))
        inside = mask > 0
        np.copyto(self.image[box], _as_float(image), where=inside[..., None])
        self.covered[box] |= inside

    def result(self) -> tuple[np.ndarray, np.ndarray]:
        """``(image, covered)`` (copies).

        Examples
        --------
        >>> import numpy as np
        >>> from eye_vision.panorama.accumulators import PasteOver
        >>> acc = PasteOver((8, 8), 1)
        >>> acc.feed(np.full((8, 4), 3.0), np.full((8, 4), 255, np.uint8), (4, 0))
        >>> image, covered = acc.result()
        >>> float(image[4, 5, 0]), int(covered.sum()), image.shape
        (3.0, 32, (8, 8, 1))
        """
        return self.image.copy(), self.covered.copy()


class BandSum:
    """Multi-band running sum: ``bands`` Laplacian levels, each summed with its weights.

    Parameters
    ----------
    shape, channels
        Canvas ``(rows, cols)`` and channels.
    bands : int
        Pyramid levels below the full resolution (``cv2.detail.MultiBandBlender``'s
        ``num_bands``); the coarsest level blends over ``2**bands`` pixels.
    weights : {"feather", "mask"}
        Level-0 weights: the feathered masks (:class:`FeatherSum`'s) or the binary masks.
    sharpness : float
        Feather ramp, 1/pixels (``weights="feather"``).

    Examples
    --------
    >>> import numpy as np
    >>> from eye_vision.panorama.accumulators import BandSum
    >>> acc = BandSum((16, 24), 1, bands=2)
    >>> acc.feed(np.full((16, 16), 10.0), np.full((16, 16), 255, np.uint8), (0, 0))
    >>> acc.feed(np.full((16, 16), 10.0), np.full((16, 16), 255, np.uint8), (8, 0))
    >>> image, covered = acc.result()
    >>> round(float(np.abs(image - 10).max()), 4), bool(covered.all())
    (0.0, True)
    """

    def __init__(self, shape: tuple[int, int], channels: int, *, bands: int = 5, weights: str = "feather",
                 sharpness: float = 0.02) -> None:
        if weights not in ("feather", "mask"):
            raise ValueError(f"weights={weights!r} must be 'feather' or 'mask'")
        self.shape, self.bands, self.weights = shape, int(bands), weights
        self.sharpness = float(sharpness)
        step = 1 << self.bands
        rows, cols = (-(-shape[0] // step) * step, -(-shape[1] // step) * step)
        self.levels = [np.zeros((rows >> i, cols >> i, channels), np.float32) for i in range(self.bands + 1)]
        self.level_weights = [np.zeros((rows >> i, cols >> i), np.float32) for i in range(self.bands + 1)]

    def feed(self, image: np.ndarray, mask: np.ndarray, corner: tuple[int, int]) -> None:
        """Add the Laplacian pyramid of ``image`` (reflect-padded to a region aligned to the
        coarsest level, 3 coarse pixels beyond the tile) times its weights' Gaussian pyramid.

        Examples
        --------
        >>> import numpy as np
        >>> from eye_vision.panorama.accumulators import BandSum
        >>> acc = BandSum((8, 8), 1, bands=2)
        >>> acc.feed(np.full((8, 4), 3.0), np.full((8, 4), 255, np.uint8), (4, 0))
        >>> image, covered = acc.result()
        >>> float(image[4, 5, 0]), int(covered.sum()), image.shape
        (3.0, 32, (8, 8, 1))
        """
        x, y = corner
        rows, cols = mask.shape
        step, gap = 1 << self.bands, 3 << self.bands
        full_rows, full_cols = self.level_weights[0].shape
        y0, x0 = max(0, y - gap) // step * step, max(0, x - gap) // step * step
        y1 = min(full_rows, -(-(y + rows + gap) // step) * step)
        x1 = min(full_cols, -(-(x + cols + gap) // step) * step)
        pads = (y - y0, y1 - y - rows, x - x0, x1 - x - cols)
        work = _as_float(image)
        padded = cv2.copyMakeBorder(work, *pads, cv2.BORDER_REFLECT)
        if padded.ndim == 2:
            padded = padded[..., None]
        if self.weights == "feather":
            weight = feather_weight(mask, self.sharpness)
        else:
            weight = (mask > 0).astype(np.float32)
        weight = cv2.copyMakeBorder(weight, *pads, cv2.BORDER_CONSTANT, value=0)
        pyramid = cv2.detail.createLaplacePyr(padded, self.bands, None)
        for i in range(self.bands + 1):
            level = pyramid[i].get() if isinstance(pyramid[i], cv2.UMat) else pyramid[i]
            if level.ndim == 2:
                level = level[..., None]
            if i > 0:
                weight = cv2.pyrDown(weight)
            box = (slice(y0 >> i, (y0 >> i) + weight.shape[0]), slice(x0 >> i, (x0 >> i) + weight.shape[1]))
            self.levels[i][box] += level * weight[..., None]
            self.level_weights[i][box] += weight

    def result(self) -> tuple[np.ndarray, np.ndarray]:
        """``(image, covered)``: every level normalised by its weights, the pyramid collapsed
        (``cv2.detail.restoreImageFromLaplacePyr``) and cropped to the canvas.

        Examples
        --------
        >>> import numpy as np
        >>> from eye_vision.panorama.accumulators import BandSum
        >>> acc = BandSum((8, 8), 1, bands=2)
        >>> acc.feed(np.full((8, 4), 3.0), np.full((8, 4), 255, np.uint8), (4, 0))
        >>> image, covered = acc.result()
        >>> float(image[4, 5, 0]), int(covered.sum()), image.shape
        (3.0, 32, (8, 8, 1))
        """
        normalised = []
        for level, weight in zip(self.levels, self.level_weights, strict=True):
            out = level / (weight[..., None] + np.float32(_EPS))
            normalised.append(out[..., 0] if out.shape[2] == 1 else out)
        image = cv2.detail.restoreImageFromLaplacePyr(normalised)[0]
        image = image.get() if isinstance(image, cv2.UMat) else image
        if image.ndim == 2:
            image = image[..., None]
        rows, cols = self.shape
        covered = self.level_weights[0][:rows, :cols] > _EPS
        image = np.ascontiguousarray(image[:rows, :cols])
        image[~covered] = 0
        return image, covered


BLENDS = ("feather", "multiband", "none")


def make_accumulator(blend: str, shape: tuple[int, int], channels: int, *, sharpness: float = 0.02,
                     bands: int = 5, band_weights: str = "feather"):
    """The accumulator of ``blend`` (:data:`BLENDS`), options checked.

    Examples
    --------
    >>> from eye_vision.panorama.accumulators import make_accumulator
    >>> type(make_accumulator("multiband", (8, 8), 3)).__name__
    'BandSum'
    >>> make_accumulator("feather", (8, 8), 1, sharpness=0)
    Traceback (most recent call last):
    ...
    ValueError: sharpness=0 must be a positive number (1/pixels)
    """
    if isinstance(sharpness, bool) or not isinstance(sharpness, (int, float)) or not sharpness > 0:
        raise ValueError(f"sharpness={sharpness!r} must be a positive number (1/pixels)")
    if blend == "feather":
        return FeatherSum(shape, channels, sharpness=sharpness)
    if blend == "multiband":
        if isinstance(bands, bool) or not isinstance(bands, int) or not 1 <= bands <= 10:
            raise ValueError(f"bands={bands!r} must be an integer in [1, 10]")
        return BandSum(shape, channels, bands=bands, weights=band_weights, sharpness=sharpness)
    if blend == "none":
        return PasteOver(shape, channels)
    raise ValueError(f"blend={blend!r} must be one of {BLENDS}")
