"""eye_vision camera geometry and predicted exposure motion."""

from __future__ import annotations

import math

import numpy as np
import pytest

import eye_vision as ev
import qcontrol as qc
from eye_vision.cli import main


def project(camera: ev.Camera, direction_cam: np.ndarray) -> np.ndarray:
    """Independent pinhole projection of a camera-frame direction to (col, row)."""
    x, y, z = direction_cam
    col0, row0 = camera.principal_point
    return np.array([col0 + camera.focal_length_px * x / z, row0 + camera.focal_length_px * y / z])


@pytest.mark.parametrize(("pan", "tilt"), [(0.0, 0.0), (3.0, 0.0), (-7.5, 2.0), (12.0, -4.0)])
def test_homography_maps_frame_pixels_to_reference_pixels(pan, tilt):
    camera = ev.Camera(640, 480, 520.0)
    rotation = camera.rotation(pan, tilt)
    rng = np.random.default_rng(1)
    for _ in range(20):
        world = rng.normal(size=3) * [0.3, 0.3, 0.1] + [0, 0, 1]
        in_frame = project(camera, rotation.T @ world)      # seen by the rotated camera
        in_reference = project(camera, world)                # seen at angle 0
        mapped = camera.homography(pan, tilt) @ [*in_frame, 1.0]
        np.testing.assert_allclose(mapped[:2] / mapped[2], in_reference, atol=1e-9)


def test_geometry_convention():
    camera = ev.Camera.from_field_of_view(640, 480, horizontal_fov_deg=60.0)
    assert camera.focal_length_px == pytest.approx(320 / math.tan(math.radians(30)))
    rows, cols = camera.content_shift_px(pan_deg=2.0)
    assert cols < 0 and rows == 0  # positive pan: content toward decreasing columns
    rows, cols = camera.content_shift_px(tilt_deg=2.0)
    assert rows < 0 and cols == 0  # positive tilt turns toward increasing rows
    assert camera.pixels_per_degree() == pytest.approx(
        camera.focal_length_px * math.tan(math.radians(1)))


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"width": 0, "height": 480, "focal_length_px": 500.0}, "width"),
    ({"width": 640, "height": 480, "focal_length_px": -1.0}, "focal_length_px"),
    ({"width": 640, "height": 480, "focal_length_px": 500.0, "principal_point": (float("nan"), 1)},
     "principal_point"),
])
def test_camera_validation(kwargs, match):
    with pytest.raises(ValueError, match=match):
        ev.Camera(**kwargs)


def test_exposure_path_follows_simulated_angle():
    plant = qc.Plant.thesis()
    tl = qc.Timeline.step(0, 4)
    camera = ev.Camera(640, 480, 554.0)
    path = ev.exposure_path(plant, tl, (0.02, 0.05), camera, samples=500)
    rotation = np.radians(qc.simulate(plant, tl, path.times) - float(qc.simulate(plant, tl, 0.02)))
    expected = -camera.focal_length_px * np.tan(rotation)    # eq 20, rotation since the start
    np.testing.assert_allclose(path.shift_cols, expected, atol=1e-9)
    assert path.extent_px[0] == 0.0
    assert path.extent_px[1] == pytest.approx(np.ptp(expected), rel=1e-12)
    with pytest.raises(ValueError, match="axis"):
        ev.exposure_path(plant, tl, (0.0, 0.01), camera, axis="roll")


def test_cli(tmp_path, capsys):
    path = tmp_path / "t.json"
    path.write_text(qc.Timeline.step(0, 4, exposures=[(0.0, 0.01)]).to_json())
    assert main(["motion", str(path)]) == 0
    assert "blur extent" in capsys.readouterr().out
    assert main(["camera", "--hfov", "60"]) == 0
    assert "px/deg" in capsys.readouterr().out
    bare = tmp_path / "b.json"
    bare.write_text(qc.Timeline.step(0, 4).to_json())
    assert main(["motion", str(bare)]) == 2
    assert "give --exposure" in capsys.readouterr().err
