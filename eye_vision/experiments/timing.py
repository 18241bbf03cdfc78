"""Computation times (Tables 2–3, 7–8, 9–10 and §4.2.2) on this CPU.

The thesis timed its dynamics-based deblurring in MATLAB (Table 2: PSF + Richardson–Lucy,
VGA, 11×11 to 35×35 kernels), then on a GPU (Tables 7–8: VGA and UVGA, colour and grey,
Richardson–Lucy and Wiener), its PSF on the FPGA (30 µs, §4.2.2) and its stitching per
image (Tables 9–10).  Here each is measured in this process, median of ``repeats`` runs:

* PSF: :func:`eye_vision.psf_from_timeline` of a 30 fps VGA frame during a step 0→4;
* deblurring: a fresh :func:`eye_vision.deblur.deconvolution_plan` (the kernel changes every
  frame, so the plan is built for each) plus its application, per image size, kernel
  side (a horizontal pan smear of that size), channels and method (Richardson–Lucy with
  its default 10 iterations, MATLAB ``deconvlucy``'s default too);
* stitching: :func:`eye_vision.stitch` of a 5-frame scan placed by the model, per frame.

Run: ``eye-vision experiment timing -o DIR``.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from eye_vision.camera import Camera
from eye_vision.experiments.result import ExperimentResult
from qcontrol.plant import Plant
from qcontrol.timeline import Timeline

__all__ = ["DEBLUR_SETS", "QUICK_SETS", "timing"]

#: (rows, cols, kernel side) of the thesis's timed sets: Tables 2-3 (VGA 11, 21, 35) and
#: Tables 6-8 (UVGA 35 and 75, VGA 41 and 31)
DEBLUR_SETS = ((480, 640, 11), (480, 640, 21), (480, 640, 35), (480, 640, 41), (480, 640, 31),
               (960, 1280, 35), (960, 1280, 75))
#: the sets ``quick`` keeps (one of Table 2's, one of Tables 7-8's)
QUICK_SETS = ((480, 640, 21), (480, 640, 41))


def _median_ms(run: Callable[[], object], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        run()
        times.append(time.perf_counter() - start)
    return float(np.median(times) * 1e3)


def _pan_kernel(side: int, variant: int) -> np.ndarray:
    """A ``side``-pixel horizontal smear left of the centre (a pan during the exposure); the
    ``variant`` nudges the weights so that no plan is reused from the deblurring cache."""
    q = side // 2
    kernel = np.zeros((side, side))
    kernel[q, :q + 1] = 1.0 + 1e-6 * (variant + 1) * np.arange(q + 1)
    return kernel / kernel.sum()


def timing(*, quick: bool = False, progress: Callable[[str], None] | None = None,
           repeats: int | None = None) -> ExperimentResult:
    """Median times of PSF estimation, deblurring and stitching (``quick``: one run each,
    only the :data:`QUICK_SETS`).

    Examples
    --------
    >>> from eye_vision.experiments.timing import timing
    >>> r = timing(quick=True)                                    # doctest: +SKIP
    >>> r.columns[:3]                                             # doctest: +SKIP
    ('case', 'image', 'kernel')
    """
    from eye_vision.deblur import deconvolution_plan
    from eye_vision.experiments.panorama_sweep import make_sweep, panorama_scene
    from eye_vision.panorama import stitch
    from eye_vision.psf import psf_from_timeline
    from eye_vision.render import render_view

    say = progress if progress is not None else (lambda message: None)
    repeats = repeats if repeats is not None else (1 if quick else 3)
    sets = [s for s in DEBLUR_SETS if not quick or s in QUICK_SETS]
    rng = np.random.default_rng(0)
    columns = ("case", "image", "kernel", "channels", "method", "median ms", "repeats")
    rows = []
    plant, tl = Plant.thesis(), Timeline.step(0, 4)
    vga = Camera.from_field_of_view(640, 480, horizontal_fov_deg=60.0)
    rows.append(("psf", "640x480", 0, 0, "psf_from_timeline",
                 _median_ms(lambda: psf_from_timeline(plant, tl, (1 / 30, 2 / 30), vga), max(repeats, 5)),
                 max(repeats, 5)))
    count = 0
    for height, width, side in sets:
        for channels in (3, 1):
            image = rng.integers(0, 256, (height, width, channels) if channels == 3 else (height, width),
                                 dtype=np.uint8)
            for method in ("richardson_lucy", "wiener"):
                say(f"  timing: deblur {width}x{height}, {side}x{side}, {channels} channel(s), {method}")

                def run(image=image, side=side, method=method):
                    nonlocal count
                    count += 1
                    plan = deconvolution_plan(_pan_kernel(side, count), image.shape, method=method)
                    return plan(image)

                run()   # warm-up: FFT plans, imports
                rows.append(("deblur", f"{width}x{height}", side, channels, method,
                             _median_ms(run, repeats), repeats))
    say("  timing: stitching a 5-frame scan")
    sweep = make_sweep(levels=(0, 4, 8, 12, 16))
    scene = panorama_scene()   # sharp views: the stitching time does not depend on blur
    frames = [render_view(scene, sweep.camera, angle) for angle in sweep.starts_deg]
    model = {"plant": sweep.plant, "timeline": sweep.timeline, "camera": sweep.camera}
    stitch(frames, **model)   # warm-up
    per_frame = _median_ms(lambda: stitch(frames, **model), repeats) / len(frames)
    rows.append(("stitch", "640x480", 0, 3, "dynamics-based, per frame", per_frame, repeats))
    setup = (f"this machine's CPU, one process, median of {repeats} run(s) after a warm-up; images of random "
             "8-bit noise (the time does not depend on content), kernels a horizontal pan smear of the "
             "given side; deblurring = plan (for a new kernel) + application with mirror padding "
             "(eqs 33-34); stitching = model placement (eqs 28-32) + feather blending of a 5-frame VGA "
             "scan, per frame")
    notes = ("Table 2 timed MATLAB (PSF + deconvlucy) on a 2011 desktop; Tables 7-8 a GTX 770 GPU; "
             "Tables 9-10 the GPU and CPU of that desktop: ours is NumPy/SciPy FFTs on a shared 2-core "
             "machine",) + (("--quick: one run each, only the VGA 21x21 and 41x41 sets",) if quick else ())
    return ExperimentResult("timing", "Computation times (Tables 2-3, 7-10, §4.2.2)", setup, columns,
                            tuple(rows), {}, notes)
