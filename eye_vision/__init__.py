"""eye_vision — dynamics-based vision for the compliant camera eye.

The command timeline predicts the camera's motion during every exposure, so blur
kernels and frame-to-frame rotations come from the model, not from the images.

Public API (this release)
-------------------------
:class:`Camera`              pinhole camera, angle -> pixel (eqs 20–21), homography (eq 28)
:func:`exposure_path`        predicted camera angles and image shifts during an exposure
:func:`psf_from_timeline`    blur kernel of an exposure from the plant and command (eqs 8–11, 21–24)
:func:`psf_from_path`        the same from an :class:`ExposurePath` (2-D for a pan + tilt path)
:func:`psf_centroid`         kernel centre of gravity relative to its centre (eq 30)
:func:`render_view`          sharp frame of a planar scene at given angles (homography, eq 28)
:func:`render_blurred`       physically integrated blurry frame of the true motion (+ sensor noise)
:func:`deblur`               Wiener / Richardson–Lucy / sparse-prior deconvolution (cached plan)
:func:`deconvolution_plan`   reusable :class:`DeblurPlan` for one PSF and frame size
:func:`stitch`               dynamics-based panorama (eqs 28–32), result :class:`Panorama`
:mod:`eye_vision.panorama`   its parts: placement, projection, blending, refinement, peer, planning

Examples
--------
>>> import eye_vision as ev
>>> ev.Camera(640, 480, 554.3).width
640
"""

from eye_vision.camera import Camera
from eye_vision.deblur import DeblurPlan, deblur, deconvolution_plan
from eye_vision.motion import ExposurePath, exposure_path
from eye_vision.panorama import Panorama, stitch
from eye_vision.psf import psf_centroid, psf_from_path, psf_from_timeline
from eye_vision.render import SensorNoise, render_blurred, render_view, sub_exposure_angles

__all__ = ["Camera", "DeblurPlan", "ExposurePath", "SensorNoise", "deblur", "deconvolution_plan",
           "exposure_path", "psf_centroid", "psf_from_path", "psf_from_timeline", "render_blurred",
           "render_view", "sub_exposure_angles"]
__all__ += ["Panorama", "stitch"]
