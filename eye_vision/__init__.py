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

import importlib

#: public names and their modules, imported on first use (PEP 562) so that the
#: ``eye-vision`` command's ``--help`` / ``--version`` do not import numpy
_PUBLIC = {"Camera": "eye_vision.camera", "ExposurePath": "eye_vision.motion",
           "exposure_path": "eye_vision.motion"}

__all__ = ["Camera", "ExposurePath", "exposure_path"]


def __getattr__(name: str):
    if name in _PUBLIC:
        value = getattr(importlib.import_module(_PUBLIC[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'eye_vision' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
