"""``ev.stitch``: the dynamics-based panorama in one call (§5.2).

Two ways to say where the frames were taken:

* ``stitch(frames, plant=, timeline=, exposures=, camera=)`` — the model predicts every
  orientation (eqs 29–32); with ``deblur`` each frame is first deconvolved with its own
  predicted PSF (mirror padding, §5.2.2) and placed at its exposure start, otherwise it is
  placed at its PSF's centre of gravity;
* ``stitch(frames, angles=[(pan, tilt), ...], camera=)`` — known static angles (2-DOF).

Then the frames are projected (:mod:`~eye_vision.panorama.projection`), optionally
refined by registration where neighbours overlap
(:mod:`~eye_vision.panorama.refinement`), and blended (:mod:`~eye_vision.panorama.accumulators`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from eye_vision.camera import Camera
from eye_vision.panorama.accumulators import make_accumulator
from eye_vision.panorama.arguments import (
    band_values,
    check_command,
    check_exposures,
    check_fraction,
    check_progress,
)
from eye_vision.panorama.compositor import Compositor
from eye_vision.panorama.frames import check_frames
from eye_vision.panorama.placement import Placement, placements_from_angles, placements_from_model
from eye_vision.panorama.projection import PROJECTIONS, Canvas
from eye_vision.panorama.refinement import RefinementStep, refine_placements
from eye_vision.panorama.warping import INTERPOLATIONS
from qcontrol import validate
from qcontrol.plant import Plant, require_plant
from qcontrol.simulate import Command
from qcontrol.timeline import Exposure

__all__ = ["Panorama", "deblur_frames", "psf_reach", "stitch"]


@dataclass(frozen=True, eq=False)
class Panorama:
    """Result of :func:`stitch`.

    Attributes
    ----------
    image : ndarray
        The panorama, ``canvas.shape`` (+ channels), the frames' dtype (float64 stays,
        other floats become float32); zero where no frame covers. Read-only.
    covered : ndarray of bool
        Where at least one frame covers. Read-only.
    placements : tuple of Placement
        The orientation each frame was projected from (after refinement, if any).
    predicted : tuple of Placement
        The orientations before refinement (the model's or the given angles).
    canvas : Canvas
        Projection, scale, reference orientation and extent (pass it to another
        :func:`stitch` to get a pixel-comparable panorama).
    refinement : tuple of RefinementStep
        One per frame when ``refine`` was on (what was corrected, or why not); else empty.
    message : str
        What was done, in words.

    Examples
    --------
    >>> import numpy as np, eye_vision as ev
    >>> cam = ev.Camera(64, 48, 50.0)
    >>> pano = ev.stitch([np.zeros((48, 64), np.float32)] * 2, angles=[0.0, 10.0], camera=cam)
    >>> pano.image.shape == pano.canvas.shape, pano.covered.dtype, pano.message
    (True, dtype('bool'), '2 frames, given angles, plane projection, feather blending')
    """

    image: np.ndarray
    covered: np.ndarray
    placements: tuple[Placement, ...]
    predicted: tuple[Placement, ...]
    canvas: Canvas
    refinement: tuple[RefinementStep, ...]
    message: str


def psf_reach(psf: np.ndarray) -> tuple[int, int]:
    """``(rows, cols)``: how far the kernel's mass reaches from its centre, pixels.

    Examples
    --------
    >>> import numpy as np
    >>> from eye_vision.panorama.stitching import psf_reach
    >>> k = np.zeros((9, 9)); k[4, 1:5] = 0.25
    >>> psf_reach(k)
    (0, 3)
    """
    rows, cols = np.nonzero(np.asarray(psf) > 1e-9 * float(np.max(psf)))
    q_rows, q_cols = psf.shape[0] // 2, psf.shape[1] // 2
    return (int(np.max(np.abs(rows - q_rows))), int(np.max(np.abs(cols - q_cols))))


def deblur_frames(frames, plant, timeline, windows, camera, *, axis="pan", method="wiener", options=None,
                  rectify=True):
    """Each frame deconvolved with its own predicted PSF (mirror padding, §5.2.2), and the
    PSF's reach (:func:`psf_reach`) per frame.

    With ``rectify`` the deconvolution runs on the cylinder around the rotation axis
    (``deconvolution_plan(camera=, axis=)``), where a rotation shifts every pixel alike, so
    the image-centre PSF fits the whole frame (beyond the thesis: at a 50° field the edges
    otherwise move 1.22× faster than the centre and keep a sub-pixel misregistration).

    Examples
    --------
    >>> import numpy as np, qcontrol as qc, eye_vision as ev
    >>> from eye_vision.panorama.stitching import deblur_frames
    >>> plant, cam = qc.Plant.thesis(), ev.Camera(80, 60, 100.0)
    >>> out, reach = deblur_frames([np.ones((60, 80), np.float32)], plant, qc.Timeline.step(0, 4),
    ...                            [(0.0, 0.01)], cam)
    >>> out[0].shape, reach
    ((60, 80), [(0, 2)])
    """
    from eye_vision.deblur import deconvolution_plan
    from eye_vision.psf import psf_from_timeline

    options = dict(options or {})
    if rectify:
        options.setdefault("camera", camera)
        options.setdefault("axis", axis)
    out, reach = [], []
    for frame, window in zip(frames, windows, strict=True):
        psf = psf_from_timeline(plant, timeline, window, camera, axis=axis)
        out.append(deconvolution_plan(psf, frame.shape, method=method, **options)(frame))
        reach.append(psf_reach(psf))
    return out, reach


def _check_options(n_frames: int, *, deblur, deblur_options, deblur_border, projection, blend,
                   sharpness, bands, interpolation, refine, frequency_uncertainty, progress) -> None:
    """Refuse a bad option of :func:`stitch` before any work, naming it."""
    if deblur is not None:
        from eye_vision.deblur import METHODS
        if deblur not in METHODS:
            raise ValueError(f"deblur={deblur!r} must be None or one of {METHODS}")
    if deblur_options is not None and not isinstance(deblur_options, dict):
        raise TypeError(f"deblur_options={deblur_options!r:.60} must be a dict of "
                        f"deconvolution_plan options (e.g. {{'nsr': 1e-3}})")
    if deblur_options and deblur is None:
        raise ValueError("deblur_options given without deblur=")
    if deblur_border not in ("mask", "keep"):
        raise ValueError(f"deblur_border={deblur_border!r} must be 'mask' or 'keep'")
    if projection != "auto" and projection not in PROJECTIONS:
        raise ValueError(f"projection={projection!r} must be 'auto' or one of {PROJECTIONS}")
    make_accumulator(blend, (1, 1), 1, sharpness=sharpness, bands=bands)
    if interpolation not in INTERPOLATIONS:
        raise ValueError(f"interpolation={interpolation!r} must be one of {sorted(INTERPOLATIONS)}")
    if not isinstance(refine, (bool, np.bool_)):
        raise TypeError(f"refine={refine!r:.60} must be True or False")
    validate.real("frequency_uncertainty", frequency_uncertainty, minimum=0.0, maximum=0.99)
    check_progress(progress)


def stitch(
    frames: Sequence[np.ndarray],
    *,
    camera: Camera,
    angles: Sequence[Sequence[float]] | np.ndarray | None = None,
    plant: Plant | None = None,
    timeline: Command | None = None,
    exposures: Sequence[Exposure | tuple[float, float]] | None = None,
    axis: str = "pan",
    anchor: str = "auto",
    deblur: str | None = None,
    deblur_options: dict | None = None,
    deblur_border: str = "mask",
    deblur_rectify: bool = True,
    projection: str = "auto",
    canvas: Canvas | None = None,
    blend: str = "feather",
    sharpness: float = 0.02,
    bands: int = 5,
    interpolation: str = "linear",
    refine: bool = False,
    band_deg: float | Sequence[float] | None = None,
    frequency_uncertainty: float = 0.05,
    min_overlap: float = 0.1,
    progress: Callable[[int, int], None] | None = None,
) -> Panorama:
    """Stitch ``frames`` into a panorama placed by the model or by known angles.

    Parameters
    ----------
    frames : sequence of ndarray
        In exposure order; one size and dtype; ``(rows, cols)`` or ``(rows, cols, 1|3)``;
        the camera's size.
    camera : Camera
        Intrinsics (eq 28).
    angles : sequence of (pan_deg, tilt_deg), or of pan_deg
        Known orientations (then ``plant``/``timeline``/``exposures`` must be absent).
    plant, timeline, exposures
        The prediction model, its command and one exposure window per frame
        (``exposures`` defaults to ``timeline.exposures``).
    axis : {"pan", "tilt"}
        The mechanism's rotation.
    anchor : {"auto", "start", "centroid"}
        Model placement: ``"start"`` (exposure start, right for deblurred frames),
        ``"centroid"`` (PSF centre of gravity, right for blurry frames); ``"auto"`` picks
        ``"start"`` with ``deblur`` and ``"centroid"`` without.
    deblur : {None, "wiener", "richardson_lucy", "sparse"}
        Deconvolve each frame with its predicted PSF before stitching (model mode only;
        the methods of :func:`eye_vision.deconvolution_plan`).
    deblur_options : dict
        Passed to :func:`eye_vision.deconvolution_plan` (e.g. ``{"nsr": 1e-3}``).
    deblur_border : {"mask", "keep"}
        ``"mask"``: leave out of the panorama the band of each deblurred frame within its
        PSF's reach of the border, which depends on content the frame never saw (the
        overlapping neighbours cover it); ``"keep"``: use the whole frame.
    deblur_rectify : bool
        Deconvolve on the cylinder around the rotation axis, where the centre PSF holds for
        the whole frame (:func:`deblur_frames`); ``False``: on the image plane, as the thesis.
    projection : {"auto", "plane", "cylindrical", "spherical"}
        Canvas surface (``"auto"``: by the field swept, :func:`choose_projection`).
    canvas : Canvas or None
        Reuse another panorama's canvas (overrides ``projection``).
    blend : {"feather", "multiband", "none"}
        Running weighted sum (:mod:`~eye_vision.panorama.accumulators`, OpenCV's feather
        weights and Laplacian pyramids); ``"none"`` pastes later frames over earlier ones.
    sharpness, bands
        Feather ramp (1/px) and multi-band bands.
    interpolation : {"linear", "cubic"}
        Warp resampling (cubic is closer to the sharp panorama but costs about 5 ms more
        per VGA frame, beyond the 10 ms budget: docs/vision.md).
    refine : bool
        Correct each frame's orientation by phase correlation against the previous frame
        where they overlap (:func:`~eye_vision.panorama.refinement.refine_placements`).
    band_deg : float, sequence of float, or None
        Largest correction allowed per frame, degrees; ``None``: from the model with
        ``frequency_uncertainty`` (model mode) — required with ``angles``.
    frequency_uncertainty : float
        Relative natural-frequency error the band allows for (model mode).
    min_overlap : float
        Smallest overlap (fraction of a frame) registration is tried on.
    progress : callable(done, total) or None
        Called after each frame is composited.

    Examples
    --------
    >>> import numpy as np, qcontrol as qc, eye_vision as ev
    >>> plant, cam = qc.Plant.thesis(), ev.Camera(80, 60, 100.0)
    >>> tl = qc.saccade(plant, 0, 8).replace(exposures=[(0.0, 0.01), (0.2, 0.21)])
    >>> pano = ev.stitch([np.ones((60, 80), np.float32)] * 2, plant=plant, timeline=tl, camera=cam)
    >>> [round(p.pan_deg, 3) for p in pano.placements], pano.placements[0].source
    ([0.386, 5.126], 'centroid')
    """
    if not isinstance(camera, Camera):
        raise TypeError(f"camera={type(camera).__name__} must be an eye_vision.Camera")
    frame_set = check_frames(frames, camera)
    frames = list(frame_set.frames)
    _check_options(len(frames), deblur=deblur, deblur_options=deblur_options,
                   deblur_border=deblur_border, projection=projection, blend=blend,
                   sharpness=sharpness, bands=bands, interpolation=interpolation, refine=refine,
                   frequency_uncertainty=frequency_uncertainty, progress=progress)
    min_overlap = check_fraction("min_overlap", min_overlap)
    if band_deg is not None:
        band_deg = band_values(band_deg, len(frames))
    model_args = {"plant": plant, "timeline": timeline, "exposures": exposures}
    windows = None
    if angles is not None:
        given = [name for name, value in model_args.items() if value is not None]
        if given:
            raise ValueError(f"give either angles= or the model (plant=, timeline=, exposures=), "
                             f"not both (also got {', '.join(given)})")
        if deblur is not None:
            raise ValueError("deblur needs the model (plant=, timeline=): known angles carry no PSF")
        predicted = placements_from_angles(angles)
        how = "given angles"
    else:
        if plant is None or timeline is None:
            raise ValueError("give angles=[(pan, tilt), ...] or the model: plant= and timeline= "
                             "(exposures= defaults to timeline.exposures)")
        plant, timeline = require_plant(plant), check_command(timeline)
        if exposures is None:
            exposures = getattr(timeline, "exposures", ())
            if not exposures:
                raise ValueError("the timeline has no exposures: give exposures=[(start, end), ...]")
        windows = check_exposures(exposures)
        if len(windows) != len(frames):
            raise ValueError(f"{len(frames)} frames but {len(windows)} exposures: one window per "
                             f"frame, in order")
        if anchor == "auto":
            anchor = "start" if deblur is not None else "centroid"
        if anchor == "centroid" and deblur is not None:
            raise ValueError("anchor='centroid' places blurry frames; deblurred frames are views at "
                             "the exposure start (anchor='start')")
        predicted = placements_from_model(plant, timeline, windows, camera, anchor=anchor, axis=axis)
        how = f"model placements at the {'exposure start' if anchor == 'start' else 'PSF centroid'}"
    if len(predicted) != len(frames):
        raise ValueError(f"{len(frames)} frames but {len(predicted)} angles: one per frame")
    margins = [(0, 0)] * len(frames)
    if deblur is not None:
        frames, reach = deblur_frames(frames, plant, timeline, windows, camera, axis=axis,
                                      method=deblur, options=deblur_options, rectify=deblur_rectify)
        if deblur_border == "mask":   # at most a quarter of the frame each side
            margins = [(min(r, camera.height // 4), min(c, camera.width // 4)) for r, c in reach]
        how += f", {deblur} deblurring" + (" (rectified)" if deblur_rectify else "")
    if canvas is None:
        canvas = Canvas.covering(predicted, camera, projection=projection)
    elif not isinstance(canvas, Canvas):
        raise TypeError(f"canvas={type(canvas).__name__} must be a Canvas")
    placements, steps = predicted, ()
    if refine:
        if band_deg is None:
            if angles is not None:
                raise ValueError("refine with angles= needs band_deg= (the largest correction "
                                 "the angles' uncertainty allows, degrees)")
            from eye_vision.panorama.refinement import model_band_deg
            band_deg = model_band_deg(plant, timeline, windows, camera, anchor=anchor, axis=axis,
                                      frequency_uncertainty=frequency_uncertainty)
        movable = ("pan", "tilt") if angles is not None else (axis,)
        placements, steps = refine_placements(frames, predicted, camera, canvas, band_deg=band_deg,
                                              axes=movable, min_overlap=min_overlap,
                                              value_range=frame_set.value_range)
        how += f", refined ({sum(s.accepted for s in steps)} of {len(steps) - 1} corrected)"
    compositor = Compositor.for_plan(placements, camera, canvas=canvas, dtype=frame_set.dtype,
                                     channels=frame_set.channels, value_range=frame_set.value_range,
                                     blend=blend, sharpness=sharpness, bands=bands,
                                     interpolation=interpolation)
    for i, (frame, placement) in enumerate(zip(frames, placements, strict=True)):
        compositor.add(frame, placement, margin=margins[i])
        if progress is not None:
            progress(i + 1, len(frames))
    image, covered = compositor.panorama()
    message = f"{len(frames)} frames, {how}, {canvas.projection} projection, {blend} blending"
    return Panorama(image, covered, tuple(placements), tuple(predicted), canvas, tuple(steps), message)
