"""Appendix C (Figs 101–102): feature matching between neighbouring frames, blurry vs deblurred.

The dynamics-based deblurring recovers the high frequencies that feature detectors need.
The frames are the §5.4 sweep's (:mod:`eye_vision.experiments.panorama_sweep`: step moves,
33 ms exposures, rendered from the true motion with shot and read noise); each is
deblurred by :func:`eye_vision.deblur` with its timeline PSF (Wiener).  For every pair of
neighbouring frames, SIFT keypoints (OpenCV) are matched with Lowe's ratio test and a
homography is fitted by RANSAC (3 px); counted are the RANSAC inliers and, of those, the
*correct* ones: within 3 px of where the true rotation homography (eq 28) maps them —
between the exposure-start orientations for sharp and deblurred frames, between the
PSF-centroid orientations (eqs 30–31) for blurry ones, where their content sits.

Run: ``eye-vision experiment feature_matches -o DIR``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from eye_vision.camera import Camera
from eye_vision.experiments.result import ExperimentResult

__all__ = ["PairMatches", "feature_matches", "match_pair"]

#: RANSAC reprojection threshold and the tolerance of a correct match, pixels
RANSAC_PX = 3.0
CORRECT_PX = 3.0


@dataclass(frozen=True)
class PairMatches:
    """SIFT + RANSAC between two frames.

    Attributes
    ----------
    matches : int
        Ratio-test matches.
    inliers : int
        RANSAC homography inliers (0 if no homography was found).
    correct : int
        Inliers within :data:`CORRECT_PX` of the true mapping.
    picture : ndarray or None
        The inlier matches drawn side by side (``draw=True``).

    Examples
    --------
    >>> import dataclasses
    >>> from eye_vision.experiments.feature_matches import PairMatches
    >>> [f.name for f in dataclasses.fields(PairMatches)]
    ['matches', 'inliers', 'correct', 'picture']
    """

    matches: int
    inliers: int
    correct: int
    picture: np.ndarray | None = None


def _grey8(image: np.ndarray) -> np.ndarray:
    image = np.asarray(image)
    if image.ndim == 3:
        image = cv2.cvtColor(np.ascontiguousarray(image), cv2.COLOR_RGB2GRAY)
    if image.dtype != np.uint8:
        image = np.clip(np.rint(image), 0, 255).astype(np.uint8)
    return image


def match_pair(first: np.ndarray, second: np.ndarray, true_mapping: np.ndarray, *,
               ratio: float = 0.75, draw: bool = False) -> PairMatches:
    """Match SIFT features of ``first`` to ``second`` and fit a RANSAC homography.

    ``true_mapping`` is the 3×3 homography taking a pixel ``(col, row, 1)`` of ``first`` to
    ``second`` (for a rotating camera ``H₂⁻¹ H₁``, eq 28).

    Examples
    --------
    >>> import numpy as np
    >>> from skimage import data
    >>> from eye_vision.experiments.feature_matches import match_pair
    >>> image = data.camera()
    >>> right = [[1.0, 0, 12], [0, 1, 0], [0, 0, 1]]        # column c of the first is c + 12 of the second
    >>> m = match_pair(image[:, 12:], image[:, :-12], right)
    >>> m.inliers > 100, m.correct == m.inliers
    (True, True)
    """
    sift = cv2.SIFT_create()
    a, b = _grey8(first), _grey8(second)
    keys_a, desc_a = sift.detectAndCompute(a, None)
    keys_b, desc_b = sift.detectAndCompute(b, None)
    if desc_a is None or desc_b is None or len(keys_a) < 2 or len(keys_b) < 2:
        return PairMatches(0, 0, 0, None)
    pairs = cv2.BFMatcher(cv2.NORM_L2).knnMatch(desc_a, desc_b, k=2)
    good = [p[0] for p in pairs if len(p) == 2 and p[0].distance < ratio * p[1].distance]
    inliers, correct, mask = 0, 0, None
    if len(good) >= 4:
        src = np.float32([keys_a[m.queryIdx].pt for m in good])
        dst = np.float32([keys_b[m.trainIdx].pt for m in good])
        homography, mask = cv2.findHomography(src, dst, cv2.RANSAC, RANSAC_PX)
        if homography is not None:
            keep = mask.ravel().astype(bool)
            inliers = int(keep.sum())
            mapped = np.c_[src[keep], np.ones(inliers)] @ np.asarray(true_mapping, float).T
            error = np.hypot(*(mapped[:, :2] / mapped[:, 2:] - dst[keep]).T)
            correct = int((error < CORRECT_PX).sum())
    picture = None
    if draw:
        flags = mask.ravel() if mask is not None else [0] * len(good)
        shown = [m for m, k in zip(good, flags, strict=True) if k]
        picture = cv2.drawMatches(a, keys_a, b, keys_b, shown, None,
                                  flags=cv2.DrawMatchesFlags_NOT_DRAW_SINGLE_POINTS)
    return PairMatches(len(good), inliers, correct, picture)


def _mapping(camera: Camera, first_deg: float, second_deg: float) -> np.ndarray:
    """Pixel of the frame at ``first_deg`` -> pixel of the frame at ``second_deg`` (eq 28)."""
    return np.linalg.inv(camera.homography(second_deg)) @ camera.homography(first_deg)


def feature_matches(*, quick: bool = False, progress: Callable[[str], None] | None = None,
                    levels: Sequence[int] | None = None) -> ExperimentResult:
    """Inliers between neighbouring frames of the sweep: blurry, deblurred (Wiener), sharp
    (``quick``: the 5-frame scan 0-4-8-12-16 at QVGA).

    Examples
    --------
    >>> from eye_vision.experiments.feature_matches import feature_matches
    >>> r = feature_matches(quick=True)                           # doctest: +SKIP
    >>> r.column("variant")                                        # doctest: +SKIP
    ['blurry', 'deblurred (Wiener)', 'sharp (reference)']
    """
    from eye_vision.deblur import deblur
    from eye_vision.experiments.panorama_sweep import SWEEP_LEVELS, make_sweep, panorama_scene, render_sweep
    from eye_vision.psf import psf_centroid, psf_from_timeline

    say = progress if progress is not None else (lambda message: None)
    levels = tuple(levels) if levels is not None else ((0, 4, 8, 12, 16) if quick else SWEEP_LEVELS)
    width, height = (320, 240) if quick else (640, 480)
    sweep = make_sweep(levels=levels, camera=Camera.from_field_of_view(width, height, horizontal_fov_deg=50.0))
    cam, plant, tl = sweep.camera, sweep.plant, sweep.timeline
    say(f"  feature matches: rendering {len(levels)} frames")
    blurry, sharp = render_sweep(sweep, panorama_scene())
    kernels = [psf_from_timeline(plant, tl, e, cam) for e in tl.exposures]
    say("  feature matches: deblurring")
    deblurred = [deblur(frame, k, method="wiener", regularization="laplacian")
                 for frame, k in zip(blurry, kernels, strict=True)]
    f = cam.focal_length_px
    # eq 31: a blurry frame's content sits at the start angle plus its PSF centroid
    centroid_deg = [a + math.degrees(math.atan(-psf_centroid(k)[1] / f))
                    for a, k in zip(sweep.starts_deg, kernels, strict=True)]
    variants = {"blurry": (blurry, centroid_deg), "deblurred (Wiener)": (deblurred, list(sweep.starts_deg)),
                "sharp (reference)": (sharp, list(sweep.starts_deg))}
    columns = ("variant", "pairs", "matches mean", "inliers mean", "inliers min", "correct inliers mean",
               "correct share", "pairs without a homography")
    rows, images, counts = [], {}, {}
    steps = np.abs(np.diff(sweep.starts_deg))
    busiest = int(np.argmax(steps))
    for name, (frames, angles) in variants.items():
        say(f"  feature matches: {name}")
        results = [match_pair(frames[i], frames[i + 1], _mapping(cam, angles[i], angles[i + 1]),
                              draw=(i == busiest and not name.startswith("sharp")))
                   for i in range(len(frames) - 1)]
        inliers = np.array([r.inliers for r in results])
        correct = np.array([r.correct for r in results])
        counts[name] = inliers
        rows.append((name, len(results), float(np.mean([r.matches for r in results])), float(inliers.mean()),
                     int(inliers.min()), float(correct.mean()),
                     float(correct.sum() / inliers.sum()) if inliers.sum() else float("nan"),
                     int((inliers == 0).sum())))
        if results[busiest].picture is not None:
            images[name.split(" ")[0]] = results[busiest].picture
    better = int((counts["deblurred (Wiener)"] > counts["blurry"]).sum())
    notes = (f"deblurred frames give more RANSAC inliers than the blurry ones in {better} of "
             f"{len(counts['blurry'])} neighbouring pairs (Appendix C: 'an increased number of feature "
             f"matching')",
             f"pictures: the inlier matches of pair {busiest + 1}-{busiest + 2}, blurry and deblurred "
             "(Figs 101-102)")
    setup = (f"the §5.4 sweep ({len(levels)} frames, levels {'-'.join(map(str, levels))}, step moves, 33 ms "
             f"exposures, mean rate {sweep.mean_rate_deg_s:.1f} deg/s), {width}x{height} camera, 50 deg "
             "field, shot + read noise; Wiener deblurring with the timeline PSF (Laplacian regularisation); "
             "OpenCV SIFT, ratio test 0.75, "
             f"RANSAC homography {RANSAC_PX:g} px; correct = within {CORRECT_PX:g} px of the true rotation "
             "homography (eq 28)")
    return ExperimentResult("feature_matches", "Feature matches between neighbouring frames, blurry vs "
                            "deblurred (Appendix C, Figs 101-102)", setup, columns, tuple(rows), images, notes)
