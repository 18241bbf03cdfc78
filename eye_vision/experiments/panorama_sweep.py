"""§5.4 (Figs 58–60): a 17-frame VGA sweep stitched every way, against OpenCV's stitcher.

The eye sweeps right and left over the thesis plant's range (levels 0, 2, …, 16, …, 2, 0:
17 frames), a 33 ms exposure at every position and 20 ms step moves between them, so
every frame is taken while the camera still rings (mean rate during the exposures
≈ 37 °/s, the thesis's 36.1 °/s).  Blurry frames are rendered from the true motion with
shot + read noise; the reference is the panorama of the sharp frames at the true
exposure-start angles on the same canvas (Fig 58(c)).  Compared (difference value,
eqs 14–15, lower is better):

* dynamics-based + Wiener deblurring (frames at the exposure start, Fig 58(a)), deconvolved
  on the cylinder around the pan axis (the centre PSF then fits the whole frame) and, as
  the thesis, on the image plane;
* dynamics-based on the blurry frames (at the PSF centroid, eqs 30–32, Fig 58(b)), and at
  the exposure start (what ignoring eqs 30–32 costs);
* dynamics-based + deblurring + refinement;
* OpenCV's feature-based ``cv2.Stitcher`` (PANORAMA) on the same blurry frames, and on
  the frames deblurred by the model (the strongest feature-based baseline), scored
  against its own panorama of the sharp frames after a feature homography (as §5.4 did);
* the model error of §5.3: the prediction plant 5 % off in natural frequency, stitched
  without and with refinement (misalignment in pixels against the true placements).

Run: ``eye-vision experiment panorama_sweep -o DIR`` (writes the panoramas,
the comparison figure and ``panorama_sweep.md``).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from eye_vision.camera import Camera
from eye_vision.experiments.result import ExperimentResult
from eye_vision.panorama import Panorama, Placement, stitch
from eye_vision.panorama.alignment import (
    common_rectangle,
    measured_misalignment_px,
    panorama_difference,
    placement_error_px,
)
from eye_vision.panorama.peer import feature_stitch, register_to
from eye_vision.panorama.stitching import deblur_frames
from eye_vision.render import SensorNoise, render_blurred, render_view
from qcontrol.plant import Plant
from qcontrol.simulate import Response, velocity
from qcontrol.synth import get_method
from qcontrol.synth.base import ScanTask
from qcontrol.synth.scan import compose_scan
from qcontrol.timeline import Timeline

__all__ = ["Sweep", "disturbed", "make_sweep", "panorama_scene", "panorama_sweep", "render_sweep"]

#: Wiener options of the deblurred cases (Laplacian regularisation: the better of the two
#: regularisers on these frames; see docs/vision.md).
DEBLUR_OPTIONS = {"regularization": "laplacian"}
SWEEP_LEVELS = tuple(range(0, 17, 2)) + tuple(range(14, -1, -2))


def panorama_scene(rows: int = 760, cols: int = 1700) -> np.ndarray:
    """A wide RGB test scene from images shipped in scikit-image (nothing downloaded):
    astronaut, coffee and rocket side by side above a strip of printed text.

    Examples
    --------
    >>> from eye_vision.experiments.panorama_sweep import panorama_scene
    >>> scene = panorama_scene()
    >>> scene.shape, scene.dtype
    ((760, 1700, 3), dtype('uint8'))
    """
    from skimage import data

    from eye_vision.experiments.scenes import text_scene

    half = rows // 2
    pictures = [data.astronaut(), data.coffee(), data.rocket()]
    top = np.concatenate([p[:half] if p.shape[0] >= half else
                          cv2.resize(p, (p.shape[1] * half // p.shape[0], half)) for p in pictures], axis=1)
    top = cv2.resize(top, (cols, half), interpolation=cv2.INTER_AREA) if top.shape[1] < cols else top[:, :cols]
    text = text_scene(["The quick brown fox jumps over the lazy dog 0123456789",
                       "PACK MY BOX WITH FIVE DOZEN LIQUOR JUGS - SAID THE EYES"],
                      size=(rows - half, cols), scale=1.0)
    return np.concatenate([top, np.dstack([text] * 3)], axis=0)


@dataclass(frozen=True, eq=False)
class Sweep:
    """A scan and its camera.

    Attributes
    ----------
    plant : Plant
        The true plant (frames are rendered on it).
    timeline : Timeline
        The scan command with one exposure per frame.
    camera : Camera
        VGA camera.
    starts_deg : tuple of float
        True pan angle at each exposure start.
    mean_rate_deg_s : float
        Mean |angular velocity| during the exposures.

    Examples
    --------
    >>> from eye_vision.experiments.panorama_sweep import make_sweep
    >>> sweep = make_sweep(levels=(0, 4))
    >>> [p.pan_deg for p in sweep.truth][0], len(sweep.starts_deg)
    (0.0, 2)
    """

    plant: Plant
    timeline: Timeline
    camera: Camera
    starts_deg: tuple[float, ...]
    mean_rate_deg_s: float

    @property
    def truth(self) -> tuple[Placement, ...]:
        """The true placements (exposure-start orientations)."""
        return tuple(Placement(a, 0.0, "start") for a in self.starts_deg)


def make_sweep(plant: Plant | None = None, *, levels: Sequence[int] = SWEEP_LEVELS,
               exposure_s: float = 0.033, move_time_s: float = 0.020, method: str = "step",
               camera: Camera | None = None) -> Sweep:
    """The scan of §5.4: ``levels`` visited with ``method`` moves (a ``ScanTask``).

    Examples
    --------
    >>> from eye_vision.experiments.panorama_sweep import make_sweep
    >>> sweep = make_sweep()
    >>> len(sweep.timeline.exposures), round(sweep.mean_rate_deg_s, 1)
    (17, 37.0)
    """
    plant = plant if plant is not None else Plant.thesis()
    camera = camera if camera is not None else Camera.from_field_of_view(640, 480, horizontal_fov_deg=50.0)
    timeline = compose_scan(get_method(method), plant, ScanTask(tuple(levels), exposure_s, move_time_s), {})
    response = Response(plant, timeline)
    starts = tuple(float(response.angle(e.start)) for e in timeline.exposures)
    rates = [float(np.mean(np.abs(velocity(plant, timeline, np.linspace(e.start, e.end, 401)))))
             for e in timeline.exposures]
    return Sweep(plant, timeline, camera, starts, float(np.mean(rates)))


def render_sweep(sweep: Sweep, scene: np.ndarray, *, noise: SensorNoise | None | str = "default",
                 seed: int = 0, progress: Callable[[str], None] | None = None
                 ) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Blurry frames of the true motion (seeded noise; ``"default"``: ``SensorNoise()``) and
    the sharp frames at the exposure starts.

    Examples
    --------
    >>> import numpy as np, eye_vision as ev
    >>> from eye_vision.experiments.panorama_sweep import make_sweep, render_sweep
    >>> sweep = make_sweep(levels=(0, 2), camera=ev.Camera(64, 48, 69.0))
    >>> blurry, sharp = render_sweep(sweep, np.zeros((120, 160), np.uint8), noise=None)
    >>> len(blurry), blurry[1].shape, sharp[0].dtype
    (2, (48, 64), dtype('uint8'))
    """
    noise = SensorNoise() if noise == "default" else noise
    blurry, sharp = [], []
    for i, (window, start) in enumerate(zip(sweep.timeline.exposures, sweep.starts_deg, strict=True)):
        blurry.append(render_blurred(scene, sweep.camera, sweep.plant, sweep.timeline, window,
                                     noise=noise, seed=seed + i))
        sharp.append(render_view(scene, sweep.camera, start))
        if progress is not None:
            progress(f"  rendered frame {i + 1}/{len(sweep.starts_deg)}")
    return blurry, sharp


