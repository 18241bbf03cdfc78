"""Projecting one frame onto the canvas: its warped image and coverage mask (a :class:`Tile`).

Rotation warpers of OpenCV (``cv2.PyRotationWarper`` maps, ``cv2.remap``) for the
cylinder and the sphere; on the plane the warper's mapping is one homography (eq 28), so
``cv2.warpPerspective`` renders only the frame's bounding box on the canvas.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from eye_vision.camera import Camera
from eye_vision.panorama.placement import Placement
from eye_vision.panorama.projection import Canvas

__all__ = ["INTERPOLATIONS", "Tile", "warp_tile"]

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
    >>> from eye_vision.panorama.warping import warp_tile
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
