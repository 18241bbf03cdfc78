"""Fig 12 / §3.3: what a wrong plant model costs — the method's stated weakness, quantified.

The thesis's sensitivity analysis (Fig 12) shows the predicted motion, hence the PSF,
degrading with errors in the natural frequency (the worse) and the damping ratio. Here the
frame is rendered with the true plant (thesis, 14.4 Hz, ζ = 0.19) during the MSDSVS 0→4
saccade (Fig 6(b)'s commands, designed on the true plant), the first 29 fps frame
``[0, 1/29]`` s, which holds the whole move; it is deblurred with PSFs predicted from
plants whose natural frequency is off by ±1, 2, 5, 10 % or whose damping is off by ±10, 20 %.
"""

from __future__ import annotations

import numpy as np

from eye_vision import quality
from eye_vision.experiments.common import (
    DEBLUR_METHODS,
    Progress,
    as_uint8,
    deblur_all,
    psf_picture,
    vga_camera,
)
from eye_vision.experiments.result import ExperimentResult
from eye_vision.experiments.scenes import natural_scene
from eye_vision.psf import psf_from_timeline
from eye_vision.render import SensorNoise, render_blurred, render_view
from qcontrol.plant import Plant
from qcontrol.simulate import Response
from qcontrol.synth.saccade import saccade
from qcontrol.timeline import Timeline

__all__ = ["FREQUENCY_ERRORS", "DAMPING_ERRORS", "model_mismatch"]

FREQUENCY_ERRORS = (-0.10, -0.05, -0.02, -0.01, 0.01, 0.02, 0.05, 0.10)
DAMPING_ERRORS = (-0.20, -0.10, 0.10, 0.20)


def _model(true_plant: Plant, parameter: str, error: float) -> Plant:
    if parameter == "natural frequency":
        return true_plant.replace(natural_frequency_hz=true_plant.natural_frequency_hz * (1 + error))
    if parameter == "damping ratio":
        return true_plant.replace(damping_ratio=true_plant.damping_ratio * (1 + error))
    return true_plant


def model_mismatch(*, quick: bool = False, progress: Progress = None, seed: int = 1) -> ExperimentResult:
    """PSNR of each method with the exact PSF and with PSFs from mis-identified plants.

    Two frames (29 fps, whole-period exposures): frame 1 of the MSDSVS 0→4 saccade (the move
    itself) and frame 2 of the unshaped step 0→4 (its ringing, where a phase error grows).
    ``quick``: the step frame with +5 % frequency and +20 % damping errors only.

    Examples
    --------
    >>> from eye_vision.experiments.mismatch import model_mismatch
    >>> r = model_mismatch(quick=True)                   # doctest: +SKIP
    >>> r.column("lost wiener dB")                       # doctest: +SKIP
    """
    true_plant, camera = Plant.thesis(), vga_camera()
    scene = natural_scene("astronaut", grey=True)
    frames = {"MSDSVS 0->4, frame 1": (saccade(true_plant, 0, 4), (0.0, 1.0 / 29.0)),
              "step 0->4, frame 2": (Timeline.step(0, 4), (1.0 / 29.0, 2.0 / 29.0))}
    cases = [("exact", 0.0)]
    if quick:
        frames.pop("MSDSVS 0->4, frame 1")
        cases += [("natural frequency", 0.05), ("damping ratio", 0.20)]
    else:
        cases += [("natural frequency", e) for e in FREQUENCY_ERRORS]
        cases += [("damping ratio", e) for e in DAMPING_ERRORS]
    columns = ("frame", "parameter", "error %", "RMS path error px", "psf",
               *(f"PSNR {m} dB" for m in DEBLUR_METHODS), *(f"lost {m} dB" for m in DEBLUR_METHODS))
    rows, images, blurry_psnr, moved = [], {}, {}, {}
    for label, (timeline, window) in frames.items():
        tag = "msdsvs" if label.startswith("MSDSVS") else "step"
        blurry = render_blurred(scene, camera, true_plant, timeline, window, noise=SensorNoise(), seed=seed)
        sharp = render_view(scene, camera, float(Response(true_plant, timeline).angle(window[0])))
        blurry_psnr[label] = quality.psnr(blurry, sharp, trim=0.1)
        images[f"{tag}_blurry"], images[f"{tag}_sharp"] = as_uint8(blurry), as_uint8(sharp)
        t = np.linspace(*window, 2001)
        true_angle = Response(true_plant, timeline).angle(t)
        moved[label] = float(np.ptp(true_angle)) * camera.pixels_per_degree()
        exact: dict[str, float] = {}
        for parameter, error in cases:
            if progress is not None:
                progress(f"  mismatch: {label}, {parameter} {error:+.0%}")
            model = _model(true_plant, parameter, error)
            model_angle = Response(model, timeline).angle(t)
            rms_px = float(np.sqrt(np.mean((model_angle - true_angle) ** 2))) * camera.pixels_per_degree()
            kernel = psf_from_timeline(model, timeline, window, camera)
            restored, _ = deblur_all(blurry, kernel)
            psnr = {m: quality.psnr(restored[m], sharp, trim=0.1) for m in DEBLUR_METHODS}
            if parameter == "exact":
                exact = psnr
            if (parameter, error) in (("exact", 0.0), ("natural frequency", 0.05), ("damping ratio", 0.20)):
                case = {"exact": "exact", "natural frequency": "fn+5", "damping ratio": "zeta+20"}[parameter]
                images.update({f"{tag}_{case}_{m}": as_uint8(restored[m]) for m in DEBLUR_METHODS})
                images[f"{tag}_{case}_psf"] = psf_picture(kernel)
            rows.append((label, parameter, round(100 * error, 1), round(rms_px, 2),
                         f"{kernel.shape[0]}x{kernel.shape[1]}", *(round(psnr[m], 2) for m in DEBLUR_METHODS),
                         *(round(exact[m] - psnr[m], 2) for m in DEBLUR_METHODS)))
    setup = ("True plant: thesis (14.4 Hz, zeta 0.19), which the renderer uses and the MSDSVS commands are "
             "designed on; grey astronaut scene, shot + read noise, 29 fps whole-period exposures. Blurry "
             "PSNR (central 80 %): " + ", ".join(f"{k} {v:.2f} dB (moved {moved[k]:.1f} px)"
                                                  for k, v in blurry_psnr.items()) +
             ". Each row deblurs the same frame with the PSF predicted by a mis-identified plant; 'lost' = "
             "PSNR with the exact PSF minus PSNR with that one (negative: the wrong PSF happened to score "
             "higher); RMS path error = model vs true angle during the exposure, in pixels.")
    notes = []
    n = len(DEBLUR_METHODS)
    for label in frames:
        mine = [r for r in rows if r[0] == label and r[1] != "exact"]
        if mine:
            worst = max(mine, key=lambda r: max(r[-n:]))
            costs = ", ".join(f"{m} {v} dB" for m, v in zip(DEBLUR_METHODS, worst[-n:], strict=True))
            notes.append(f"{label}: the costliest error is {worst[1]} {worst[2]:+g} % ({worst[3]} px RMS path "
                         f"error): {costs}")
    return ExperimentResult("mismatch", "Fig 12 / §3.3: PSNR lost to plant-model errors", setup, columns,
                            tuple(rows), images, tuple(notes))
