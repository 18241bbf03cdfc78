"""§3.9 (Figs 36–44): deblurring judged by OCR.

Set-up, as the thesis states it: a printed page in the scene, a VGA frame at 30 fps (a
1/30 s exposure) during which the camera turns at a mean angular speed of 32.5 deg/s.
What the thesis leaves open is filled in explicitly: the camera (60° horizontal field of
view, 9.67 px/deg, so 32.5 deg/s × 1/30 s ≈ 10.5 px of path), the command (an unshaped
0→2 step, the exposure placed where the mean speed is 32.5 deg/s, which is the start of its
first swing back; and, for contrast, the MSDSVS saccade 0→2 with the same mean speed), the
print size (capitals 12, 16 and 22 px), sensor noise (shot + read, 8 bits, seeded). The
PSF comes from the timeline (never from the image), and the frame is rendered through the
true rotation homography. Engine: Tesseract 5 (the thesis used Microsoft OneNote's OCR).
"""

from __future__ import annotations

import cv2
import numpy as np

from eye_vision import ocr
from eye_vision.experiments.common import (
    DEBLUR_METHODS,
    Progress,
    as_uint8,
    deblur_all,
    mean_rate,
    psf_picture,
    vga_camera,
    window_for_mean_rate,
)
from eye_vision.experiments.result import ExperimentResult
from eye_vision.experiments.scenes import OCR_TEXTS, PRINT_SIZES, printed_page
from eye_vision.psf import psf_from_timeline
from eye_vision.render import SensorNoise, render_blurred, render_view
from qcontrol.plant import Plant
from qcontrol.simulate import Response
from qcontrol.synth.saccade import saccade
from qcontrol.timeline import Timeline

__all__ = ["MEAN_RATE_DEG_S", "OCR_FRAME_RATE_HZ", "ocr_experiment", "ocr_seed_sweep"]

MEAN_RATE_DEG_S = 32.5    # §3.9: mean angular velocity during the exposure
OCR_FRAME_RATE_HZ = 30.0  # §3.9: VGA at 30 fps


def _commands(plant: Plant) -> dict[str, Timeline]:
    return {"step 0->2": Timeline.step(0, 2), "MSDSVS 0->2": saccade(plant, 0, 2)}


def ocr_experiment(*, quick: bool = False, progress: Progress = None, seed: int = 1) -> ExperimentResult:
    """Recognition rates of blurry, deblurred (every method + ``unsupervised_wiener``) and sharp text.

    Cases: letters and digits (large print) and the 100-character sentence at three print
    sizes under the step, and the sentence (medium) under the MSDSVS saccade; ``quick``
    runs only the sentence (medium, step).

    Examples
    --------
    >>> from eye_vision.experiments.ocr_text import ocr_experiment
    >>> r = ocr_experiment(quick=True)                               # doctest: +SKIP
    >>> r.column("blurry %"), r.column("sharp %")                    # doctest: +SKIP
    """
    plant, camera = Plant.thesis(), vga_camera()
    duration = 1.0 / OCR_FRAME_RATE_HZ
    reason = ocr.unavailable_reason()
    variants = ("blurry", *DEBLUR_METHODS, "unsupervised_wiener", "sharp")
    columns = ("command", "text", "print", "path px", "psf", *(f"{v} %" for v in variants),
               "inaccurate chars (" + " / ".join(variants) + ")")
    cases = [("step 0->2", "sentence", "medium")]
    if not quick:
        cases = [("step 0->2", "letters", "large"), ("step 0->2", "digits", "large"),
                 ("step 0->2", "sentence", "small"), *cases, ("step 0->2", "sentence", "large"),
                 ("MSDSVS 0->2", "sentence", "medium")]
    commands = _commands(plant)
    windows = {name: window_for_mean_rate(plant, tl, duration, MEAN_RATE_DEG_S, latest_start=0.03)
               for name, tl in commands.items()}
    rows, images, readings = [], {}, []
    for command_name, text_name, print_size in cases:
        timeline, window = commands[command_name], windows[command_name]
        if progress is not None:
            progress(f"  ocr: {text_name} ({print_size} print), {command_name}")
        kernel = psf_from_timeline(plant, timeline, window, camera)
        page = printed_page(OCR_TEXTS[text_name], print_size)
        blurry = render_blurred(page, camera, plant, timeline, window, noise=SensorNoise(), seed=seed)
        sharp = render_view(page, camera, float(Response(plant, timeline).angle(window[0])))
        restored, _ = deblur_all(blurry, kernel, peer=True)
        frames = {"blurry": blurry, **restored, "sharp": sharp}
        path_px = mean_rate(plant, timeline, window) * duration * camera.pixels_per_degree()
        scale, stroke, _ = PRINT_SIZES[print_size]
        cap = cv2.getTextSize("H", cv2.FONT_HERSHEY_SIMPLEX, scale, stroke)[0][1]
        head = (command_name, text_name, f"{print_size} ({cap} px caps)",
                round(path_px, 1), f"{kernel.shape[0]}x{kernel.shape[1]}")
        if reason is not None:
            rows.append((*head, *("n/a" for _ in variants), "n/a"))
        else:
            mode = 6 if text_name == "sentence" else 7   # Tesseract: a block of lines / a single line
            scores = {v: ocr.ocr_accuracy(as_uint8(frames[v]), OCR_TEXTS[text_name], page_segmentation=mode)
                      for v in variants}
            rows.append((*head, *(round(100.0 * scores[v].rate, 1) for v in variants),
                         " / ".join(str(scores[v].inaccurate) for v in variants)))
            if text_name == "sentence" and print_size == "medium":
                readings += [f"{command_name}, {v}: {scores[v].correct}/{scores[v].total} correct, "
                             f"{scores[v].inaccurate} inaccurate, read {scores[v].recognized!r}"
                             for v in variants]
        if (command_name, text_name, print_size) == ("step 0->2", "sentence", "medium"):
            images = {v: as_uint8(frames[v]) for v in variants}
            images["psf"] = psf_picture(kernel)
    t0, t1 = windows["step 0->2"]
    s0, s1 = windows["MSDSVS 0->2"]
    setup = (f"Thesis plant (14.4 Hz, zeta 0.19, 0.6407 deg/level); VGA camera, 60 deg horizontal field "
             f"of view ({camera.pixels_per_degree():.2f} px/deg); 1/30 s exposures with a mean angular "
             f"speed of {MEAN_RATE_DEG_S} deg/s (§3.9): step 0->2 exposed [{t0 * 1e3:.2f}, {t1 * 1e3:.2f}] "
             f"ms, MSDSVS 0->2 exposed [{s0 * 1e3:.2f}, {s1 * 1e3:.2f}] ms. Printed page (Hershey "
             f"simplex, capitals 12 / 16 / 22 px for small / medium / large) rendered through the "
             f"rotation homography with shot + read noise (seed {seed}); PSF from the timeline. "
             f"Rates: characters recovered in order (whitespace ignored) / characters in the text, "
             f"read by Tesseract{' (absent)' if reason else ''} as a single line (--psm 7: letters, digits) "
             f"or a block (--psm 6: the sentence).")
    notes = [reason] if reason is not None else readings
    return ExperimentResult("ocr", "§3.9: OCR recognition rate of blurry, deblurred and sharp text", setup,
                            columns, tuple(rows), images, tuple(notes))


