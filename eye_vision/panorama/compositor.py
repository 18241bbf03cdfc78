"""Warping frames onto the canvas and compositing them, one at a time or all at once.

:class:`Compositor` is the incremental mode: each frame is (optionally deblurred and
refined against the panorama so far,) warped and fed to a running weighted sum as it
arrives (from a frame callback, as the thesis stitched each new frame onto the panorama
so far), and :meth:`Compositor.panorama` returns the panorama of the frames so far at
any time.  :func:`composite` is the batch mode over the same steps, so both give the
same image.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from eye_vision.camera import Camera
from eye_vision.panorama.accumulators import make_accumulator
from eye_vision.panorama.placement import Placement
from eye_vision.panorama.projection import Canvas
from eye_vision.panorama.refinement import _grey, movable_columns, register_frame
from eye_vision.panorama.warping import INTERPOLATIONS, Tile, warp_tile

__all__ = ["Compositor", "composite"]


class Compositor:
    """Incremental panorama on a fixed canvas (the placements are known in advance from
    the model, so the canvas is too).

    Each :meth:`add` warps one frame and feeds it to a running weighted sum
    (:mod:`~eye_vision.panorama.accumulators`): its cost is the frame's, whatever the
    number of frames before it, and :meth:`panorama` can be called after any frame without
    consuming anything.  A frame may be deblurred first (``deblur=``, e.g. its
    :func:`~eye_vision.deconvolution_plan`) and its placement refined against the
    panorama so far (``band_deg=``).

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
        Pixel full scale (integer dtypes: their maximum by default; floats: 1.0), for the
        refinement's texture test.
    blend : {"feather", "multiband", "none"}
        :mod:`~eye_vision.panorama.accumulators`.
    sharpness, bands
        Feather ramp (1/pixels) and multi-band band count.
    band_weights : {"feather", "mask"}
        Multi-band level-0 weights (:class:`~eye_vision.panorama.accumulators.BandSum`).
    interpolation : {"linear", "cubic"}
        Resampling of the warp.

    Examples
    --------
    >>> import numpy as np, eye_vision as ev
    >>> from eye_vision.panorama import Canvas, Compositor, Placement
    >>> cam = ev.Camera(64, 48, 50.0)
    >>> plan = [Placement(0.0), Placement(20.0)]
    >>> comp = Compositor(Canvas.covering(plan, cam), cam, dtype=np.uint8, channels=1)
    >>> for placement in plan:
    ...     _ = comp.add(np.full((48, 64), 200, np.uint8), placement)
    >>> image, covered = comp.panorama()
    >>> image.dtype, int(np.abs(image[covered] - 200.0).max()), comp.n_frames
    (dtype('uint8'), 0, 2)
    """

    def __init__(self, canvas: Canvas, camera: Camera, *, dtype: np.dtype | type, channels: int,
                 value_range: float | None = None, blend: str = "feather",
                 sharpness: float = 0.02, bands: int = 5, band_weights: str = "feather",
                 interpolation: str = "linear") -> None:
        if interpolation not in INTERPOLATIONS:
            raise ValueError(f"interpolation={interpolation!r} must be one of {sorted(INTERPOLATIONS)}")
        if channels not in (1, 3):
            raise ValueError(f"channels={channels!r} must be 1 or 3")
        self.canvas, self.camera = canvas, camera
        self.dtype, self.channels = np.dtype(dtype), channels
        if value_range is None:
            value_range = float(np.iinfo(self.dtype).max) if np.issubdtype(self.dtype, np.integer) else 1.0
        if not (np.isfinite(value_range) and value_range > 0):
            raise ValueError(f"value_range={value_range!r} must be a positive number")
        self.value_range = float(value_range)
        self.interpolation = interpolation
        self._sum = make_accumulator(blend, canvas.shape, channels, sharpness=sharpness, bands=bands,
                                     band_weights=band_weights)
        self._warper = canvas.warper()
        self._placements: list[Placement] = []
        self._steps: list = []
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
        return cls(canvas, camera, **options)

    @property
    def n_frames(self) -> int:
        """Frames composited so far."""
        return len(self._placements)

    @property
    def placements(self) -> tuple[Placement, ...]:
        """The placement each frame was composited at (after refinement)."""
        return tuple(self._placements)

    @property
    def refinement(self) -> tuple:
        """A :class:`~eye_vision.panorama.refinement.RefinementStep` per frame added with ``band_deg``."""
        return tuple(self._steps)

    def _reference(self, placement: Placement, reach_px: float) -> Tile | None:
        """The panorama so far (grey) around ``placement``'s footprint, ``reach_px`` wider."""
        if self.n_frames == 0:
            return None
        x, y, w, h = self.canvas.frame_rois([placement], self.camera)[0]
        pad = int(np.ceil(reach_px)) + 2
        rows, cols = self.canvas.shape
        x0, y0 = max(0, x - pad), max(0, y - pad)
        x1, y1 = min(cols, x + w + pad), min(rows, y + h + pad)
        if x1 <= x0 or y1 <= y0:
            return None
        image, covered = self.panorama()
        return Tile((x0, y0), _grey(image[y0:y1, x0:x1]), covered[y0:y1, x0:x1].astype(np.uint8) * 255)

    def add(self, frame: np.ndarray, placement: Placement, *, margin: tuple[int, int] = (0, 0),
            deblur: Callable[[np.ndarray], np.ndarray] | None = None, band_deg: float | None = None,
            axes: Sequence[str] = ("pan",), min_overlap: float = 0.1) -> Placement:
        """Warp ``frame`` by ``placement`` (eq 28) and blend it into the panorama, leaving
        ``margin = (rows, cols)`` source pixels at each border out (:func:`warp_tile`);
        returns the placement used.

        ``deblur``: applied to the frame first (e.g. its
        :func:`~eye_vision.deconvolution_plan`, same shape and dtype out).  ``band_deg``:
        refine the placement by registration against the panorama so far, corrections up to
        that many degrees along ``axes``
        (:func:`~eye_vision.panorama.refinement.register_frame`).

        Examples
        --------
        >>> import numpy as np, eye_vision as ev
        >>> from eye_vision.panorama import Compositor, Placement
        >>> cam = ev.Camera(64, 48, 50.0)
        >>> comp = Compositor.for_plan([Placement(0.0)], cam, dtype=np.uint8, channels=1)
        >>> comp.add(np.full((48, 64), 9, np.uint8), Placement(0.0), margin=(0, 8)).pan_deg
        0.0
        >>> int(comp.panorama()[1].sum(axis=1).max())      # 64 - 2·8 columns covered
        48
        """
        if frame.dtype != self.dtype:
            raise TypeError(f"frame dtype {frame.dtype} differs from the compositor's {self.dtype}")
        if frame.shape[:2] != (self.camera.height, self.camera.width):
            raise ValueError(f"frame shape {frame.shape} does not match the camera "
                             f"({self.camera.height} rows x {self.camera.width} cols)")
        if deblur is not None:
            frame = deblur(frame)
            if frame.dtype != self.dtype or frame.shape[:2] != (self.camera.height, self.camera.width):
                raise ValueError(f"deblur returned {frame.dtype} {frame.shape}; it must keep the frame's "
                                 f"dtype and size")
        if band_deg is not None:
            columns = movable_columns(axes)
            jac = self.canvas.jacobian(placement, self.camera)[:, columns]
            reach = float(np.abs(jac).sum(axis=1).max()) * float(band_deg)
            placement, _, step = register_frame(_grey(frame), placement, self._reference(placement, reach),
                                                self.camera, self.canvas, self._warper,
                                                band_deg=float(band_deg), columns=columns,
                                                min_overlap=min_overlap, value_range=self.value_range,
                                                index=self.n_frames)
            self._steps.append(step)
        # warp in the frame's own dtype and channels (cheapest); the sums are float32
        tile = warp_tile(np.ascontiguousarray(frame), placement, self.camera, self.canvas,
                         self._warper, interpolation=self.interpolation, margin=margin)
        self._placements.append(placement)
        if tile is not None:     # else the frame falls outside the canvas: nothing to blend
            self._sum.feed(tile.image, tile.mask, tile.corner)
            self._done = None
        return placement

    def panorama(self) -> tuple[np.ndarray, np.ndarray]:
        """``(image, covered)`` of the frames so far; ``covered`` is a bool mask (read-only
        arrays; the cost is the canvas's, not the number of frames').

        Examples
        --------
        >>> import numpy as np, eye_vision as ev
        >>> from eye_vision.panorama import Compositor, Placement
        >>> cam, plan = ev.Camera(64, 48, 50.0), [Placement(0.0), Placement(10.0)]
        >>> comp = Compositor.for_plan(plan, cam, dtype=np.uint8, channels=1)
        >>> _ = comp.add(np.full((48, 64), 9, np.uint8), plan[0])
        >>> first = int(comp.panorama()[1].sum())              # a preview after one frame
        >>> _ = comp.add(np.full((48, 64), 9, np.uint8), plan[1])
        >>> first < int(comp.panorama()[1].sum())
        True
        """
        if self._done is None:
            blended, covered = self._sum.result()
            image = blended[..., 0] if self.channels == 1 else blended
            if np.issubdtype(self.dtype, np.integer):
                info = np.iinfo(self.dtype)
                image = np.clip(np.rint(image), info.min, info.max).astype(self.dtype)
            elif self.dtype == np.float64:
                image = image.astype(np.float64)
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
