"""Refinement under model error at 20-30 % overlap, its acceptance test (chance level +
NCC consistency), and sub-pixel measurement over the whole search range."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import scipy.ndimage as ndi

import eye_vision as ev
from eye_vision.experiments.panorama_sweep import make_sweep
from eye_vision.panorama import Canvas, Placement, placements_from_model, warp_tile
from eye_vision.panorama.alignment import measured_misalignment_px, placement_error_px
from eye_vision.panorama.refinement import _grey, register_frame
from eye_vision.panorama.registration import band_limited_shift, chance_level
from eye_vision.render import SensorNoise


def _detuned(plant, error):
    return plant.replace(natural_frequency_hz=plant.natural_frequency_hz * (1 + error),
                         large_stroke_frequency_hz=plant.large_stroke_frequency_hz * (1 + error))


@pytest.fixture(scope="module")
def scene() -> np.ndarray:
    texture = ndi.gaussian_filter(np.random.default_rng(4).random((500, 1600)), 2.0)
    return (255 * (texture - texture.min()) / np.ptp(texture)).astype(np.uint8)


@pytest.fixture(scope="module")
def ringing_scan(scene):
    """Step moves of 3 levels on a 3.4 deg telephoto (94 px/deg): frames taken while the
    mount rings, 0.5 ms exposures (a few px of blur), sensor noise; neighbours overlap by
    20-60 %."""
    cam = ev.Camera.from_field_of_view(320, 240, horizontal_fov_deg=3.4)
    sweep = make_sweep(levels=(0, 3, 6, 9, 12), camera=cam, exposure_s=0.0005, move_time_s=0.025)
    plant, tl = sweep.plant, sweep.timeline
    frames = [ev.render_blurred(scene, cam, plant, tl, w, noise=SensorNoise(), seed=i)
              for i, w in enumerate(tl.exposures)]
    truth = placements_from_model(plant, tl, tl.exposures, cam, anchor="centroid")
    return cam, plant, tl, frames, truth


@pytest.mark.slow
@pytest.mark.parametrize("error", [0.05, -0.05])
def test_refinement_fixes_a_five_percent_frequency_error_at_twenty_to_thirty_percent_overlap(ringing_scan,
                                                                                             error):
    cam, plant, tl, frames, truth = ringing_scan
    wrong = _detuned(plant, error)
    plain = ev.stitch(frames, plant=wrong, timeline=tl, camera=cam)
    refined = ev.stitch(frames, plant=wrong, timeline=tl, camera=cam, refine=True, canvas=plain.canvas,
                        frequency_uncertainty=0.06)
    before = placement_error_px(plain.placements, truth, cam, plain.canvas)
    after = placement_error_px(refined.placements, truth, cam, plain.canvas)
    overlaps = [s.overlap for s in refined.refinement[1:]]
    assert 0.2 <= min(overlaps) <= 0.3                        # the first move: 23 % (+5 %), 30 % (-5 %)
    assert before.max() > 8.0                                 # the uncorrected misalignment, px
    assert after.max() < 0.5 and all(s.accepted for s in refined.refinement[1:])
    assert all(s.ncc[1] > s.ncc[0] for s in refined.refinement[1:])


def test_refinement_falls_back_on_a_pure_noise_overlap():
    """Texture everywhere but nothing in common (independent noise): the texture test
    passes, the correlation peak must not beat chance, so the prediction stays."""
    cam = ev.Camera(160, 120, 150.0)
    rng = np.random.default_rng(3)
    frames = [ndi.gaussian_filter(rng.random((120, 160)), 1.0).astype(np.float32) for _ in range(2)]
    canvas = Canvas.covering([Placement(0.0), Placement(30.0)], cam)
    first = warp_tile(_grey(frames[0]), Placement(0.0), cam, canvas, canvas.warper())
    guess = Placement(30.5)
    placed, _, step = register_frame(_grey(frames[1]), guess, first, cam, canvas, canvas.warper(),
                                     band_deg=1.0, columns=[0], value_range=1.0, index=1)
    assert step.overlap > 0.3 and not step.accepted and "weak correlation peak" in step.reason
    assert placed == guess


def test_refinement_falls_back_on_a_textureless_overlap_of_a_rendered_scan(ringing_scan):
    cam, plant, tl, frames, truth = ringing_scan
    flat = [np.full_like(f, 120) for f in frames[:3]]
    wrong = _detuned(plant, 0.05)
    plain = ev.stitch(flat, plant=wrong, timeline=tl.replace(exposures=tl.exposures[:3]), camera=cam)
    refined = ev.stitch(flat, plant=wrong, timeline=tl.replace(exposures=tl.exposures[:3]), camera=cam,
                        refine=True, canvas=plain.canvas)
    assert [s.reason for s in refined.refinement[1:]] == ["textureless overlap"] * 2
    assert refined.placements == plain.placements


def test_chance_level_bounds_the_peak_of_pure_noise():
    rng = np.random.default_rng(0)
    peaks = []
    for _ in range(40):
        a, b = rng.random((64, 64)), rng.random((64, 64))
        result = band_limited_shift(a, b, max_shift=(10, 10))
        peaks.append(result.significance)
    assert max(peaks) < chance_level(result.candidates)      # no false accept in 40 trials
    # the noise model holds: the largest of n ~normal samples is about sqrt(2 ln n)
    assert 0.7 < np.median(peaks) / np.sqrt(2 * np.log(result.candidates)) < 1.3


@pytest.mark.parametrize("shift", [0.3, 2.7, 9.5])
def test_band_limited_shift_is_sub_pixel_over_the_whole_band(shift):
    ref = ndi.gaussian_filter(np.random.default_rng(1).random((120, 200)), 2)
    mov = ndi.shift(ref, (0.4, shift), order=3, mode="reflect")
    result = band_limited_shift(ref, mov, max_shift=(10, 10))
    assert result.shift == pytest.approx((0.4, shift), abs=0.06) and not result.at_edge


@pytest.fixture(scope="module")
def shifted_pair():
    cam = ev.Camera(160, 120, 150.0)
    scene = ndi.gaussian_filter(np.random.default_rng(0).random((300, 500)), 1.5).astype(np.float32)
    angles = [0.0, 12.0]
    frames = [ev.render_view(scene, cam, a) for a in angles]
    ref = ev.stitch(frames, angles=angles, camera=cam, projection="cylindrical")   # pan: a pure shift
    return cam, frames, ref


@pytest.mark.parametrize("shift_px", [0.3, 2.7, 9.5, 15.0])
def test_measured_misalignment_is_sub_pixel_over_its_range(shifted_pair, shift_px):
    cam, frames, ref = shifted_pair
    moved = ref.placements[1].moved(shift_px / cam.pixels_per_degree())
    args = (frames, [ref.placements[0], moved], cam, ref.canvas, ref.image, ref.covered)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        wide = measured_misalignment_px(*args, max_shift_px=20.0)
    assert abs(wide[1, 1]) == pytest.approx(shift_px, abs=0.1) and abs(wide[0]).max() < 0.05
    if shift_px > 10:
        with pytest.warns(RuntimeWarning, match=r"frame\(s\) \[1\] shifted by 10 px or more"):
            narrow = measured_misalignment_px(*args)
        assert np.isnan(narrow[1]).all() and abs(narrow[0]).max() < 0.05
    else:
        np.testing.assert_allclose(measured_misalignment_px(*args), wide, atol=0.06)