def _detuned(plant: Plant, error: float) -> Plant:
    """``plant`` with every natural frequency scaled by ``1 + error``."""
    changes = {"natural_frequency_hz": plant.natural_frequency_hz * (1 + error)}
    if plant.large_stroke_frequency_hz is not None:
        changes["large_stroke_frequency_hz"] = plant.large_stroke_frequency_hz * (1 + error)
    return plant.replace(**changes)


def disturbed(timeline: Timeline, *, at_s: float = 0.30, levels: int = -2, width_s: float = 0.003) -> Timeline:
    """``timeline`` with an unmodelled pulse (a knock on the mount, §5.5): ``levels`` for
    ``width_s`` seconds from ``at_s`` — the prediction does not know it.

    Examples
    --------
    >>> from eye_vision.experiments.panorama_sweep import disturbed, make_sweep
    >>> tl = make_sweep().timeline
    >>> hit = disturbed(tl)
    >>> int(hit.levels_at(0.301)) - int(tl.levels_at(0.301)), hit.final_level == tl.final_level
    (-2, True)
    """
    times = np.concatenate([timeline.times, [at_s, at_s + width_s]])
    deltas = np.concatenate([timeline.deltas, [levels, -levels]])
    order = np.argsort(times, kind="stable")
    return Timeline(times=times[order], deltas=deltas[order].tolist(), initial_level=timeline.initial_level,
                    min_level=timeline.min_level, max_level=timeline.max_level,
                    exposures=timeline.exposures, plant=timeline.plant, meta=dict(timeline.meta))


