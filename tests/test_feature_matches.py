"""Appendix C: SIFT + RANSAC between neighbouring frames — ground-truth mappings, and more
inliers on deblurred than on blurry frames of the rendered sweep."""

from __future__ import annotations

import numpy as np
import pytest
from skimage import data

from eye_vision.experiments.feature_matches import feature_matches, match_pair

SHIFT_12 = np.array([[1.0, 0, 12], [0, 1, 0], [0, 0, 1]])   # column c of the first = c + 12 of the second


def test_a_known_shift_is_matched_and_every_inlier_is_correct():
    image = data.camera()[128:384, 100:400]
    m = match_pair(image[:, 12:], image[:, :-12], SHIFT_12)
    assert m.inliers > 50 and m.correct == m.inliers and m.matches >= m.inliers


def test_correctness_is_judged_against_the_true_mapping():
    image = data.camera()[128:384, 100:400]
    wrong = SHIFT_12 + np.array([[0, 0, 10.0], [0, 0, 0], [0, 0, 0]])   # 10 px off
    m = match_pair(image[:, 12:], image[:, :-12], wrong)
    assert m.inliers > 50 and m.correct == 0


def test_a_featureless_frame_has_no_homography():
    flat = np.full((60, 80), 128, np.uint8)
    assert match_pair(flat, flat, np.eye(3)) == match_pair(flat, flat, np.eye(3))
    assert match_pair(flat, flat, np.eye(3)).inliers == 0


@pytest.mark.slow
def test_deblurred_frames_match_better_than_blurry_ones_on_the_rendered_sweep():
    r = feature_matches(quick=True, levels=(0, 4, 8))
    by = {row[0]: dict(zip(r.columns, row, strict=True)) for row in r.rows}
    blurry, deblurred, sharp = by["blurry"], by["deblurred (Wiener)"], by["sharp (reference)"]
    assert deblurred["inliers min"] > blurry["inliers mean"]          # every pair beats the blurry mean
    assert deblurred["correct inliers mean"] > 2 * blurry["correct inliers mean"]
    assert sharp["inliers mean"] >= deblurred["inliers mean"] * 0.8
    assert {"blurry", "deblurred"} <= set(r.images)
