"""The common canvas: which surface frames are projected onto, and where each one lands.

Every frame is a pure rotation of the reference view (eq 28, ``H = C R C⁻¹``), so it is
projected through OpenCV's rotation warpers (``cv2.PyRotationWarper``): ``"plane"`` (the
reference view's image plane, straight lines stay straight), ``"cylindrical"`` (pan is a
pure horizontal shift, for wide horizontal sweeps) or ``"spherical"`` (wide in both).

Choice by the field of view swept (:func:`choose_projection`): the field the panorama
spans is the range of angles plus the camera's own field of view; up to
``planar_limit_deg`` (default 90°, where the plane stretches the edges by 1/cos²45° = 2)
it is planar; wider horizontally only -> cylindrical; wider both ways -> spherical.
The reference orientation is the middle of the swept range, so a planar canvas is
centred on the sweep.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from eye_vision.camera import Camera
from eye_vision.panorama.placement import Placement

__all__ = ["MAX_CANVAS_PIXELS", "PROJECTIONS", "Canvas", "choose_projection", "swept_field_deg"]

MAX_CANVAS_PIXELS = 100_000_000
"""Largest panorama canvas (width x height): 100 Mpx of float32 sums is already ~1.6 GB in colour."""

PROJECTIONS = ("plane", "cylindrical", "spherical")


def _field_of_view(camera: Camera) -> tuple[float, float]:
    f = camera.focal_length_px
    return (math.degrees(2 * math.atan(camera.width / (2 * f))),
            math.degrees(2 * math.atan(camera.height / (2 * f))))


def swept_field_deg(placements: Sequence[Placement], camera: Camera) -> tuple[float, float]:
    """Horizontal and vertical field the frames span: angle range + the camera's field.

    Examples
    --------
    >>> import eye_vision as ev
    >>> from eye_vision.panorama import Placement, swept_field_deg
    >>> cam = ev.Camera.from_field_of_view(640, 480, horizontal_fov_deg=60.0)
    >>> [round(v, 2) for v in swept_field_deg([Placement(0.0), Placement(20.0, 5.0)], cam)]
    [80.0, 51.83]
    """
    h, v = _field_of_view(camera)
    pans = [p.pan_deg for p in placements]
    tilts = [p.tilt_deg for p in placements]
    return (max(pans) - min(pans) + h, max(tilts) - min(tilts) + v)


def choose_projection(placements: Sequence[Placement], camera: Camera, *,
                      planar_limit_deg: float = 90.0) -> str:
    """``"plane"``, ``"cylindrical"`` or ``"spherical"`` by the field swept (module doc).

    Examples
    --------
    >>> import eye_vision as ev
    >>> from eye_vision.panorama import Placement, choose_projection
    >>> cam = ev.Camera.from_field_of_view(640, 480, horizontal_fov_deg=60.0)
    >>> choose_projection([Placement(0.0), Placement(10.0)], cam)
    'plane'
    >>> choose_projection([Placement(-40.0), Placement(40.0)], cam)
    'cylindrical'
    >>> choose_projection([Placement(-40.0, -30.0), Placement(40.0, 30.0)], cam)
    'spherical'
    """
    if not 0 < planar_limit_deg < 180:
        raise ValueError(f"planar_limit_deg={planar_limit_deg!r} must be in (0, 180)")
    horizontal, vertical = swept_field_deg(placements, camera)
    if horizontal <= planar_limit_deg and vertical <= planar_limit_deg:
        return "plane"
    return "cylindrical" if vertical <= planar_limit_deg else "spherical"


@dataclass(frozen=True)
class Canvas:
    """The panorama's pixel grid.

    Attributes
    ----------
    projection : {"plane", "cylindrical", "spherical"}
        The warper surface.
    scale : float
        Warper scale (the focal length in pixels: 1:1 at the reference view's centre).
    reference : (float, float)
        ``(pan_deg, tilt_deg)`` of the canvas centre direction.
    roi : (int, int, int, int)
        ``(x, y, width, height)`` of the canvas in the warper's coordinates.

    Examples
    --------
    >>> import eye_vision as ev
    >>> from eye_vision.panorama import Canvas, Placement
    >>> cam = ev.Camera(640, 480, 554.3)
    >>> canvas = Canvas.covering([Placement(0.0), Placement(5.0)], cam)
    >>> canvas.projection, canvas.shape[0] >= 480, canvas.shape[1] > 640 + 5 * 9
    ('plane', True, True)
    """

    projection: str
    scale: float
    reference: tuple[float, float]
    roi: tuple[int, int, int, int]

    def __post_init__(self) -> None:
        if self.projection not in PROJECTIONS:
            raise ValueError(f"projection={self.projection!r} must be one of {PROJECTIONS}")
        if not (math.isfinite(self.scale) and self.scale > 0):
            raise ValueError(f"scale={self.scale!r} must be positive")
        x, y, w, h = (int(v) for v in self.roi)
        if w < 1 or h < 1:
            raise ValueError(f"roi={self.roi!r} must have a positive width and height")
        if w * h > MAX_CANVAS_PIXELS:   # the float32 sums would not fit in memory (MemoryError)
            raise ValueError(f"canvas {w}x{h} px ({w * h:.3g} pixels) exceeds MAX_CANVAS_PIXELS="
                             f"{MAX_CANVAS_PIXELS:.3g}: is the camera's focal_length_px "
                             f"({self.scale:.4g}) or an angle a typo?")
        object.__setattr__(self, "roi", (x, y, w, h))
        object.__setattr__(self, "reference", tuple(float(v) for v in self.reference))

    @classmethod
    def covering(cls, placements: Sequence[Placement], camera: Camera, *,
                 projection: str = "auto", planar_limit_deg: float = 90.0) -> Canvas:
        """The smallest canvas holding every frame (``projection="auto"``: by the sweep).

        Examples
        --------
        >>> import eye_vision as ev
        >>> from eye_vision.panorama import Canvas, Placement
        >>> cam = ev.Camera(640, 480, 554.3)
        >>> wide = Canvas.covering([Placement(-40.0), Placement(40.0)], cam)
        >>> forced = Canvas.covering([Placement(0.0)], cam, projection="spherical")
        >>> wide.projection, wide.reference, forced.projection
        ('cylindrical', (0.0, 0.0), 'spherical')
        """
        if not placements:
            raise ValueError("placements is empty: at least one frame is needed")
        if projection == "auto":
            projection = choose_projection(placements, camera, planar_limit_deg=planar_limit_deg)
        elif projection not in PROJECTIONS:
            raise ValueError(f"projection={projection!r} must be 'auto' or one of {PROJECTIONS}")
        pans = [p.pan_deg for p in placements]
        tilts = [p.tilt_deg for p in placements]
        reference = ((max(pans) + min(pans)) / 2, (max(tilts) + min(tilts)) / 2)
        draft = cls(projection, camera.focal_length_px, reference, (0, 0, 1, 1))
        warper = draft.warper()
        rois = [warper.warpRoi((camera.width, camera.height), draft.intrinsics(camera),
                               draft.rotation(p)) for p in placements]
        x0 = min(r[0] for r in rois)
        y0 = min(r[1] for r in rois)
        x1 = max(r[0] + r[2] for r in rois)
        y1 = max(r[1] + r[3] for r in rois)
        return cls(projection, camera.focal_length_px, reference, (x0, y0, x1 - x0, y1 - y0))

    def frame_rois(self, placements: Sequence[Placement], camera: Camera) -> list[tuple[int, int, int, int]]:
        """``(x, y, width, height)`` of each frame's bounding box on this canvas.

        Examples
        --------
        >>> import eye_vision as ev
        >>> from eye_vision.panorama import Canvas, Placement
        >>> cam, plan = ev.Camera(64, 48, 50.0), [Placement(0.0), Placement(10.0)]
        >>> [roi[0] for roi in Canvas.covering(plan, cam).frame_rois(plan, cam)]
        [0, 12]
        """
        warper = self.warper()
        size, k = (camera.width, camera.height), self.intrinsics(camera)
        rois = []
        for p in placements:
            x, y, w, h = warper.warpRoi(size, k, self.rotation(p))
            rois.append((x - self.roi[0], y - self.roi[1], w, h))
        return rois

    def max_overlap(self, placements: Sequence[Placement], camera: Camera) -> int:
        """Most frames whose bounding boxes cover one canvas pixel (>= 1).

        Examples
        --------
        >>> import eye_vision as ev
        >>> from eye_vision.panorama import Canvas, Placement
        >>> cam, plan = ev.Camera(64, 48, 50.0), [Placement(0.0), Placement(5.0), Placement(80.0)]
        >>> Canvas.covering(plan, cam).max_overlap(plan, cam)
        2
        """
        rows, cols = self.shape
        count = np.zeros((rows + 1, cols + 1), np.int32)
        for x, y, w, h in self.frame_rois(placements, camera):
            x0, y0 = min(max(x, 0), cols), min(max(y, 0), rows)
            x1, y1 = min(max(x + w, 0), cols), min(max(y + h, 0), rows)
            if x1 > x0 and y1 > y0:   # 2-D difference array of the box
                count[y0, x0] += 1
                count[y0, x1] -= 1
                count[y1, x0] -= 1
                count[y1, x1] += 1
        return max(1, int(count.cumsum(axis=0).cumsum(axis=1).max()))

    @property
    def shape(self) -> tuple[int, int]:
        """``(rows, cols)`` of the panorama image."""
        return (self.roi[3], self.roi[2])

    def warper(self) -> cv2.PyRotationWarper:
        """A fresh OpenCV rotation warper for this surface and scale.

        Examples
        --------
        >>> from eye_vision.panorama import Canvas
        >>> type(Canvas("cylindrical", 500.0, (0.0, 0.0), (0, 0, 8, 8)).warper()).__name__
        'PyRotationWarper'
        """
        return cv2.PyRotationWarper(self.projection, self.scale)

    @staticmethod
    def intrinsics(camera: Camera) -> np.ndarray:
        """``C_camera`` (eq 28) as the float32 matrix the warpers take.

        Examples
        --------
        >>> import eye_vision as ev
        >>> from eye_vision.panorama import Canvas
        >>> Canvas.intrinsics(ev.Camera(64, 48, 50.0)).tolist()
        [[50.0, 0.0, 31.5], [0.0, 50.0, 23.5], [0.0, 0.0, 1.0]]
        """
        return camera.intrinsic_matrix.astype(np.float32)

    def rotation(self, placement: Placement) -> np.ndarray:
        """Rotation of ``placement`` relative to the canvas reference, float32.

        Examples
        --------
        >>> import numpy as np
        >>> from eye_vision.panorama import Canvas, Placement
        >>> canvas = Canvas("plane", 50.0, (10.0, 0.0), (0, 0, 8, 8))
        >>> np.allclose(canvas.rotation(Placement(10.0)), np.eye(3))     # the reference itself
        True
        """
        reference = Camera.rotation(*self.reference)
        return (reference.T @ placement.rotation()).astype(np.float32)

    def point(self, placement: Placement, camera: Camera, col: float, row: float) -> tuple[float, float]:
        """Canvas ``(x, y)`` (panorama column, row) of frame pixel ``(col, row)``.

        Examples
        --------
        >>> import eye_vision as ev
        >>> from eye_vision.panorama import Canvas, Placement
        >>> cam = ev.Camera(640, 480, 500.0)
        >>> canvas = Canvas("plane", 500.0, (0.0, 0.0), (-320, -240, 640, 480))
        >>> [round(v, 3) for v in canvas.point(Placement(0.0), cam, 319.5, 239.5)]
        [320.0, 240.0]
        """
        x, y = self.warper().warpPoint((float(col), float(row)), self.intrinsics(camera),
                                       self.rotation(placement))
        return (x - self.roi[0], y - self.roi[1])

    def jacobian(self, placement: Placement, camera: Camera, *, step_deg: float = 0.05) -> np.ndarray:
        """``d(x, y)/d(pan, tilt)`` of the frame centre on the canvas, pixels per degree.

        Examples
        --------
        >>> import eye_vision as ev
        >>> from eye_vision.panorama import Canvas, Placement
        >>> cam = ev.Camera(640, 480, 500.0)
        >>> canvas = Canvas("cylindrical", 500.0, (0.0, 0.0), (-320, -240, 640, 480))
        >>> [round(float(v), 3) for v in canvas.jacobian(Placement(0.0), cam)[:, 0]]  # 500·π/180
        [8.727, 0.0]
        """
        centre = camera.principal_point

        def at(d_pan: float, d_tilt: float) -> np.ndarray:
            moved = Placement(placement.pan_deg + d_pan, placement.tilt_deg + d_tilt)
            return np.array(self.point(moved, camera, *centre))

        # central differences; the step is large enough for the warpers' float32 arithmetic
        d_pan = at(step_deg, 0.0) - at(-step_deg, 0.0)
        d_tilt = at(0.0, step_deg) - at(0.0, -step_deg)
        return np.stack([d_pan, d_tilt], axis=1) / (2 * step_deg)
