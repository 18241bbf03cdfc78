"""Figs 7–8 and 15–18: the frame of interest after an MSDSVS saccade versus after a step.

The thesis moves the eye 0→4 levels with vibration-suppression (MSDSVS) commands and with
an unshaped step, films at 29 fps, and compares the frames taken while the motion settles:
the shaped command leaves less blur (Fig 8), its PSF piles up at the target, left of the
centre (Fig 16), and the step's PSF is spread out (Fig 18). Here frame ``k`` exposes the
whole period ``[(k−1)/29, k/29]`` s (the command starts with frame 1); frames 2 and 3 are
studied (the thesis's frame of interest is the third).
"""

from __future__ import annotations

from eye_vision.experiments.common import (
    DEBLUR_METHODS,
    Progress,
    as_uint8,
    mean_rate,
    study_frame,
    study_images,
    vga_camera,
)
from eye_vision.experiments.result import ExperimentResult
from eye_vision.experiments.scenes import natural_scene
from eye_vision.psf import psf_centroid
from eye_vision.quality import normalized_differences
from qcontrol.plant import Plant
from qcontrol.synth.saccade import saccade
from qcontrol.timeline import Timeline

__all__ = ["FRAME_RATE_HZ", "saccade_vs_step"]

FRAME_RATE_HZ = 29.0  # Figs 15, 17: "Images are taken at 29fps"


def saccade_vs_step(*, quick: bool = False, progress: Progress = None, seed: int = 1) -> ExperimentResult:
    """Blur, PSF and deblurring quality of frames 2 and 3 after MSDSVS 0→4 and step 0→4.

    ``quick``: frame 2 only, on a grey scene.

    Examples
    --------
    >>> from eye_vision.experiments.saccade_vs_step import saccade_vs_step
    >>> r = saccade_vs_step(quick=True)                      # doctest: +SKIP
    >>> r.column("path px")                                  # doctest: +SKIP
    """
    plant, camera = Plant.thesis(), vga_camera()
    scene = natural_scene("astronaut", grey=quick)
    commands = {"MSDSVS 0->4": saccade(plant, 0, 4), "step 0->4": Timeline.step(0, 4)}
    frames = (2,) if quick else (2, 3)
    reference = "richardson_lucy"   # step 8 of §3.5.2 normalises by the thesis's own method (RL)
    psnr_cols = tuple(f"PSNR {v} dB" for v in ("blurry", *DEBLUR_METHODS))
    diff_cols = tuple(f"diff {v}" for v in ("blurry", *DEBLUR_METHODS))
    columns = ("command", "frame", "exposure ms", "path px", "psf", "psf centroid col", *psnr_cols,
               "SSIM blurry", *(f"SSIM {m}" for m in DEBLUR_METHODS), *diff_cols, "grad blurry",
               *(f"grad {m}" for m in DEBLUR_METHODS), "grad sharp")
    rows, images = [], {}
    for name, timeline in commands.items():
        for k in frames:
            window = ((k - 1) / FRAME_RATE_HZ, k / FRAME_RATE_HZ)
            if progress is not None:
                progress(f"  saccade_vs_step: {name}, frame {k}")
            st = study_frame(scene, camera, plant, timeline, window, seed=seed)
            path_px = mean_rate(plant, timeline, window) * (window[1] - window[0]) * camera.pixels_per_degree()
            ratios = normalized_differences(st.difference, reference)
            rows.append((name, k, f"{window[0] * 1e3:.1f}-{window[1] * 1e3:.1f}", round(path_px, 1),
                         f"{st.kernel.shape[0]}x{st.kernel.shape[1]}", round(psf_centroid(st.kernel)[1], 2),
                         *(round(st.psnr[v], 2) for v in ("blurry", *DEBLUR_METHODS)),
                         round(st.ssim["blurry"], 3), *(round(st.ssim[m], 3) for m in DEBLUR_METHODS),
                         *(round(ratios[v], 3) for v in ("blurry", *DEBLUR_METHODS)),
                         round(st.peak_gradient["blurry"], 1),
                         *(round(st.peak_gradient[m], 1) for m in DEBLUR_METHODS),
                         round(st.peak_gradient["sharp"], 1)))
            if k == 2:
                tag = "msdsvs" if name.startswith("MSDSVS") else "step"
                images.update(study_images(tag, st))
                images.setdefault("sharp", as_uint8(st.sharp))
    setup = (f"Thesis plant (14.4 Hz, zeta 0.19); VGA camera, 60 deg horizontal field of view "
             f"({camera.pixels_per_degree():.2f} px/deg); {'grey' if quick else 'colour'} astronaut scene "
             f"(scikit-image), rendered through the rotation homography with shot + read noise; "
             f"{FRAME_RATE_HZ:g} fps, each frame exposed for its whole period, the command at t = 0. "
             "PSF from the timeline (the plant the renderer uses). PSNR / SSIM on the central 80 %; "
             "diff = thesis difference value (eqs 14-15) normalised by Richardson-Lucy's (step 8); "
             "grad = mean peak horizontal gradient (Table 17), grey levels per pixel.")
    by = {(r[0], r[1]): r for r in rows}
    notes = []
    for k in frames:
        a, b = by["MSDSVS 0->4", k], by["step 0->4", k]
        notes.append(f"frame {k}: MSDSVS path {a[3]} px (PSF {a[4]}, centroid {a[5]:+.2f} cols) vs step "
                     f"{b[3]} px (PSF {b[4]}, centroid {b[5]:+.2f} cols); blurry PSNR {a[6]} vs {b[6]} dB")
    notes = tuple(notes)
    return ExperimentResult("saccade_vs_step", "Figs 7-8, 15-18: frame of interest after MSDSVS vs step",
                            setup, columns, tuple(rows), images, notes)
