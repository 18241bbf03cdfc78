"""Pinhole camera on a purely rotating mount: angles to pixels (eqs 20–21) and the
rotation homography (eq 28).

Geometry convention (shared with the renderer, PSF, stitching and hardware; see
DESIGN.md): images are ``(rows, cols[, channels])``; level 0 is angle 0; a positive
*pan* turns the camera toward increasing column index, so scene content moves toward
decreasing column index; a positive *tilt* turns it toward increasing row index.

Camera frame: x along columns, y along rows (down), z the optical axis.  The camera's
orientation is ``R = R_pan(pan) · R_tilt(tilt)`` with ``R_pan`` a rotation about y that
takes z toward +x, and ``R_tilt`` a rotation about x that takes z toward +y.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from qcontrol.validate import integer, real

__all__ = ["Camera"]


@dataclass(frozen=True)
class Camera:
    """Ideal pinhole camera (square pixels, no distortion).

    Parameters
    ----------
    width, height : int
        Image size in pixels (columns, rows).
    focal_length_px : float
        Focal length divided by the pixel pitch (``f_camera / s`` of eq 21), pixels.
    principal_point : (float, float) or None
        ``(col, row)`` of the optical axis; default the image centre
        ``((width − 1)/2, (height − 1)/2)``.

    Examples
    --------
    >>> from eye_vision import Camera
    >>> cam = Camera.from_field_of_view(640, 480, horizontal_fov_deg=60.0)
    >>> round(cam.focal_length_px, 2)
    554.26
    >>> [round(float(v), 3) + 0.0 for v in cam.content_shift_px(pan_deg=1.0)]  # (rows, cols)
    [0.0, -9.675]
    """

    width: int
    height: int
    focal_length_px: float
    principal_point: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        for name in ("width", "height"):  # pixels
            object.__setattr__(self, name, integer(name, getattr(self, name), minimum=1))
        object.__setattr__(self, "focal_length_px", real("focal_length_px", self.focal_length_px,
                                                          minimum=0.0, open_minimum=True,
                                                          unit="pixels"))
        if self.principal_point is None:
            object.__setattr__(self, "principal_point",
                               ((self.width - 1) / 2.0, (self.height - 1) / 2.0))
        else:
            col, row = (float(v) for v in self.principal_point)
            if not (math.isfinite(col) and math.isfinite(row)):
                raise ValueError(f"principal_point={self.principal_point!r} must be finite")
            object.__setattr__(self, "principal_point", (col, row))

    @classmethod
    def from_field_of_view(cls, width: int, height: int, *, horizontal_fov_deg: float) -> Camera:
        """Camera whose ``width`` columns span ``horizontal_fov_deg``.

        Examples
        --------
        >>> from eye_vision import Camera
        >>> cam = Camera.from_field_of_view(640, 480, horizontal_fov_deg=90.0)
        >>> round(cam.focal_length_px, 6), cam.principal_point   # f = (640/2) / tan(45°)
        (320.0, (319.5, 239.5))
        """
        if not 0 < horizontal_fov_deg < 180:
            raise ValueError(f"horizontal_fov_deg={horizontal_fov_deg!r} must be in (0, 180)")
        f = (width / 2.0) / math.tan(math.radians(horizontal_fov_deg) / 2.0)
        return cls(width, height, f)

    @property
    def intrinsic_matrix(self) -> np.ndarray:
        """``C_camera`` of eq 28 (maps camera-frame directions to homogeneous pixels)."""
        col, row = self.principal_point
        f = self.focal_length_px
        return np.array([[f, 0.0, col], [0.0, f, row], [0.0, 0.0, 1.0]])

    @staticmethod
    def rotation(pan_deg: float, tilt_deg: float = 0.0) -> np.ndarray:
        """Orientation ``R = R_pan · R_tilt`` of the camera (columns: its axes in the world).

        Examples
        --------
        >>> import numpy as np
        >>> from eye_vision import Camera
        >>> np.round(Camera.rotation(90.0) @ [0, 0, 1], 6).tolist()  # optical axis -> +x
        [1.0, 0.0, 0.0]
        """
        a, b = math.radians(pan_deg), math.radians(tilt_deg)
        pan = np.array([[math.cos(a), 0.0, math.sin(a)], [0.0, 1.0, 0.0],
                        [-math.sin(a), 0.0, math.cos(a)]])
        tilt = np.array([[1.0, 0.0, 0.0], [0.0, math.cos(b), math.sin(b)],
                         [0.0, -math.sin(b), math.cos(b)]])
        return pan @ tilt

    def homography(self, pan_deg: float, tilt_deg: float = 0.0) -> np.ndarray:
        """``H = C R C⁻¹`` (eq 28): pixel of the frame taken at (pan, tilt) -> pixel of
        the reference frame (taken at angle 0), in homogeneous ``(col, row, 1)``.

        Examples
        --------
        >>> import numpy as np
        >>> from eye_vision import Camera
        >>> cam = Camera(640, 480, 500.0)
        >>> p = cam.homography(2.0) @ [*cam.principal_point, 1.0]
        >>> round(float(p[0] / p[2] - cam.principal_point[0]), 3)  # f·tan(2°)
        17.46
        """
        k = self.intrinsic_matrix
        return k @ self.rotation(pan_deg, tilt_deg) @ np.linalg.inv(k)

    def content_shift_px(self, pan_deg: float = 0.0, tilt_deg: float = 0.0):
        """Shift ``(rows, cols)`` of scene content near the image centre for a rotation.

        Eq 20 (``ΔI = f tan θ``, valid for pure rotation with ``d ≈ d'`` and
        ``cos θ ≈ 1``): content moves by ``−f tan(pan)`` columns and ``−f tan(tilt)``
        rows.  Arrays broadcast.

        Examples
        --------
        >>> from eye_vision import Camera
        >>> cam = Camera(640, 480, 500.0)
        >>> rows, cols = cam.content_shift_px(pan_deg=1.0, tilt_deg=-2.0)
        >>> round(float(rows), 3), round(float(cols), 3)   # -f tan(tilt), -f tan(pan)
        (17.46, -8.728)
        >>> cam.content_shift_px(pan_deg=[0.0, 45.0])[1].round(6).tolist()   # arrays broadcast
        [-0.0, -500.0]
        """
        pan = np.radians(np.asarray(pan_deg, dtype=float))
        tilt = np.radians(np.asarray(tilt_deg, dtype=float))
        return (-self.focal_length_px * np.tan(tilt), -self.focal_length_px * np.tan(pan))

    def pixels_per_degree(self) -> float:
        """Image-centre shift per degree of rotation, ``f · tan(1°)`` pixels.

        Examples
        --------
        >>> from eye_vision import Camera
        >>> round(Camera(640, 480, 500.0).pixels_per_degree(), 4)   # 500 tan(1°)
        8.7275
        """
        return self.focal_length_px * math.tan(math.radians(1.0))
