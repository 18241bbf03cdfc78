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

from qcontrol.lazy import lazy_names

#: the public names and the module each comes from, imported on first use (PEP 562): the
#: ``eye-vision panorama`` parser (``eye_vision.panorama.cli``) builds without OpenCV or scipy
_PUBLIC = {
    **dict.fromkeys(("Compositor", "composite"), "eye_vision.panorama.compositor"),
    **dict.fromkeys(("Placement", "placements_from_angles", "placements_from_model"),
                    "eye_vision.panorama.placement"),
    **dict.fromkeys(("Canvas", "choose_projection", "swept_field_deg"), "eye_vision.panorama.projection"),
    **dict.fromkeys(("Panorama", "stitch"), "eye_vision.panorama.stitching"),
    **dict.fromkeys(("Tile", "warp_tile"), "eye_vision.panorama.warping"),
}


__getattr__, __dir__ = lazy_names(__name__, _PUBLIC, globals())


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
