"""Renderer: true rotation homography, exposure integration, another plant, sensor noise."""

import math

import numpy as np
import pytest
import scipy.signal
from vision_splat import renderer_kernel

import eye_vision as ev
import qcontrol as qc

PLANT = qc.Plant.thesis()
CAMERA = ev.Camera(96, 64, 120.0)


def _scene(rows=160, cols=240, seed=0):
    rng = np.random.default_rng(seed)
    coarse = rng.random((rows // 8, cols // 8)).astype(np.float32)
    return np.kron(coarse, np.ones((8, 8), np.float32))


def _dot_scene(row, col, rows=161, cols=241):
    scene = np.zeros((rows, cols), np.float32)
    scene[row, col] = 1.0
    return scene


def _centroid(image):
    r, c = np.indices(image.shape)
    return float((image * r).sum() / image.sum()), float((image * c).sum() / image.sum())


def test_view_at_rest_is_the_scene_centre():
    scene = _scene()
    frame = ev.render_view(scene, CAMERA)
    r0, c0 = (scene.shape[0] - CAMERA.height) // 2, (scene.shape[1] - CAMERA.width) // 2
    np.testing.assert_array_equal(frame, scene[r0:r0 + CAMERA.height, c0:c0 + CAMERA.width])
    colour = np.dstack([scene, 1 - scene, scene / 2]).astype(np.uint8)
    assert ev.render_view(colour, CAMERA, 1.0).shape == (64, 96, 3)
    assert ev.render_view(colour, CAMERA, 1.0).dtype == np.uint8


@pytest.mark.parametrize("pan, tilt", [(3.0, 0.0), (0.0, -2.0), (4.0, 5.0)])
def test_view_follows_the_rotation_homography(pan, tilt):
    # a scene point at angle 0 seen at direction d; after rotating the camera by R it sits at C R^T d
    row, col = 80 + 20, 120 - 30
    scene = _dot_scene(row, col)
    frame = ev.render_view(scene, CAMERA, pan, tilt)
    d = np.linalg.inv(CAMERA.intrinsic_matrix) @ [col - 120 + CAMERA.principal_point[0],
                                                  row - 80 + CAMERA.principal_point[1], 1.0]
    p = CAMERA.intrinsic_matrix @ ev.Camera.rotation(pan, tilt).T @ d
    r, c = _centroid(frame)
    # bilinear resampling of a dot under a (locally non-unit) perspective Jacobian: ~0.01 px
    assert (r, c) == pytest.approx((p[1] / p[2], p[0] / p[2]), abs=0.03)
    if pan > 0 and tilt == 0:   # positive pan: content to lower columns, by about f tan(pan)
        assert c == pytest.approx(CAMERA.principal_point[0] - 30 - CAMERA.focal_length_px
                                  * math.tan(math.radians(pan)), abs=1.0)


def test_still_exposure_equals_the_sharp_view():
    scene, tl = _scene(), qc.saccade(PLANT, 0, 4)
    settled = float(qc.simulate(PLANT, tl, 0.6))
    blurry = ev.render_blurred(scene, CAMERA, PLANT, tl, (0.6, 0.633))
    np.testing.assert_allclose(blurry, ev.render_view(scene, CAMERA, settled), atol=2e-3)


def test_blurred_frame_is_the_sharp_frame_convolved_with_the_exact_path():
    scene, tl, window = _scene(240, 400), qc.Timeline.step(0, 3), (0.004, 0.037)
    camera = ev.Camera(160, 64, 694.0)     # the thesis camera's focal length: narrow field
    blurry = ev.render_blurred(scene, camera, PLANT, tl, window, samples=400).astype(float)
    _, pan, _ = ev.sub_exposure_angles(PLANT, tl, window, samples=400)
    start = float(qc.simulate(PLANT, tl, window[0]))
    sharp = ev.render_view(scene, camera, start).astype(float)
    kernel = renderer_kernel(pan, start, camera.focal_length_px)      # eq 20 at the centre
    q = kernel.shape[0] // 2
    model = scipy.signal.fftconvolve(sharp, kernel[q:q + 1], mode="same")
    inner = (slice(8, -8), slice(q + 4, -q - 4))
    # within 2 %: off-centre pixels move slightly more than f tan θ (eq 20), and every
    # view is bilinearly resampled, the model only once
    assert np.abs(model - blurry)[inner].mean() < 0.02 * np.abs(sharp - blurry)[inner].mean()
    assert np.abs(sharp - blurry)[inner].mean() > 0.05


def test_another_plant_and_noise():
    scene, tl, window = (_scene() * 255).astype(np.uint8), qc.Timeline.step(0, 4), (0.004, 0.037)
    stiff = PLANT.replace(natural_frequency_hz=PLANT.natural_frequency_hz * 1.1)
    a = ev.render_blurred(scene, CAMERA, PLANT, tl, window)
    b = ev.render_blurred(scene, CAMERA, stiff, tl, window)
    assert a.dtype == np.uint8 and np.abs(a.astype(int) - b).mean() > 1
    noise = ev.SensorNoise(full_well=1000.0, read_noise=2.0)
    n1 = ev.render_blurred(scene, CAMERA, PLANT, tl, window, noise=noise, seed=7)
    n2 = ev.render_blurred(scene, CAMERA, PLANT, tl, window, noise=noise, seed=7)
    n3 = ev.render_blurred(scene, CAMERA, PLANT, tl, window, noise=noise, seed=8)
    np.testing.assert_array_equal(n1, n2)
    assert np.any(n1 != n3)
    mid = (a > 100) & (a < 150)
    expected = math.sqrt(125 / 255 * 1000 + 4) / 1000 * 255          # shot + read, in DN
    assert np.std((n1.astype(float) - a)[mid]) == pytest.approx(expected, rel=0.15)
    floating = ev.render_blurred(scene.astype(np.float32) / 255, CAMERA, PLANT, tl, window,
                                 noise=ev.SensorNoise(quantize=True), seed=1)
    levels = floating * 255
    np.testing.assert_allclose(levels, np.round(levels), atol=1e-3)   # 8-bit quantisation


def test_render_never_silently_caps_the_default_sample_count():
    """An 845 px blur needs ~12 700 views for 0.1 px steps: the default refuses (it used to
    average 4096 views, 0.2 px apart, without a word); an explicit count is the caller's choice."""
    camera, tl, window = ev.Camera(64, 48, 3000.0), qc.Timeline.step(0, 16), (0.0, 0.03)
    with pytest.raises(ValueError, match=r"samples=None: the 84\d(\.\d+)? px blur needs 1\d{4} views"):
        ev.render_blurred(_scene(), camera, PLANT, tl, window)
    assert ev.render_blurred(_scene(), camera, PLANT, tl, window, samples=64).shape == (48, 64)


@pytest.mark.parametrize("kwargs, error, match", [
    ({"scene": np.zeros((4, 4, 2))}, ValueError, "scene shape"),
    ({"scene": np.zeros((4, 4), bool)}, TypeError, "scene dtype"),
    ({"noise": 3.0}, TypeError, "noise"),
    ({"axis": "roll"}, ValueError, "axis"),
    ({"samples": 0}, ValueError, "samples"),
    ({"interpolation": "nearest"}, ValueError, "interpolation"),
])
def test_render_rejects_bad_input(kwargs, error, match):
    args = {"scene": _scene(), "camera": CAMERA, "plant": PLANT, "timeline": qc.Timeline.step(0, 1),
            "exposure": (0.0, 0.01)} | kwargs
    with pytest.raises(error, match=match):
        ev.render_blurred(**args)


@pytest.mark.parametrize("pan, tilt", [(float("nan"), 0.0), (0.0, float("inf")), (100.0, 0.0),
                                       (180.0, 0.0), (0.0, -85.0)])
def test_view_at_a_non_finite_or_averted_angle_is_refused(pan, tilt):
    """review11: NaN gave a white frame, inf 'math domain error', 100/180 deg a view of the
    plane from behind the camera; now one line naming the angles."""
    cam = ev.Camera.from_field_of_view(160, 120, horizontal_fov_deg=40.0)
    scene = np.zeros((240, 320), np.uint8)
    with pytest.raises(ValueError, match="pan_deg="):
        ev.render_view(scene, cam, pan, tilt)
    assert ev.render_view(scene, cam, 60.0, 0.0).shape == (120, 160)   # 60 + 20 deg still sees it
