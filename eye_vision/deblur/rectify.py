"""Cylindrical rectification: where a camera rotation is an exact, spatially invariant shift.

Beyond the thesis.  Eq 20 gives the image shift at the frame centre, ``f tan Δθ``; a pixel
at field angle φ moves by ``f (tan(φ + Δθ) − tan φ) ≈ f Δθ / cos²φ``, so with the thesis
camera (f = 694 px, VGA) the blur at the left/right edges is 21 % longer than the centre's
kernel — the one assumption of §4.2.1 that a wide field breaks.  On a cylinder around the
rotation axis (``u = f atan(x / f)``, ``v = f y / √(x² + f²)`` for pan) a pan by Δθ is a
shift by ``f Δθ`` everywhere, so one kernel is exact for the whole frame; deblurring
there and mapping back removes the spatial variance (measured in docs/vision.md).  The
centre kernel ``f tan Δθ`` and the cylinder's ``f Δθ`` differ by < 0.25 % for Δθ ≤ 5°, so
the timeline PSF serves both.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from eye_vision.camera import Camera

__all__ = ["Rectifier"]


@dataclass(frozen=True, eq=False)
class Rectifier:
    """Frame ↔ cylinder maps for one camera and rotation axis (read-only, for ``cv2.remap``).

    Attributes
    ----------
    camera : Camera
        Frame geometry (its size is the frame's).
    axis : {"pan", "tilt"}
        The rotation axis of the cylinder (vertical for pan, horizontal for tilt).
    shape : (int, int)
        Cylinder image size ``(rows, cols)``: it covers exactly the frame's field along the
        rotating axis (``2 f atan(c / f) + 1`` pixels).

    Examples
    --------
    >>> import numpy as np, eye_vision as ev
    >>> from eye_vision.deblur.rectify import Rectifier
    >>> r = Rectifier.build(ev.Camera(640, 480, 694.0), "pan")
    >>> r.shape                          # ceil(2 · 694 · atan(319.5 / 694)) + 1 columns
    (480, 600)
    >>> frame = np.tile(np.linspace(0, 1, 640, dtype=np.float32), (480, 1))
    >>> back = r.from_cylinder(r.to_cylinder(frame))
    >>> float(np.abs(back - frame)[:, 2:-2].max()) < 1e-3
    True
    """

    camera: Camera
    axis: str
    shape: tuple[int, int]
    to_maps: tuple[np.ndarray, np.ndarray]
    from_maps: tuple[np.ndarray, np.ndarray]

    @classmethod
    def build(cls, camera: Camera, axis: str = "pan") -> Rectifier:
        """Precompute both maps.

        Examples
        --------
        >>> import eye_vision as ev
        >>> from eye_vision.deblur.rectify import Rectifier
        >>> Rectifier.build(ev.Camera(640, 480, 694.0), "tilt").shape
        (463, 640)
        """
        if not isinstance(camera, Camera):
            raise TypeError(f"camera={type(camera).__name__} must be an eye_vision.Camera")
        if axis not in ("pan", "tilt"):
            raise ValueError(f"axis={axis!r} must be 'pan' or 'tilt'")
        f = camera.focal_length_px
        col0, row0 = camera.principal_point
        if axis == "pan":   # the rotating coordinate is the column
            along, across, c_along, c_across = camera.width, camera.height, col0, row0
        else:
            along, across, c_along, c_across = camera.height, camera.width, row0, col0
        low, high = f * math.atan(-c_along / f), f * math.atan((along - 1 - c_along) / f)
        size = int(math.ceil(high - low)) + 1
        # cylinder -> frame: where each cylinder pixel samples the frame
        a = low + np.arange(size, dtype=np.float64)
        b = np.arange(across, dtype=np.float64) - c_across
        plane_along = f * np.tan(a / f)
        to_along = np.broadcast_to(plane_along + c_along, (across, size))
        to_across = b[:, None] * np.sqrt(plane_along ** 2 + f ** 2)[None, :] / f + c_across
        # frame -> cylinder: where each frame pixel samples the cylinder
        x = np.arange(along, dtype=np.float64) - c_along
        from_along = np.broadcast_to(f * np.arctan(x / f) - low, (across, along))
        from_across = b[:, None] * f / np.sqrt(x ** 2 + f ** 2)[None, :] + c_across
        if axis == "pan":
            to_maps = (to_along, to_across)
            from_maps = (from_along, from_across)
            shape = (across, size)
        else:   # swap: maps are (map_x = col, map_y = row) of the output image
            to_maps = (to_across.T, to_along.T)
            from_maps = (from_across.T, from_along.T)
            shape = (size, across)
        frozen = []
        for mx, my in (to_maps, from_maps):
            pair = (np.ascontiguousarray(mx, dtype=np.float32), np.ascontiguousarray(my, dtype=np.float32))
            for array in pair:
                array.setflags(write=False)
            frozen.append(pair)
        return cls(camera, axis, shape, frozen[0], frozen[1])

    def to_cylinder(self, plane: np.ndarray) -> np.ndarray:
        """A ``(rows, cols)`` float32 frame plane on the cylinder (bicubic, borders reflected).

        Examples
        --------
        >>> import numpy as np, eye_vision as ev
        >>> from eye_vision.deblur.rectify import Rectifier
        >>> r = Rectifier.build(ev.Camera(64, 48, 40.0), "pan")
        >>> r.to_cylinder(np.ones((48, 64), np.float32)).shape
        (48, 55)
        """
        return cv2.remap(plane, *self.to_maps, cv2.INTER_CUBIC, borderMode=cv2.BORDER_REFLECT)

    def from_cylinder(self, plane: np.ndarray) -> np.ndarray:
        """Inverse of :meth:`to_cylinder`: a cylinder plane back on the frame grid.

        Examples
        --------
        >>> import numpy as np, eye_vision as ev
        >>> from eye_vision.deblur.rectify import Rectifier
        >>> r = Rectifier.build(ev.Camera(64, 48, 40.0), "pan")
        >>> r.from_cylinder(np.ones(r.shape, np.float32)).shape
        (48, 64)
        """
        return cv2.remap(plane, *self.from_maps, cv2.INTER_CUBIC, borderMode=cv2.BORDER_REFLECT)
