"""Single-frame experiments of the thesis (chapters III–IV): pure functions returning an
:class:`ExperimentResult` (a table, images, notes), and :func:`run_all` which writes them.

==================  ===========================================================================
``ocr``             §3.9: Tesseract recognition rate, blurry / deblurred / sharp text at VGA
``saccade_vs_step`` Figs 7–8, 15–18: the frame of interest after an MSDSVS saccade vs a step
``oscillation``     Figs 14, 19–24: oscillations of 1, 2, 4 levels at 10.4 fps (multi-peak PSFs)
``mismatch``        Fig 12 / §3.3: PSNR lost when the PSF's plant is off in frequency or damping
``ocr_seeds``       §3.9's headline case over several sensor-noise draws (OCR of blur is fragile)
``panorama_sweep``  §5.4: panoramas from a sweep, dynamics-based vs feature-based (panorama package)
``panorama_scan``   Fig 53: scan time vs image quality, t_stationary swept (panorama package)
``panorama_blending`` the §5.4 sweep: feather vs multi-band (bands, weights), linear vs cubic warps
``timing``          Tables 2–3, 7–10, §4.2.2: PSF, deblurring and stitching times on this CPU
``disturbance``     §5.5: an unmodelled knock vs the predicted PSF and panorama placement
``feature_matches`` Appendix C: SIFT + RANSAC inliers between neighbouring frames, blurry vs deblurred
==================  ===========================================================================

Each experiment takes ``quick`` (fewer cases, for tests) and ``progress`` (a callable
receiving one-line messages, or ``None``).
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Sequence
from pathlib import Path

from eye_vision.experiments.result import ExperimentResult, write_result

__all__ = ["EXPERIMENTS", "ExperimentResult", "run_all", "write_result"]


def _ocr(**kw) -> ExperimentResult:
    from eye_vision.experiments.ocr_text import ocr_experiment
    return ocr_experiment(**kw)


def _ocr_seeds(**kw) -> ExperimentResult:
    from eye_vision.experiments.ocr_text import ocr_seed_sweep
    return ocr_seed_sweep(**kw)


def _panorama_sweep(**kw) -> ExperimentResult:
    from eye_vision.experiments.panorama_sweep import panorama_sweep
    return panorama_sweep(**kw)


def _panorama_blending(**kw) -> ExperimentResult:
    from eye_vision.experiments.panorama_blending import blending_study
    return blending_study(**kw)


def _panorama_scan(**kw) -> ExperimentResult:
    from eye_vision.experiments.panorama_scan import scan_tradeoff
    return scan_tradeoff(**kw)


def _saccade(**kw) -> ExperimentResult:
    from eye_vision.experiments.saccade_vs_step import saccade_vs_step
    return saccade_vs_step(**kw)


def _oscillation(**kw) -> ExperimentResult:
    from eye_vision.experiments.oscillation import oscillation
    return oscillation(**kw)


def _timing(**kw) -> ExperimentResult:
    from eye_vision.experiments.timing import timing
    return timing(**kw)


def _disturbance(**kw) -> ExperimentResult:
    from eye_vision.experiments.disturbance import disturbance
    return disturbance(**kw)


def _feature_matches(**kw) -> ExperimentResult:
    from eye_vision.experiments.feature_matches import feature_matches
    return feature_matches(**kw)


def _mismatch(**kw) -> ExperimentResult:
    from eye_vision.experiments.mismatch import model_mismatch
    return model_mismatch(**kw)


#: name -> experiment function ``(*, quick=False, progress=None) -> ExperimentResult``.
EXPERIMENTS: dict[str, Callable[..., ExperimentResult]] = {
    "saccade_vs_step": _saccade,
    "oscillation": _oscillation,
    "mismatch": _mismatch,
    "ocr": _ocr,
    "ocr_seeds": _ocr_seeds,
    "panorama_sweep": _panorama_sweep,
    "panorama_scan": _panorama_scan,
    "panorama_blending": _panorama_blending,
    "timing": _timing,
    "disturbance": _disturbance,
    "feature_matches": _feature_matches,
}


def run_all(out_dir: str | os.PathLike, *, progress: Callable[[str], None] | None = None,
            quick: bool = False, names: Sequence[str] | None = None) -> list[ExperimentResult]:
    """Run every experiment (or those in ``names``), writing ``<name>.md`` + PNGs into
    ``out_dir`` (created if missing).

    Returns the results in :data:`EXPERIMENTS` order (each has ``.to_markdown()``).

    Examples
    --------
    >>> from eye_vision import experiments
    >>> list(experiments.EXPERIMENTS)
    ['saccade_vs_step', 'oscillation', 'mismatch', 'ocr', 'ocr_seeds', 'panorama_sweep', 'panorama_scan',
     'panorama_blending', 'timing', 'disturbance', 'feature_matches']
    >>> results = experiments.run_all("vision-results", progress=print)   # doctest: +SKIP
    """
    chosen = list(EXPERIMENTS) if names is None else list(names)
    unknown = [n for n in chosen if n not in EXPERIMENTS]
    if unknown:
        raise ValueError(f"names={unknown!r} must be experiments: {', '.join(EXPERIMENTS)}")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    results = []
    for name, experiment in EXPERIMENTS.items():
        if name not in chosen:
            continue
        if progress is not None:
            progress(f"vision experiment {name} ...")
        started = time.perf_counter()
        result = experiment(quick=quick, progress=progress)
        write_result(result, out)
        results.append(result)
        if progress is not None:
            progress(f"    {name} done in {time.perf_counter() - started:.1f} s")
    return results
