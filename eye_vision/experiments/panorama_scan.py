"""§5.1, Fig 53: total scan time against image quality, vibration suppression vs steps.

The eye visits levels 0, 4, 8, 12, 16 (``scenarios/scan_fig53.yaml``), a 33 ms exposure at
each, and the time given to every move is swept; ``t_stationary`` (Fig 52) is that move
slot plus the exposure, the time from a new command to the end of the next exposure.
Each frame is rendered from the true motion with sensor noise, deblurred with the model's
PSF (Wiener, Laplacian regularisation) and scored with the thesis's difference value
(eqs 14–15) against the sharp view at its exposure start; the mean and spread over the
frames taken after a move are plotted against the total scan time, for MSDSVS
(vibration-suppressing: fewest switches, and time-optimal) and step commands.  MSDSVS cannot fit a move
slot shorter than its own command (those points are absent).  The planner's answer
(:func:`eye_vision.panorama.planning.plan_scan`, 25 fps clock: a 40 ms frame period, room
for the 33 ms exposure; 1 px bound) is added.

Run: ``eye-vision experiment panorama_scan -o DIR``.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from eye_vision.camera import Camera
from eye_vision.deblur import deconvolution_plan
from eye_vision.experiments.panorama_sweep import DEBLUR_OPTIONS, panorama_scene
from eye_vision.experiments.result import ExperimentResult
from eye_vision.panorama.planning import plan_scan
from eye_vision.psf import psf_from_timeline
from eye_vision.quality import difference_value
from eye_vision.render import SensorNoise, render_blurred, render_view
from qcontrol.plant import Plant
from qcontrol.simulate import Response
from qcontrol.synth import get_method
from qcontrol.synth.base import ScanTask
from qcontrol.synth.scan import compose_scan

__all__ = ["scan_tradeoff"]

LEVELS = (0, 4, 8, 12, 16)
PLANNER_FRAME_PERIOD_S = 0.04     # the planner's frame clock: 25 fps
METHODS = {"MSDSVS (vibration suppression)": ("msdsvs", {"objective": "min_switches"}),
           "MSDSVS time-optimal": ("msdsvs", {"objective": "min_time"}),
           "step": ("step", {})}


def _figure(series: dict[str, list[tuple[float, float, float]]]) -> np.ndarray:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7, 4.2), dpi=100)
    ax = fig.add_subplot()
    for (name, points), marker in zip(series.items(), ("o", "^", "s"), strict=False):
        if points:
            t, mean, std = (np.array(v) for v in zip(*points, strict=True))
            ax.errorbar(t * 1e3, mean, yerr=std, marker=marker, capsize=3, label=name)
    ax.set_xlabel("total scan time [ms]")
    ax.set_ylabel("difference value after deblurring (lower is better)")
    ax.set_title("Fig 53: scan time vs image quality, 4 moves over 16 levels")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[..., :3].copy()


def scan_tradeoff(*, quick: bool = False, progress: Callable[[str], None] | None = None) -> ExperimentResult:
    """Run the Fig 53 sweep (``quick``: QVGA frames, three move slots).

    Examples
    --------
    >>> from eye_vision.experiments.panorama_scan import scan_tradeoff
    >>> scan_tradeoff(quick=True).columns[:3]                      # doctest: +SKIP
    ('method', 't_stationary ms', 'scan time ms')
    """
    say = progress if progress is not None else (lambda message: None)
    plant = Plant.thesis()
    width, height = (320, 240) if quick else (640, 480)
    camera = Camera.from_field_of_view(width, height, horizontal_fov_deg=50.0)
    scene = panorama_scene()
    scene = np.ascontiguousarray(scene[..., 1])          # grey: three times cheaper to render
    if quick:
        scene = scene[::2, ::2].copy()
    exposure = 0.033
    slots = (0.01, 0.04, 0.08) if quick else (0.005, 0.01, 0.02, 0.03, 0.04, 0.05, 0.06, 0.08, 0.10)
    columns = ("method", "t_stationary ms", "scan time ms", "difference mean", "difference std",
               "blurry difference mean")
    rows, series = [], {name: [] for name in METHODS}
    for name, (method, options) in METHODS.items():
        for slot in slots:
            try:
                timeline = compose_scan(get_method(method), plant, ScanTask(LEVELS, exposure, slot), options)
            except ValueError as error:
                say(f"  {name}, move slot {slot * 1e3:g} ms: {str(error).split(':')[-1].strip()}")
                rows.append((name, (slot + exposure) * 1e3, float("nan"), float("nan"), float("nan"),
                             float("nan")))
                continue
            model = timeline.plant
            response = Response(model, timeline)
            scores, raw = [], []
            for j, window in enumerate(timeline.exposures[1:], start=1):
                blurry = render_blurred(scene, camera, model, timeline, window, noise=SensorNoise(), seed=j)
                sharp = render_view(scene, camera, float(response.angle(window.start)))
                psf = psf_from_timeline(model, timeline, window, camera)
                deblurred = deconvolution_plan(psf, blurry.shape, **DEBLUR_OPTIONS)(blurry)
                scores.append(difference_value(deblurred, sharp).value)
                raw.append(difference_value(blurry, sharp).value)
            total = timeline.exposures[-1].end
            rows.append((name, (slot + exposure) * 1e3, total * 1e3, float(np.mean(scores)),
                         float(np.std(scores)), float(np.mean(raw))))
            series[name].append((total, float(np.mean(scores)), float(np.std(scores))))
            say(f"  {name}, t_stationary {(slot + exposure) * 1e3:.0f} ms: scan {total * 1e3:.0f} ms, "
                f"difference {np.mean(scores):.2f}")
    plans = []
    for methods in (["msdsvs", "time_optimal", "step"], ["step"]):
        plan = plan_scan(plant, LEVELS, camera, exposure_s=exposure,
                         frame_period_s=PLANNER_FRAME_PERIOD_S, max_blur_px=1.0, methods=methods)
        plans.append(f"planner ({', '.join(methods)}; {1 / PLANNER_FRAME_PERIOD_S:g} fps clock, "
                     f"33 ms exposure, <= 1 px): {plan.message}; moves {', '.join(plan.move_methods)}")
    notes = tuple(plans) + (
        "t_stationary = move slot + exposure (Fig 52: from a new command to the end of the next exposure); "
        "MSDSVS points are missing where its command is longer than the move slot",
        "difference value: thesis eqs 14-15 of the deblurred frame against the sharp frame at its exposure "
        "start, mean and standard deviation over the four frames taken after moves; 'blurry' is the same "
        "for the frame before deblurring",
    )
    setup = (f"thesis plant, levels {'-'.join(map(str, LEVELS))}, exposure 33 ms, move slots "
             f"{', '.join(f'{s * 1e3:g}' for s in slots)} ms; {width}x{height} camera, 50 deg field; grey "
             f"scene from skimage pictures + printed text; sensor noise 4000 e- full well, 4 e- read, 8 bit; "
             f"Wiener deblurring with the model PSF (Laplacian regularisation)")
    return ExperimentResult("panorama_scan", "Scan time vs image quality (§5.1, Fig 53)", setup, columns,
                            tuple(rows), {"fig53": _figure(series)}, notes)
