"""Figs 14 and 19–24: oscillatory motion of 1, 2 and 4 levels filmed at 10.4 fps.

The thesis drives the eye with a periodic command of one, two and four PZT steps and
films at 10.4 fps with long exposures, so one exposure holds a full ringing cycle: the
paths overlap and the PSFs have several peaks (its kernels are 11×11 for one step and
21×21 for two). Here the command is a square wave between level 0 and ``A`` that toggles
at every frame start (half period 1/10.4 s); the frame of interest is frame 4, exposed for
its whole period from a toggle, so it holds one complete decaying ring (overshoot 54 %,
turning points at distinct positions — the multiple peaks).
"""

from __future__ import annotations

import numpy as np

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
from eye_vision.quality import normalized_differences
from qcontrol.plant import Plant
from qcontrol.timeline import Timeline

__all__ = ["OSCILLATION_FPS", "oscillation", "square_wave"]

OSCILLATION_FPS = 10.4  # Fig 14: "Images are obtained at 10.4fps"


def square_wave(amplitude: int, half_period: float, toggles: int) -> Timeline:
    """Command toggling between level 0 and ``amplitude`` every ``half_period`` s, from t = 0.

    Examples
    --------
    >>> from eye_vision.experiments.oscillation import square_wave
    >>> tl = square_wave(2, 0.1, 4)
    >>> tl.deltas.tolist(), tl.final_level
    ([2, -2, 2, -2], 0)
    """
    deltas = [amplitude if i % 2 == 0 else -amplitude for i in range(toggles)]
    return Timeline(times=np.arange(toggles) * half_period, deltas=np.array(deltas), initial_level=0)


def _peaks(kernel: np.ndarray) -> int:
    """Local maxima of the kernel's column profile above 5 % of its peak (the PSF's peaks)."""
    from scipy.signal import find_peaks

    profile = np.pad(kernel.sum(axis=0), 1)
    return int(find_peaks(profile, height=0.05 * profile.max())[0].size)


def oscillation(*, quick: bool = False, progress: Progress = None, seed: int = 1) -> ExperimentResult:
    """Deblurring frames of 1-, 2- and 4-level oscillations with their multi-peak PSFs.

    ``quick``: amplitudes 1 and 2 only.

    Examples
    --------
    >>> from eye_vision.experiments.oscillation import oscillation
    >>> r = oscillation(quick=True)                     # doctest: +SKIP
    >>> r.column("psf peaks")                           # doctest: +SKIP
    """
    plant, camera = Plant.thesis(), vga_camera()
    scene = natural_scene("astronaut", grey=True)   # grey: a 4-level ring needs ~750 views
    period = 1.0 / OSCILLATION_FPS
    frame = 4
    window = ((frame - 1) * period, frame * period)
    amplitudes = (1, 2) if quick else (1, 2, 4)
    columns = ("levels", "path px", "psf", "psf peaks", *(f"PSNR {v} dB" for v in ("blurry", *DEBLUR_METHODS)),
               *(f"SSIM {v}" for v in ("blurry", *DEBLUR_METHODS)),
               *(f"diff {v}" for v in ("blurry", *DEBLUR_METHODS)))
    rows, images = [], {}
    for a in amplitudes:
        if progress is not None:
            progress(f"  oscillation: {a} level(s)")
        timeline = square_wave(a, period, frame + 2)
        st = study_frame(scene, camera, plant, timeline, window, seed=seed)
        ratios = normalized_differences(st.difference, "richardson_lucy")
        path_px = mean_rate(plant, timeline, window) * period * camera.pixels_per_degree()
        rows.append((a, round(path_px, 1), f"{st.kernel.shape[0]}x{st.kernel.shape[1]}", _peaks(st.kernel),
                     *(round(st.psnr[v], 2) for v in ("blurry", *DEBLUR_METHODS)),
                     *(round(st.ssim[v], 3) for v in ("blurry", *DEBLUR_METHODS)),
                     *(round(ratios[v], 3) for v in ("blurry", *DEBLUR_METHODS))))
        images.update(study_images(f"{a}level", st))
        images.setdefault("sharp", as_uint8(st.sharp))
    setup = (f"Thesis plant; VGA camera, 60 deg field of view; grey astronaut scene "
             f"with shot + read noise. Square-wave command 0 <-> A levels toggling every "
             f"{period * 1e3:.1f} ms (= the frame period at {OSCILLATION_FPS} fps); frame {frame} exposed "
             f"[{window[0] * 1e3:.1f}, {window[1] * 1e3:.1f}] ms. PSF from the timeline; PSNR / SSIM on "
             "the central 80 %; diff = eqs 14-15 normalised by Richardson-Lucy's.")
    notes = tuple(f"{r[0]} level(s): PSF {r[2]} with {r[3]} peaks; blurry {r[4]} dB -> best deblurred "
                  f"{max(r[5:5 + len(DEBLUR_METHODS)])} dB" for r in rows)
    return ExperimentResult("oscillation", "Figs 14, 19-24: oscillatory motion of 1, 2, 4 levels at 10.4 fps",
                            setup, columns, tuple(rows), images, notes)
