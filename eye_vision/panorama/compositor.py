"""Warping frames onto the canvas and compositing them, one at a time or all at once.

:class:`Compositor` is the incremental mode: each frame is warped and fed to the
``cv2.detail`` blender as it arrives (from a frame callback, as the thesis stitched each
new frame onto the panorama so far), and :meth:`Compositor.panorama` returns the
panorama of the frames so far at any time.  :func:`composite` is the batch mode over the
same steps, so both give the same image.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from eye_vision.camera import Camera
from eye_vision.panorama.blending import from_blend_output, gain_for, make_blender, to_blend_input
from eye_vision.panorama.placement import Placement
from eye_vision.panorama.projection import Canvas

__all__ = ["INTERPOLATIONS", "Compositor", "Tile", "composite", "warp_tile"]

INTERPOLATIONS = {"linear": cv2.INTER_LINEAR, "cubic": cv2.INTER_CUBIC}


@dataclass(frozen=True, eq=False)
class Tile:
    """One frame warped onto the canvas: ``image`` (as warped, or int16 with 3 channels once
    scaled for the blenders) and ``mask`` (uint8, 255 where the frame covers) with top-left
    ``corner`` = (x, y) on the canvas.

    Examples
    --------
    >>> import numpy as np
    >>> from eye_vision.panorama import Tile
    >>> Tile((3, 4), np.zeros((2, 2)), np.full((2, 2), 255, np.uint8)).corner
    (3, 4)
    """

    corner: tuple[int, int]
    image: np.ndarray
    mask: np.ndarray


def warp_tile(image: np.ndarray, placement: Placement, camera: Camera, canvas: Canvas,
              warper: cv2.PyRotationWarper, *, interpolation: str = "linear",
              margin: tuple[int, int] = (0, 0)) -> Tile | None:
    """Project a frame (any dtype OpenCV remaps) through the rotation of ``placement``
    (eq 28) onto the canvas; ``None`` if it misses the canvas.

    ``margin = (rows, cols)`` leaves that many source pixels at each border out of the
    coverage mask (a deblurred frame is unreliable within its PSF's reach of the border:
    the content beyond it was never seen).

    Examples
    --------
    >>> import numpy as np, eye_vision as ev
    >>> from eye_vision.panorama import Canvas, Placement
    >>> from eye_vision.panorama.compositor import warp_tile
    >>> cam = ev.Camera(64, 48, 50.0)
    >>> canvas = Canvas.covering([Placement(0.0)], cam)
    >>> tile = warp_tile(np.ones((48, 64, 3), np.int16), Placement(0.0), cam, canvas, canvas.warper())
    >>> tile.corner, tile.image.shape[:2] == canvas.shape, int(tile.mask.min())
    ((0, 0), True, 255)
    """
    rows, cols = image.shape[:2]
    mr, mc = (int(v) for v in margin)
    if 2 * mr >= rows or 2 * mc >= cols or mr < 0 or mc < 0:
        raise ValueError(f"margin={margin!r} must be >= 0 and leave part of the {rows}x{cols} frame")
    if canvas.projection == "plane":
        return _warp_planar(image, placement, camera, canvas, interpolation, (mr, mc))
    roi, xmap, ymap = warper.buildMaps((cols, rows), canvas.intrinsics(camera), canvas.rotation(placement))
    cx, cy, cw, ch = canvas.roi
    x0, y0 = max(roi[0], cx), max(roi[1], cy)
    x1 = min(roi[0] + xmap.shape[1], cx + cw)
    y1 = min(roi[1] + xmap.shape[0], cy + ch)
    if x1 <= x0 or y1 <= y0:
        return None
    window = (slice(y0 - roi[1], y1 - roi[1]), slice(x0 - roi[0], x1 - roi[0]))
    xmap, ymap = xmap[window], ymap[window]
    warped = cv2.remap(image, xmap, ymap, INTERPOLATIONS[interpolation], borderMode=cv2.BORDER_REFLECT)
    # covered where the source position lies inside the frame (less the margin)
    mask = cv2.bitwise_and(cv2.inRange(xmap, float(mc), cols - 1.0 - mc),
                           cv2.inRange(ymap, float(mr), rows - 1.0 - mr))
    if not mask.any():
        return None
    return Tile((x0 - cx, y0 - cy), warped, mask)


def _warp_planar(image: np.ndarray, placement: Placement, camera: Camera, canvas: Canvas,
                 interpolation: str, margin: tuple[int, int]) -> Tile | None:
    """The plane warper's mapping is the homography ``C_canvas R C⁻¹`` (eq 28): one
    ``cv2.warpPerspective`` (float64 matrix) instead of building and applying maps."""
    rows, cols = image.shape[:2]
    k = camera.intrinsic_matrix
    rotation = Camera.rotation(*canvas.reference).T @ placement.rotation()
    to_canvas = np.array([[canvas.scale, 0.0, -canvas.roi[0]], [0.0, canvas.scale, -canvas.roi[1]],
                          [0.0, 0.0, 1.0]]) @ rotation @ np.linalg.inv(k)
    mr, mc = margin
    corners = np.array([[mc, mr, 1.0], [cols - 1.0 - mc, mr, 1.0], [cols - 1.0 - mc, rows - 1.0 - mr, 1.0],
                        [mc, rows - 1.0 - mr, 1.0]]) @ to_canvas.T
    if np.any(corners[:, 2] <= 0):
        raise ValueError(f"placement {placement} looks away from the planar canvas (more than 90 deg "
                         f"from its reference); use projection='cylindrical' or 'spherical'")
    points = corners[:, :2] / corners[:, 2:]
    height, width = canvas.shape
    x0 = max(int(np.floor(points[:, 0].min())), 0)
    y0 = max(int(np.floor(points[:, 1].min())), 0)
    x1 = min(int(np.ceil(points[:, 0].max())) + 1, width)
    y1 = min(int(np.ceil(points[:, 1].max())) + 1, height)
    if x1 <= x0 or y1 <= y0:
        return None
    shifted = np.array([[1.0, 0.0, -x0], [0.0, 1.0, -y0], [0.0, 0.0, 1.0]]) @ to_canvas
    warped = cv2.warpPerspective(image, shifted, (x1 - x0, y1 - y0), flags=INTERPOLATIONS[interpolation],
                                 borderMode=cv2.BORDER_REFLECT)
    mask = np.zeros((y1 - y0, x1 - x0), np.uint8)
    # the frame's (margin-shrunk) rectangle maps to a convex quadrilateral; 4 fractional bits
    cv2.fillConvexPoly(mask, np.rint((points - [x0, y0]) * 16).astype(np.int32), 255, cv2.LINE_8, 4)
    if not mask.any():
        return None
    return Tile((x0, y0), warped, mask)


class Compositor:
    """Incremental panorama on a fixed canvas (the placements are known in advance from
    the model, so the canvas is too).

    Parameters
    ----------
    canvas : Canvas
        The grid (e.g. :meth:`Canvas.covering` of the planned placements).
    camera : Camera
        The frames' intrinsics.
    dtype : numpy dtype
        The frames' dtype (the panorama has it too; float64 stays float64, float32 otherwise).
    channels : {1, 3}
        The frames' channels.
    value_range : float or None
        Largest pixel magnitude expected (integer dtypes: their maximum by default; give
        the sensor's range, e.g. 4095 for 12-bit data in uint16, to keep its precision).
        :func:`~eye_vision.stitch` uses the peak of the frames it blends: pass the same to
        get its result incrementally.
    max_overlap : int
        Most frames that will cover one pixel (sets the int16 gain of the blenders;
        :meth:`for_plan` counts it from the planned placements).
    blend : {"feather", "multiband", "none"}
        :mod:`~eye_vision.panorama.blending`.
    sharpness, bands
        Feather ramp (1/pixels) and multi-band band count.
    interpolation : {"linear", "cubic"}
        Resampling of the warp.

    Examples
    --------
    >>> import numpy as np, eye_vision as ev
    >>> from eye_vision.panorama import Canvas, Compositor, Placement
    >>> cam = ev.Camera(64, 48, 50.0)
    >>> plan = [Placement(0.0), Placement(20.0)]
    >>> comp = Compositor(Canvas.covering(plan, cam), cam, dtype=np.uint8, channels=1, max_overlap=2)
    >>> for placement in plan:
    ...     comp.add(np.full((48, 64), 200, np.uint8), placement)
    >>> image, covered = comp.panorama()
    >>> image.dtype, int(np.abs(image[covered] - 200.0).max()) <= 1, comp.n_frames  # int16 blending
    (dtype('uint8'), True, 2)
    """

    def __init__(self, canvas: Canvas, camera: Camera, *, dtype: np.dtype | type, channels: int,
                 value_range: float | None = None, max_overlap: int = 8, blend: str = "feather",
                 sharpness: float = 0.02,
                 bands: int = 5, interpolation: str = "linear") -> None:
        if interpolation not in INTERPOLATIONS:
            raise ValueError(f"interpolation={interpolation!r} must be one of {sorted(INTERPOLATIONS)}")
        if channels not in (1, 3):
            raise ValueError(f"channels={channels!r} must be 1 or 3")
        self._options = {"blend": blend, "sharpness": sharpness, "bands": bands}
        make_blender(**self._options)   # validates the options now, not at the first frame
        self.canvas, self.camera = canvas, camera
        self.dtype, self.channels = np.dtype(dtype), channels
        self.gain = gain_for(self.dtype, value_range, max_overlap)
        self.interpolation = interpolation
        self._warper = canvas.warper()
        self._tiles: list[Tile] = []
        self._live: cv2.detail.Blender | None = None
        self._done: tuple[np.ndarray, np.ndarray] | None = None

    @classmethod
    def for_plan(cls, plan: Sequence[Placement], camera: Camera, *, projection: str = "auto",
                 canvas: Canvas | None = None, **options) -> Compositor:
        """A compositor on the canvas covering ``plan`` (the placements to come).

        Examples
        --------
        >>> import numpy as np, eye_vision as ev
        >>> from eye_vision.panorama import Compositor, Placement
        >>> cam, plan = ev.Camera(64, 48, 50.0), [Placement(0.0), Placement(60.0)]
        >>> comp = Compositor.for_plan(plan, cam, dtype=np.uint8, channels=1)
        >>> comp.canvas.projection, comp.n_frames
        ('cylindrical', 0)
        """
        canvas = canvas if canvas is not None else Canvas.covering(plan, camera, projection=projection)
        # +1: refined placements may shift a frame over one more neighbour
        options.setdefault("max_overlap", canvas.max_overlap(plan, camera) + 1)
        return cls(canvas, camera, **options)

    @property
    def n_frames(self) -> int:
        """Frames composited so far."""
        return len(self._tiles)

    def _fresh_blender(self) -> cv2.detail.Blender:
        blender = make_blender(**self._options)
        blender.prepare((0, 0, self.canvas.roi[2], self.canvas.roi[3]))
        for tile in self._tiles:
            blender.feed(tile.image, tile.mask, tile.corner)
        return blender

    def add(self, frame: np.ndarray, placement: Placement, *, margin: tuple[int, int] = (0, 0)) -> None:
        """Warp ``frame`` by ``placement`` (eq 28) and blend it into the panorama, leaving
        ``margin = (rows, cols)`` source pixels at each border out (:func:`warp_tile`).

        Examples
        --------
        >>> import numpy as np, eye_vision as ev
        >>> from eye_vision.panorama import Compositor, Placement
        >>> cam = ev.Camera(64, 48, 50.0)
        >>> comp = Compositor.for_plan([Placement(0.0)], cam, dtype=np.uint8, channels=1)
        >>> comp.add(np.full((48, 64), 9, np.uint8), Placement(0.0), margin=(0, 8))
        >>> int(comp.panorama()[1].sum(axis=1).max())      # 64 - 2·8 columns covered
        48
        """
        if frame.dtype != self.dtype:
            raise TypeError(f"frame dtype {frame.dtype} differs from the compositor's {self.dtype}")
        if frame.shape[:2] != (self.camera.height, self.camera.width):
            raise ValueError(f"frame shape {frame.shape} does not match the camera "
                             f"({self.camera.height} rows x {self.camera.width} cols)")
        # warp in the frame's own dtype and channels (cheapest), then scale to the blenders' int16
        warped = warp_tile(np.ascontiguousarray(frame), placement, self.camera, self.canvas,
                           self._warper, interpolation=self.interpolation, margin=margin)
        tile = None if warped is None else Tile(warped.corner, to_blend_input(warped.image, self.gain),
                                                warped.mask)
        if tile is None:     # the frame falls outside the canvas: nothing to blend
            return
        if self._live is None:
            self._live = self._fresh_blender()
        self._live.feed(tile.image, tile.mask, tile.corner)
        self._tiles.append(tile)
        self._done = None

    def panorama(self) -> tuple[np.ndarray, np.ndarray]:
        """``(image, covered)`` of the frames so far; ``covered`` is a bool mask.

        The blender's final pass normalises in place, so a later :meth:`add` re-feeds the
        warped frames kept so far (cheap next to warping them again).

        Examples
        --------
        >>> import numpy as np, eye_vision as ev
        >>> from eye_vision.panorama import Compositor, Placement
        >>> cam, plan = ev.Camera(64, 48, 50.0), [Placement(0.0), Placement(10.0)]
        >>> comp = Compositor.for_plan(plan, cam, dtype=np.uint8, channels=1)
        >>> comp.add(np.full((48, 64), 9, np.uint8), plan[0])
        >>> first = int(comp.panorama()[1].sum())              # a preview after one frame
        >>> comp.add(np.full((48, 64), 9, np.uint8), plan[1])
        >>> first < int(comp.panorama()[1].sum())
        True
        """
        if self._done is None:
            blender = self._live if self._live is not None else self._fresh_blender()
            self._live = None
            blended, mask = blender.blend(None, None)
            image = from_blend_output(blended, self.gain, self.channels, self.dtype)
            covered = mask > 0
            image[~covered] = 0
            image.setflags(write=False)
            covered.setflags(write=False)
            self._done = (image, covered)
        return self._done


def composite(frames: Sequence[np.ndarray], placements: Sequence[Placement], canvas: Canvas,
              camera: Camera, **options) -> tuple[np.ndarray, np.ndarray]:
    """Batch mode: every frame through one :class:`Compositor` (same ``options``).

    Examples
    --------
    >>> import numpy as np, eye_vision as ev
    >>> from eye_vision.panorama import Canvas, Placement, composite
    >>> cam, plan = ev.Camera(64, 48, 50.0), [Placement(0.0), Placement(30.0)]
    >>> image, covered = composite([np.ones((48, 64), np.float32)] * 2, plan,
    ...                            Canvas.covering(plan, cam), cam, value_range=1.0)
    >>> image.dtype, round(float(image[covered].mean()), 3)
    (dtype('float32'), 1.0)
    """
    if len(frames) != len(placements):
        raise ValueError(f"{len(frames)} frames but {len(placements)} placements")
    first = np.asarray(frames[0])
    channels = 1 if first.ndim == 2 else first.shape[2]
    compositor = Compositor.for_plan(placements, camera, canvas=canvas, dtype=first.dtype,
                                     channels=channels, **options)
    for frame, placement in zip(frames, placements, strict=True):
        compositor.add(frame, placement)
    return compositor.panorama()
