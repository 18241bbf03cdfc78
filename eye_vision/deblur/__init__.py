"""Fast non-blind deconvolution with a known PSF: Wiener (eqs 25–27) and Richardson–Lucy (eq 13).

:func:`deblur` for one frame; :func:`deconvolution_plan` / :class:`DeblurPlan` for a
stream of frames with one PSF.  Mirror padding (§5.2.2), real FFTs, float32, colour as
one stacked problem (§4.2.3).
"""

from eye_vision.deblur.plan import METHODS, DeblurPlan, deblur, deconvolution_plan

__all__ = ["METHODS", "DeblurPlan", "deblur", "deconvolution_plan"]
