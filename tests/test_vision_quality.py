"""eye_vision.quality: the thesis difference metric (eqs 14-15), PSNR/SSIM, peak gradients."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest
from scipy.ndimage import uniform_filter1d
from skimage import data

from eye_vision import quality as q


def _shifted(image: np.ndarray, rows: int, cols: int) -> np.ndarray:
    """Image whose pixel (i, j) is image[i + rows, j + cols] (edges filled with zeros)."""
    out = np.zeros_like(image)
    h, w = image.shape[:2]
    src = image[max(rows, 0):h + min(rows, 0), max(cols, 0):w + min(cols, 0)]
    out[max(-rows, 0):max(-rows, 0) + src.shape[0], max(-cols, 0):max(-cols, 0) + src.shape[1]] = src
    return out


def test_identical_images_score_perfectly():
    img = data.astronaut()
    rep = q.evaluate(img, img)
    assert rep.difference.value == 0.0 and rep.difference.shift == (0, 0)
    assert rep.ssim == 1.0 and math.isinf(rep.psnr_db) and math.isinf(q.psnr(img, img))
    assert rep.mean_peak_gradient == rep.reference_mean_peak_gradient > 0


@pytest.mark.parametrize("shift", [(0, 0), (3, -5), (-12, 9), (20, 0), (-7, -25)])
def test_known_shift_is_recovered_by_pattern_matching(shift):
    clean = data.camera()                     # 512 x 512, trim border 51 px
    moved = _shifted(clean, *shift)           # moved[i, j] = clean[i + r, j + c]
    res = q.difference_value(moved, clean)
    assert res.shift == shift
    assert res.value == 0.0                   # the trimmed window lies inside the valid overlap
    assert q.difference_value(moved, clean, align=False).value > 5 if shift != (0, 0) else True


def test_shift_is_recovered_through_blur_and_noise():
    clean = data.camera().astype(np.float64)
    rng = np.random.default_rng(3)
    moved = uniform_filter1d(_shifted(clean, 4, -6), size=5, axis=1) + rng.normal(0, 4, clean.shape)
    res = q.difference_value(moved, clean)
    assert res.shift == (4, -6)
    assert res.value < q.difference_value(moved, clean, align=False).value


def test_difference_value_is_mean_absolute_grey_difference_over_trimmed_region():
    rng = np.random.default_rng(0)
    ref = rng.uniform(0, 255, (100, 80))
    img = ref + 3.0
    img[:10] += 100.0                         # inside the 10 % border: trimmed away
    res = q.difference_value(img, ref, align=False)
    assert res.region == (80, 64)
    assert res.value == pytest.approx(3.0, abs=1e-12)
    assert q.difference_value(img, ref, align=False, trim=0.0).value == pytest.approx(13.0, abs=1e-12)


def test_grey_matches_opencv_bt601():
    img = data.astronaut()
    # OpenCV rounds in fixed point, hence 0.51 rather than 0.5
    assert np.max(np.abs(q.grey(img) - cv2.cvtColor(img, cv2.COLOR_RGB2GRAY))) <= 0.51


def test_normalized_differences_divide_by_the_reference_method():
    out = q.normalized_differences({"sparse": 2.0, "wiener": 4.0, "blurry": 9.0}, "sparse")
    assert out == {"sparse": 1.0, "wiener": 2.0, "blurry": 4.5}
    with pytest.raises(ValueError, match="reference_method='rl' must be one of"):
        q.normalized_differences({"sparse": 2.0}, "rl")
    with pytest.raises(ValueError, match="must be > 0"):
        q.normalized_differences({"sparse": 0.0}, "sparse")


def test_psnr_matches_analytic_value_for_known_noise():
    rng = np.random.default_rng(1)
    ref = rng.uniform(0.2, 0.8, (64, 64))
    signs = np.where(rng.random(ref.shape) < 0.5, -1.0, 1.0)
    for a in (0.01, 0.05, 0.1):               # MSE exactly a^2 on a range of 1
        assert q.psnr(ref + a * signs, ref) == pytest.approx(-20 * math.log10(a), abs=1e-9)
    sigma = 0.02                              # Gaussian noise: PSNR -> 20 log10(1 / sigma)
    noisy = ref + rng.normal(0, sigma, ref.shape)
    assert q.psnr(noisy, ref) == pytest.approx(-20 * math.log10(sigma), abs=0.1)
    ref8 = np.full((32, 32), 100, np.uint8)   # uint8: data range 255
    assert q.psnr(ref8 + np.uint8(5), ref8) == pytest.approx(20 * math.log10(255 / 5), abs=1e-9)
    assert q.psnr(ref + 0.1, ref, data_range=2.0) == pytest.approx(20 * math.log10(2 / 0.1), abs=1e-9)


def test_psnr_trim_excludes_the_border():
    ref = np.zeros((100, 100))
    img = ref.copy()
    img[:10] = 1.0
    img[20:80, 20:80] += 0.01
    assert q.psnr(img, ref, trim=0.1) == pytest.approx(20 * math.log10(1 / 0.01) + 10 * math.log10(
        80 * 80 / (60 * 60)), abs=1e-9)


def test_ssim_colour_is_mean_of_channels_and_falls_with_blur():
    img = data.astronaut()
    blurred = cv2.blur(img, (9, 1))
    per_channel = [q.ssim(blurred[..., c], img[..., c]) for c in range(3)]
    assert q.ssim(blurred, img) == pytest.approx(np.mean(per_channel), rel=1e-9)
    assert q.ssim(cv2.blur(img, (15, 1)), img) < q.ssim(blurred, img) < 1.0


def test_mean_peak_gradient_of_bars_and_box_blur():
    row = np.repeat(np.tile([0.0, 180.0], 10), 16)          # edges of height 180 every 16 px
    bars = np.tile(row, (20, 1))
    assert q.mean_peak_gradient(bars) == pytest.approx(180.0)
    for width in (2, 4, 8):                                  # a box blur of w px: a ramp of 180/w
        blurred = uniform_filter1d(bars, size=width, axis=1, mode="nearest")
        assert q.mean_peak_gradient(blurred) == pytest.approx(180.0 / width, rel=1e-9)
    rng = np.random.default_rng(2)                           # small noise ripples are not peaks
    noisy = bars + rng.normal(0, 1.0, bars.shape)
    assert q.mean_peak_gradient(noisy) == pytest.approx(180.0, abs=3.0)
    assert q.mean_peak_gradient(np.zeros((4, 4))) == 0.0


def test_gradient_profile_is_the_middle_row_by_default():
    img = np.zeros((5, 6))
    img[2, 3:] = 7.0
    assert q.gradient_profile(img).tolist() == [0.0, 0.0, 7.0, 0.0, 0.0]
    assert q.gradient_profile(img, row=0).tolist() == [0.0] * 5
    with pytest.raises(ValueError, match="row=9 must index"):
        q.gradient_profile(img, row=9)


def test_quality_report_lines_name_every_metric():
    ref = data.camera()
    text = "\n".join(q.evaluate(cv2.blur(ref, (7, 1)), ref).lines())
    for word in ("psnr", "ssim", "difference value", "mean peak gradient"):
        assert word in text


@pytest.mark.parametrize(("call", "match"), [
    (lambda: q.psnr(np.zeros((4, 4)), np.zeros((4, 5))), r"image shape \(4, 4\) must equal reference shape"),
    (lambda: q.ssim(np.full((8, 8), np.nan), np.zeros((8, 8))), "image must be finite"),
    (lambda: q.difference_value(np.zeros((8, 8)), np.zeros((8, 8)), trim=0.5), "trim=0.5 must be a fraction"),
    (lambda: q.psnr(np.zeros((8, 8)), np.zeros((8, 8)), data_range=0), "data_range=0 must be a positive"),
    (lambda: q.mean_peak_gradient(np.zeros((8, 8)), prominence=0), "prominence=0 must be in"),
    (lambda: q.grey(np.zeros((4, 4, 2))), r"image must be \(rows, cols\) or \(rows, cols, 3\)"),
    (lambda: q.grey(np.zeros((0, 4))), "image must not be empty"),
])
def test_bad_inputs_name_the_argument(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_non_numeric_image_is_a_type_error():
    with pytest.raises(TypeError, match="image must have an integer or float dtype"):
        q.grey(np.array([["a"]]))


def test_flat_or_periodic_images_keep_zero_shift_on_ties():
    flat = q.difference_value(np.full((40, 40), 9.0), np.full((40, 40), 5.0))
    assert flat.shift == (0, 0) and flat.value == 4.0
    stripes = np.tile(np.repeat([0.0, 255.0], 2), (40, 10))      # period 4: shifts of 4 tie with 0
    assert q.difference_value(stripes, stripes).shift == (0, 0)
