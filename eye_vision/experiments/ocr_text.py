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

__all__ = ["MEAN_RATE_DEG_S", "OCR_FRAME_RATE_HZ", "ocr_experiment"]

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
    columns = ("command", "text", "print", "path px", "psf", *(f"{v} %" for v in variants))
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
            rows.append((*head, *("n/a" for _ in variants)))
        else:
            mode = 6 if text_name == "sentence" else 7   # Tesseract: a block of lines / a single line
            scores = {v: ocr.ocr_accuracy(as_uint8(frames[v]), OCR_TEXTS[text_name], page_segmentation=mode)
                      for v in variants}
            rows.append((*head, *(round(100.0 * scores[v].rate, 1) for v in variants)))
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
