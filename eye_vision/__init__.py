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

import importlib
import sys
import types

#: public names and their modules, imported on first use (PEP 562) so that the
#: ``eye-vision`` command's ``--help`` / ``--version`` do not import numpy or OpenCV
_PUBLIC = {
    "Camera": "eye_vision.camera",
    "DeblurPlan": "eye_vision.deblur", "deconvolution_plan": "eye_vision.deblur",
    "ExposurePath": "eye_vision.motion", "exposure_path": "eye_vision.motion",
    "Panorama": "eye_vision.panorama", "stitch": "eye_vision.panorama",
    "psf_centroid": "eye_vision.psf", "psf_from_path": "eye_vision.psf",
    "psf_from_timeline": "eye_vision.psf",
    "SensorNoise": "eye_vision.render", "render_blurred": "eye_vision.render",
    "render_view": "eye_vision.render", "sub_exposure_angles": "eye_vision.render",
}

__all__ = sorted([*_PUBLIC, "deblur"])


def __getattr__(name: str):
    if name in _PUBLIC:
        value = getattr(importlib.import_module(_PUBLIC[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'eye_vision' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))


class _Face(types.ModuleType):
    """The package face: ``eye_vision.deblur`` is the function although a subpackage has the
    same name (the import system binds a loaded subpackage on its parent; the face keeps the
    function, as an eager ``from eye_vision.deblur import deblur`` would)."""

    @property
    def deblur(self):
        from eye_vision.deblur import deblur

        return deblur

    @deblur.setter
    def deblur(self, value) -> None:  # the subpackage being bound: keep the function
        pass


sys.modules[__name__].__class__ = _Face
