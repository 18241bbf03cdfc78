"""Dynamics-based panorama (thesis chapter V): frames placed by the model, not by features.

Each frame's orientation comes from the simulated motion (eqs 29–32), its homography from
the camera (eq 28), so frames need no overlap and may be blurry.  One idea per module:

:mod:`~eye_vision.panorama.placement`    where each frame goes (given angles, exposure start, PSF centroid)
:mod:`~eye_vision.panorama.projection`   planar / cylindrical / spherical canvas, chosen by the sweep
:mod:`~eye_vision.panorama.accumulators` feather, multi-band or no blending as running sums
:mod:`~eye_vision.panorama.compositor`   warping, incremental :class:`Compositor` and batch :func:`composite`
:mod:`~eye_vision.panorama.registration` band-limited sub-pixel phase correlation
:mod:`~eye_vision.panorama.refinement`   model error corrected where neighbours overlap
:mod:`~eye_vision.panorama.stitching`    :func:`stitch` and its :class:`Panorama` result
:mod:`~eye_vision.panorama.alignment`    misalignment of placements and of images, in pixels
:mod:`~eye_vision.panorama.peer`         OpenCV's feature-based ``cv2.Stitcher`` for comparison
:mod:`~eye_vision.panorama.planning`     shortest scan meeting a blur bound; Fig 53's trade-off

Examples
--------
>>> import numpy as np, eye_vision as ev
>>> cam = ev.Camera(64, 48, 50.0)
>>> frames = [np.full((48, 64), v, np.uint8) for v in (100, 100)]
>>> pano = ev.stitch(frames, angles=[(0.0, 0.0), (10.0, 0.0)], camera=cam)
>>> pano.canvas.projection, pano.image.shape[1] > 64, pano.placements[1].pan_deg
('plane', True, 10.0)
"""

from eye_vision.panorama.compositor import Compositor, composite
from eye_vision.panorama.placement import Placement, placements_from_angles, placements_from_model
from eye_vision.panorama.projection import Canvas, choose_projection, swept_field_deg
from eye_vision.panorama.stitching import Panorama, stitch
from eye_vision.panorama.warping import Tile, warp_tile

__all__ = [
    "Canvas",
    "Compositor",
    "Panorama",
    "Placement",
    "Tile",
    "choose_projection",
    "composite",
    "placements_from_angles",
    "placements_from_model",
    "stitch",
    "swept_field_deg",
    "warp_tile",
]