def _peer_difference(blurry, sharp) -> tuple[str, float, float, np.ndarray | None]:
    """(message, difference, seconds, panorama) of cv2.Stitcher on the blurry frames,
    scored against its own stitch of the sharp frames."""
    start = time.perf_counter()
    result = feature_stitch(blurry)
    seconds = time.perf_counter() - start
    if not result.success:
        return result.message, float("nan"), seconds, None
    reference = feature_stitch(sharp)
    if not reference.success:
        return f"{result.message}; its sharp-frame reference failed", float("nan"), seconds, result.image
    registered = register_to(result.image, reference.image)
    if registered is None:
        return f"{result.message}; no homography onto its reference", float("nan"), seconds, result.image
    warped, valid = registered
    valid &= warped.max(axis=-1) > 0 if warped.ndim == 3 else warped > 0
    ref_valid = reference.image.max(axis=-1) > 0 if reference.image.ndim == 3 else reference.image > 0
    value = panorama_difference(warped, valid, reference.image, ref_valid)
    return result.message, value, seconds, result.image


def _figure(panels: dict[str, np.ndarray], values: dict[str, float]) -> np.ndarray:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    rows = (len(panels) + 1) // 2
    fig = Figure(figsize=(12, 3.1 * rows + 3.0), dpi=90)
    grid = fig.add_gridspec(rows + 1, 2, height_ratios=[1.0] * rows + [0.9])
    for k, (title, image) in enumerate(panels.items()):
        ax = fig.add_subplot(grid[k // 2, k % 2])
        ax.imshow(image, cmap="gray" if image.ndim == 2 else None)
        ax.set_title(title, fontsize=10)
        ax.set_axis_off()
    ax = fig.add_subplot(grid[-1, :])
    names = list(values)
    shown = [0.0 if np.isnan(v) else v for v in values.values()]
    bars = ax.barh(names, shown, color=["tab:blue"] * (len(names) - 1) + ["tab:red"])
    for bar, v in zip(bars, values.values(), strict=True):
        ax.text(bar.get_width(), bar.get_y() + bar.get_height() / 2,
                " failed" if np.isnan(v) else f" {v:.2f}", va="center", fontsize=8)
    ax.set_xlabel("difference value vs the sharp-frame panorama (eqs 14-15), lower is better")
    ax.invert_yaxis()
    ax.tick_params(labelsize=8)
    fig.tight_layout()
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[..., :3].copy()


def panorama_sweep(*, quick: bool = False, progress: Callable[[str], None] | None = None,
                   frequency_error: float = 0.05, hfov_deg: float = 50.0,
                   frame_size: tuple[int, int] | None = None) -> ExperimentResult:
    """Run the §5.4 comparison (``quick``: 5 frames; ``hfov_deg``: the camera's field —
    narrower means more pixels per degree, so more blur for the same motion; ``frame_size``:
    ``(width, height)``, by default VGA, QVGA when ``quick`` — at QVGA the blur in pixels
    halves and deblurring gains little, so the quick demo's Fig 58 row is full-run only).

    Examples
    --------
    >>> from eye_vision.experiments.panorama_sweep import panorama_sweep
    >>> result = panorama_sweep(quick=True)                       # doctest: +SKIP
    >>> result.column("case")[0]                                  # doctest: +SKIP
    'sharp frames at the true angles (reference)'
    """
    say = progress if progress is not None else (lambda message: None)
    levels = (0, 4, 8, 12, 16) if quick else SWEEP_LEVELS
    width, height = frame_size or ((320, 240) if quick else (640, 480))  # QVGA renders ~8x faster
    camera = Camera.from_field_of_view(width, height, horizontal_fov_deg=hfov_deg)
    sweep = make_sweep(levels=levels, camera=camera)
    scene = panorama_scene()
    cam, tl, plant = sweep.camera, sweep.timeline, sweep.plant
    say(f"panorama sweep: {len(levels)} frames, mean rate {sweep.mean_rate_deg_s:.1f} deg/s in exposure")
    blurry, sharp = render_sweep(sweep, scene, progress=say)
    truth = sweep.truth
    reference = stitch(sharp, angles=[(a, 0.0) for a in sweep.starts_deg], camera=cam)
    canvas = reference.canvas
    deblurred, _ = deblur_frames(blurry, plant, tl, tl.exposures, cam, options=DEBLUR_OPTIONS)
    cases: list[tuple[str, Panorama, list[np.ndarray]]] = []
    model = {"timeline": tl, "camera": cam, "canvas": canvas}

    def run(name: str, frames: list[np.ndarray], measured_frames: list[np.ndarray], **options) -> None:
        say(f"  stitching: {name}")
        start = time.perf_counter()
        pano = stitch(frames, **model, **options)
        cases.append((name, pano, measured_frames, time.perf_counter() - start))

    wiener = {"deblur": "wiener", "deblur_options": DEBLUR_OPTIONS}
    run("dynamics + Wiener deblurring", blurry, deblurred, plant=plant, **wiener)
    run("dynamics, blurry at the PSF centroid (eqs 30-32)", blurry, blurry, plant=plant)
    run("dynamics, blurry at the exposure start", blurry, blurry, plant=plant, anchor="start")
    run("dynamics + deblurring + refinement", blurry, deblurred, plant=plant, refine=True, **wiener)
    for error in (frequency_error, -frequency_error):
        wrong = _detuned(plant, error)
        off, _ = deblur_frames(blurry, wrong, tl, tl.exposures, cam, options=DEBLUR_OPTIONS)
        run(f"{error:+.0%} fn model: deblurring, no refinement", blurry, off, plant=wrong, **wiener)
        run(f"{error:+.0%} fn model: deblurring + refinement", blurry, off, plant=wrong, refine=True,
            frequency_uncertainty=max(abs(error), 0.05), **wiener)
    plane, _ = deblur_frames(blurry, plant, tl, tl.exposures, cam, options=DEBLUR_OPTIONS, rectify=False)
    run("dynamics + Wiener deblurring on the image plane (thesis; not rectified)", blurry, plane,
        plant=plant, deblur_rectify=False, **wiener)
    columns = ("case", "frames", "difference", "vs dynamics+deblur", "misalignment mean px",
               "misalignment max px", "placement error mean px", "seconds")
    rows = [("sharp frames at the true angles (reference)", len(sharp), 0.0, "", 0.0, 0.0, 0.0, "")]
    values: dict[str, float] = {}
    base = None
    # one evaluation region for every dynamics-based case: where all of them and the reference cover
    everywhere = np.logical_and.reduce([reference.covered] + [c[1].covered for c in cases])
    region = common_rectangle(everywhere)
    for name, pano, measured_frames, seconds in cases:
        value = panorama_difference(pano.image, pano.covered, reference.image, reference.covered,
                                    region=region)
        base = value if base is None else base
        error = placement_error_px(pano.placements, truth, cam, canvas)
        shift = measured_misalignment_px(measured_frames, pano.placements, cam, canvas,
                                         reference.image, reference.covered)
        shift = np.hypot(*shift.T)
        rows.append((name, len(blurry), value, f"{(value - base) / base:+.0%}" if value != base else "",
                     float(np.nanmean(shift)), float(np.nanmax(shift)), float(error.mean()),
                     round(seconds, 3)))
        values[name] = value
    # §5.5: an unmodelled knock on the mount; frames rendered from the disturbed motion
    hit = disturbed(tl)
    hit_sweep = Sweep(plant, hit, cam, tuple(float(Response(plant, hit).angle(e.start)) for e in hit.exposures),
                      sweep.mean_rate_deg_s)
    say("  disturbance: rendering the knocked sweep")
    hit_blurry, hit_sharp = render_sweep(hit_sweep, scene, seed=100)
    hit_reference = stitch(hit_sharp, angles=[(a, 0.0) for a in hit_sweep.starts_deg], camera=cam,
                           canvas=canvas)
    hit_deblurred, _ = deblur_frames(hit_blurry, plant, tl, tl.exposures, cam, options=DEBLUR_OPTIONS)
    for refine in (False, True):
        pano = stitch(hit_blurry, plant=plant, timeline=tl, camera=cam, canvas=canvas, refine=refine, **wiener)
        shift = np.hypot(*measured_misalignment_px(hit_deblurred, pano.placements, cam, canvas,
                                                   hit_reference.image, hit_reference.covered).T)
        error = placement_error_px(pano.placements, hit_sweep.truth, cam, canvas)
        value = panorama_difference(pano.image, pano.covered, hit_reference.image, hit_reference.covered)
        rows.append(("knock (-2 levels for 3 ms at 300 ms, unmodelled): deblurring"
                     + (" + refinement" if refine else ", no refinement"), len(hit_blurry), value, "",
                     float(np.nanmean(shift)), float(np.nanmax(shift)), float(error.mean()), ""))
    say("  cv2.Stitcher (PANORAMA) on the blurry, the deblurred and the sharp frames")
    message, peer_value, peer_seconds, peer_image = _peer_difference(blurry, sharp)
    rows.append(("cv2.Stitcher PANORAMA (feature-based): " + message, len(blurry), peer_value,
                 "" if np.isnan(peer_value) else f"{(peer_value - base) / base:+.0%}",
                 float("nan"), float("nan"), float("nan"), round(peer_seconds, 3)))
    values["cv2.Stitcher (feature-based)"] = peer_value
    # the strongest feature-based baseline: the stitcher given the frames deblurred by the model
    message, peer_sharpened, seconds, _ = _peer_difference(deblurred, sharp)
    rows.append(("cv2.Stitcher PANORAMA on the deblurred frames: " + message, len(blurry), peer_sharpened,
                 "" if np.isnan(peer_sharpened) else f"{(peer_sharpened - base) / base:+.0%}",
                 float("nan"), float("nan"), float("nan"), round(seconds, 3)))
    values["cv2.Stitcher on deblurred frames"] = peer_sharpened
    panels = {"sharp frames, true angles (reference, Fig 58c)": reference.image,
              "dynamics + Wiener deblurring (Fig 58a)": cases[0][1].image,
              "dynamics, blurry frames (Fig 58b)": cases[1][1].image}
    if peer_image is not None:
        panels["cv2.Stitcher on the blurry frames (Fig 59)"] = peer_image
    shown = {k: v for k, v in values.items() if "fn model" not in k}
    images = {"reference": reference.image, "deblurred": cases[0][1].image, "blurry": cases[1][1].image,
              "refined": cases[3][1].image, "comparison": _figure(panels, shown)}
    if peer_image is not None:
        images["opencv"] = peer_image
    improvement = "n/a (the feature-based stitcher failed)" if np.isnan(peer_value) else \
        f"{(peer_value - base) / peer_value:.0%} lower than cv2.Stitcher's {peer_value:.2f}"
    strongest = {"the blurry frames at the PSF centroid": values[cases[1][0]],
                 "cv2.Stitcher on the deblurred frames": peer_sharpened,
                 "cv2.Stitcher on the blurry frames": peer_value}
    ok = {k: v for k, v in strongest.items() if not np.isnan(v)}
    best = min(ok, key=ok.get)
    notes = [f"dynamics + deblurring: difference {base:.2f}, {improvement} (thesis Fig 60: 41 % better "
             f"than the conventional stitchers on average)",
             f"strongest baseline: {best} ({ok[best]:.2f}); dynamics + deblurring ({base:.2f}) is "
             f"{abs(ok[best] - base) / ok[best]:.0%} {'lower' if base < ok[best] else 'higher'} (margin "
             f"{ok[best] - base:+.2f}); failed: {', '.join(k for k in strongest if k not in ok) or 'none'}"]
    for k in (5, 7):
        steps = cases[k][1].refinement
        notes.append(f"{rows[k][0].split(' fn')[0]} natural-frequency error: misalignment {rows[k][4]:.2f} px "
                     f"mean ({rows[k][5]:.2f} max) uncorrected, {rows[k + 1][4]:.2f} px "
                     f"({rows[k + 1][5]:.2f} max) refined; {sum(s.accepted for s in steps)} of "
                     f"{len(steps) - 1} frames corrected, smallest overlap "
                     f"{min(s.overlap for s in steps[1:]):.0%}")
    knock = [r for r in rows if r[0].startswith("knock")]
    notes.append(f"knock on the mount (§5.5, unmodelled): misalignment {knock[0][4]:.2f} px mean "
                 f"({knock[0][5]:.2f} max) from the model alone, {knock[1][4]:.2f} px ({knock[1][5]:.2f} max) "
                 f"refined")
    notes += [
        "the feature-based stitcher is scored against its own panorama of the sharp frames after a "
        "SIFT homography (its spherical geometry differs from the planar canvas), as §5.4 did",
        "misalignment: sub-pixel phase correlation of each projected frame (deblurred where deblurring "
        "is on) against the reference panorama; placement error: distance of the frame centre and "
        "corners from where the true start angle puts them (blurry frames at the centroid are off the "
        "start by design; a frame deblurred with a detuned PSF is itself shifted, so its content, not "
        "its start angle, is what refinement aligns)",
        "every dynamics-based case is scored on the same region (where all of them cover); the knock rows "
        "against the sharp panorama of the knocked motion, on their own region",
    ]
    if any(r[2] < base for r in rows if " fn model" in r[0]):
        notes.append("a detuned model scored lower than the matching one: the difference value rewards "
                     "smoothing, and feather-blending frames a detuned model misplaces by ~0.5 px averages "
                     "away deblurring noise (compare frame by frame, or with blend='none')")
    setup = (f"thesis plant (14.4 Hz, zeta 0.19), scan levels {'-'.join(map(str, levels))} with step moves "
             f"(33 ms exposure, 20 ms move slots), mean rate {sweep.mean_rate_deg_s:.1f} deg/s during the "
             f"exposures; {width}x{height} camera, {hfov_deg:g} deg horizontal field "
             f"(f = {cam.focal_length_px:.1f} px); "
             f"scene {scene.shape[1]}x{scene.shape[0]} (skimage astronaut, coffee, rocket + printed text); "
             f"sensor noise: full well 4000 e-, read noise 4 e-, 8 bit; {canvas.projection} canvas "
             f"{canvas.shape[1]}x{canvas.shape[0]}, feather blending; Wiener with Laplacian regularisation")
    return ExperimentResult("panorama_sweep", "Dynamics-based panorama vs feature-based stitching "
                            "(§5.4, Figs 58-60)", setup, columns, tuple(rows), images, tuple(notes))
