"""§5.5 knock experiment: the impulse response against qcontrol's simulation of a narrow pulse,
and the PSF-centroid and eq-31 placement shifts against their small-impulse closed forms."""

from __future__ import annotations

import numpy as np
import pytest

import eye_vision as ev
import qcontrol as qc
from eye_vision.experiments.disturbance import (
    impulse_response_deg,
    knocked_frame,
    mean_disturbance_deg,
    peak_per_impulse,
)

PLANT = qc.Plant.thesis()
CAMERA = ev.Camera(640, 480, 554.3)
SACCADE = qc.saccade(PLANT, 0, 4)
WINDOW, KNOCK = (0.05, 0.083), 0.04


def test_impulse_response_is_the_limit_of_a_narrow_pulse():
    width = 1e-6
    pulse = qc.Timeline(times=[0.01, 0.01 + width], deltas=[1, -1], initial_level=0, min_level=0, max_level=16)
    t = np.linspace(0.012, 0.2, 400)
    expected = qc.simulate(PLANT, pulse, t)
    got = impulse_response_deg(PLANT, t, PLANT.degrees_per_level * width, at_s=0.01 + width / 2)
    np.testing.assert_allclose(got, expected, rtol=1e-5, atol=1e-6 * np.abs(expected).max())
    assert impulse_response_deg(PLANT, 0.009, 1.0, at_s=0.01) == 0.0
    brute = impulse_response_deg(PLANT, np.linspace(0, 0.1, 100001), 1.0, 0.0).max()
    assert peak_per_impulse(PLANT) == pytest.approx(brute, rel=1e-8)


def test_mean_over_the_exposure_is_the_step_response_difference():
    t = np.linspace(*WINDOW, 200001)
    numeric = np.trapezoid(impulse_response_deg(PLANT, t, 1e-3, KNOCK), t) / (WINDOW[1] - WINDOW[0])
    assert mean_disturbance_deg(PLANT, WINDOW, 1e-3, KNOCK) == pytest.approx(numeric, rel=1e-8)


@pytest.mark.parametrize("impulse", [1e-3, 3e-3])
def test_small_knocks_move_the_psf_and_placement_as_the_closed_form_says(impulse):
    k = knocked_frame(PLANT, SACCADE, WINDOW, CAMERA, impulse_deg_s=impulse, at_s=KNOCK)
    assert abs(k.centroid_predicted_px) > 0.2 and abs(k.placement_predicted_px) > 0.2
    assert k.centroid_shift_px == pytest.approx(k.centroid_predicted_px, rel=0.02, abs=0.01)
    assert k.placement_error_px == pytest.approx(k.placement_predicted_px, rel=0.02, abs=0.005)


def test_no_knock_no_shift_and_the_shift_is_linear():
    zero = knocked_frame(PLANT, SACCADE, WINDOW, CAMERA, impulse_deg_s=0.0, at_s=KNOCK)
    assert abs(zero.centroid_shift_px) < 1e-12 and abs(zero.placement_error_px) < 1e-12
    one = knocked_frame(PLANT, SACCADE, WINDOW, CAMERA, impulse_deg_s=1e-3, at_s=KNOCK)
    two = knocked_frame(PLANT, SACCADE, WINDOW, CAMERA, impulse_deg_s=2e-3, at_s=KNOCK)
    assert two.centroid_shift_px == pytest.approx(2 * one.centroid_shift_px, rel=0.02)
    late = knocked_frame(PLANT, SACCADE, WINDOW, CAMERA, impulse_deg_s=1e-3, at_s=WINDOW[1] + 0.01)
    assert abs(late.centroid_shift_px) < 1e-12     # a knock after the exposure does not touch it


def test_renders_register_to_zero_without_a_knock():
    scene = (np.random.default_rng(0).random((200, 300)) * 255).astype(np.float32)
    cam = ev.Camera(96, 72, 90.0)
    k = knocked_frame(PLANT, SACCADE, WINDOW, cam, impulse_deg_s=0.0, at_s=KNOCK, scene=scene,
                      render_samples=16)
    assert k.correlation_shift_px == 0.0
    hit = knocked_frame(PLANT, SACCADE, WINDOW, cam, impulse_deg_s=2e-3, at_s=KNOCK, scene=scene,
                        render_samples=16)
    assert abs(hit.correlation_shift_px) > 0.05
