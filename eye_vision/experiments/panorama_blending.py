"""Blending and resampling on the §5.4 sweep: feather vs multi-band (band count, weights),
linear vs cubic warps — why multi-band scored below feathering.

The 17-frame VGA sweep of :mod:`~eye_vision.experiments.panorama_sweep` is deblurred
(Wiener, on the cylinder) and stitched at the exposure starts with every combination of

* ``blend``: feather; multi-band with the binary coverage masks as weights (what
  ``cv2.detail.MultiBandBlender`` does when fed overlapping masks without a seam finder:
  in the finest band the weight steps from 0 to 1 at every frame border, so each border's
  deconvolution artefacts and the step in the number of frames averaged show as a seam);
  multi-band with the feathered masks as weights (the border ramps down in every band);
* ``bands`` 3, 5, 7 (the frames overlap by ~95 %: the coarsest band spans 2**bands px);
* ``interpolation`` linear, cubic,

each scored (difference value, eqs 14–15, lower is better) against the scene rendered
straight onto the planar canvas (no warper, no blending: the same reference for every
case) and against the sharp-frame panorama stitched the same way.

Run: ``eye-vision experiment panorama_blending -o DIR``.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from eye_vision.camera import Camera
from eye_vision.experiments.panorama_sweep import (
    DEBLUR_OPTIONS,
    SWEEP_LEVELS,
    make_sweep,
    panorama_scene,
    render_sweep,
)
from eye_vision.experiments.result import ExperimentResult
from eye_vision.panorama import Canvas, Compositor, placements_from_angles
from eye_vision.panorama.alignment import common_rectangle, panorama_difference
from eye_vision.panorama.stitching import deblur_frames
from eye_vision.render import render_view

__all__ = ["blending_study"]


def _direct(scene: np.ndarray, canvas: Canvas) -> np.ndarray:
    """The scene rendered straight onto the planar canvas (cubic), no frames involved."""
    x, y, w, h = canvas.roi
    wide = Camera(w, h, canvas.scale, principal_point=(-x, -y))
    return render_view(scene, wide, *canvas.reference, interpolation="cubic")


def blending_study(*, quick: bool = False,
                   progress: Callable[[str], None] | None = None) -> ExperimentResult:
    """The table of the module docstring (``quick``: 5 QVGA frames, bands 5 only).

    Examples
    --------
    >>> from eye_vision.experiments.panorama_blending import blending_study
    >>> blending_study(quick=True).columns[:3]                     # doctest: +SKIP
    ('blend', 'weights', 'bands')
    """
    say = progress if progress is not None else (lambda message: None)
    levels = (0, 4, 8, 12, 16) if quick else SWEEP_LEVELS
    width, height = (320, 240) if quick else (640, 480)   # quick: QVGA, ~4x less to render and blend
    sweep = make_sweep(levels=levels, camera=Camera.from_field_of_view(width, height, horizontal_fov_deg=50.0))
    cam, tl, plant = sweep.camera, sweep.timeline, sweep.plant
    scene = panorama_scene()
    blurry, sharp = render_sweep(sweep, scene, progress=say)
    truth = placements_from_angles([(a, 0.0) for a in sweep.starts_deg])
    canvas = Canvas.covering(truth, cam)
    if canvas.projection != "plane":
        raise ValueError(f"the direct reference needs a planar canvas, got {canvas.projection}")
    deblurred, reach = deblur_frames(blurry, plant, tl, tl.exposures, cam, options=DEBLUR_OPTIONS)
    margins = [(min(r, cam.height // 4), min(c, cam.width // 4)) for r, c in reach]
    direct = _direct(scene, canvas)

    def compose(frames, interpolation, blend, bands, weights, with_margins):
        comp = Compositor(canvas, cam, dtype=frames[0].dtype, channels=frames[0].shape[2], blend=blend,
                          bands=bands, band_weights=weights, interpolation=interpolation)
        for i, (frame, placement) in enumerate(zip(frames, truth, strict=True)):
            comp.add(frame, placement, margin=margins[i] if with_margins else (0, 0))
        return comp.panorama()

    cases = [("feather", "feather", 0)]
    for bands in ((5,) if quick else (3, 5, 7)):
        cases += [("multiband", "mask", bands), ("multiband", "feather", bands)]
    results = []
    for interpolation in ("linear", "cubic"):
        for blend, weights, bands in cases:
            say(f"  {interpolation} {blend} {weights} {bands or ''}")
            image, covered = compose(deblurred, interpolation, blend, bands or 5, weights, True)
            ref_image, ref_covered = compose(sharp, interpolation, blend, bands or 5, weights, False)
            results.append((interpolation, blend, weights, bands, image, covered, ref_image, ref_covered))
    region = common_rectangle(np.logical_and.reduce([r[5] for r in results] + [r[7] for r in results]))
    everywhere = np.ones(direct.shape[:2], bool)
    rows = []
    for interpolation, blend, weights, bands, image, covered, ref_image, ref_covered in results:
        rows.append((blend, weights if blend == "multiband" else "feather", bands or "", interpolation,
                     panorama_difference(image, covered, direct, everywhere, region=region),
                     panorama_difference(image, covered, ref_image, ref_covered, region=region),
                     panorama_difference(ref_image, ref_covered, direct, everywhere, region=region)))
    columns = ("blend", "weights", "bands", "interpolation", "deblurred vs direct scene",
               "deblurred vs sharp panorama (same blend)", "sharp panorama vs direct scene")
    best = min(rows, key=lambda r: r[4])
    bands_note = f", {best[2]} bands" if best[2] else ""
    notes = (f"lowest against the direct scene: {best[0]} ({best[1]} weights{bands_note}, {best[3]}) "
             f"at {best[4]:.3f}",
             "multi-band with binary masks steps from 0 to full weight at each frame border in the finest "
             "band; feathered weights ramp it down in every band",
             f"region: {region[1].stop - region[1].start}x{region[0].stop - region[0].start} px where every "
             f"case covers; sharp frames stitched without the deblurring margins")
    setup = (f"{len(levels)}-frame {width}x{height} sweep of panorama_sweep (step moves, "
             f"{sweep.mean_rate_deg_s:.1f} deg/s "
             f"during exposures), Wiener on the cylinder (Laplacian), frames at the true exposure starts; "
             f"plane canvas {canvas.shape[1]}x{canvas.shape[0]}")
    return ExperimentResult("panorama_blending", "Blending and resampling of the §5.4 panorama", setup,
                            columns, tuple(rows), {}, notes)
