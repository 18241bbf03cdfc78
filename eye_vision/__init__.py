"""eye_vision — dynamics-based vision for the compliant camera eye.

The command timeline predicts the camera's motion during every exposure, so blur
kernels and frame-to-frame rotations come from the model, not from the images.

Public API (this release)
-------------------------
:class:`Camera`              pinhole camera, angle -> pixel (eqs 20–21), homography (eq 28)
:func:`exposure_path`        predicted camera angles and image shifts during an exposure

Examples
--------
>>> import eye_vision as ev
>>> ev.Camera(640, 480, 554.3).width
640
"""

from eye_vision.camera import Camera
from eye_vision.motion import ExposurePath, exposure_path

__all__ = ["Camera", "ExposurePath", "exposure_path"]
