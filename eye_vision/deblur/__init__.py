"""Fast non-blind deconvolution with a known PSF: Wiener (eqs 25–27), Richardson–Lucy
(eq 13) and a sparse-gradient prior (Krishnan & Fergus 2009, beyond the thesis).

:func:`deblur` for one frame; :func:`deconvolution_plan` / :class:`DeblurPlan` for a
stream of frames with one PSF.  Mirror padding (§5.2.2) or an estimated (masked)
boundary, real FFTs, float32, colour as one stacked problem (§4.2.3), optionally on the
rotation's cylinder (``camera=``, :mod:`eye_vision.deblur.rectify`).  One file per
method (``wiener``, ``richardson_lucy``, ``sparse``) behind ``plan``; ``grid`` holds the
padding and transforms, ``checks`` the input rules.
"""

from eye_vision.deblur.plan import METHODS, DeblurPlan, deblur, deconvolution_plan

__all__ = ["METHODS", "DeblurPlan", "deblur", "deconvolution_plan"]