def ocr_seed_sweep(*, quick: bool = False, progress: Progress = None, seeds: int = 10) -> ExperimentResult:
    """The §3.9 headline case (sentence, medium print, step 0→2) over several sensor-noise seeds.

    OCR of a blurry frame is fragile — Tesseract may drop a whole line for one noise draw and
    not for the next — so one seed is not a measurement. This repeats the rendering with
    seeds ``1..seeds`` (``quick``: 2) and reports each variant's mean, min and max rate.

    Examples
    --------
    >>> from eye_vision.experiments.ocr_text import ocr_seed_sweep
    >>> r = ocr_seed_sweep(quick=True)                                 # doctest: +SKIP
    >>> r.column("mean %")                                             # doctest: +SKIP
    """
    plant, camera = Plant.thesis(), vga_camera()
    duration = 1.0 / OCR_FRAME_RATE_HZ
    timeline = Timeline.step(0, 2)
    window = window_for_mean_rate(plant, timeline, duration, MEAN_RATE_DEG_S, latest_start=0.03)
    kernel = psf_from_timeline(plant, timeline, window, camera)
    text = OCR_TEXTS["sentence"]
    page = printed_page(text, "medium")
    variants = ("blurry", *DEBLUR_METHODS)
    seed_list = tuple(range(1, (2 if quick else seeds) + 1))
    reason = ocr.unavailable_reason()
    rates: dict[str, list[float]] = {v: [] for v in variants}
    sharp_rate = float("nan")
    if reason is None:
        sharp = render_view(page, camera, float(Response(plant, timeline).angle(window[0])))
        sharp_rate = 100.0 * ocr.ocr_accuracy(sharp, text).rate
        for seed in seed_list:
            if progress is not None:
                progress(f"  ocr_seeds: seed {seed}")
            blurry = render_blurred(page, camera, plant, timeline, window, noise=SensorNoise(), seed=seed)
            restored, _ = deblur_all(blurry, kernel)
            frames = {"blurry": blurry, **restored}
            for v in variants:
                rates[v].append(100.0 * ocr.ocr_accuracy(as_uint8(frames[v]), text).rate)
    columns = ("variant", "mean %", "min %", "max %", "gain over blurry (mean, points)", "of sharp (mean)",
               *(f"seed {s} %" for s in seed_list))
    rows = []
    for v in variants:
        if reason is not None:
            rows.append((v, *("n/a" for _ in columns[1:])))
            continue
        mean = float(np.mean(rates[v]))
        rows.append((v, round(mean, 1), round(min(rates[v]), 1), round(max(rates[v]), 1),
                     round(mean - float(np.mean(rates["blurry"])), 1), f"{mean / sharp_rate:.1%}",
                     *(round(r, 1) for r in rates[v])))
    setup = (f"As the ocr experiment's headline row (100-character sentence, 16 px capitals, step 0->2, 1/30 s "
             f"exposure [{window[0] * 1e3:.2f}, {window[1] * 1e3:.2f}] ms at a mean {MEAN_RATE_DEG_S} deg/s, "
             f"VGA, 60 deg field of view), rendered with sensor-noise seeds {seed_list[0]}..{seed_list[-1]}. "
             f"The sharp frame (no noise) reads {sharp_rate:.1f} %.")
    notes = (reason,) if reason is not None else ()
    return ExperimentResult("ocr_seeds", "§3.9: OCR rates over sensor-noise draws (headline case)", setup,
                            columns, tuple(rows), {}, notes)
