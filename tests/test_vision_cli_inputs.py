"""eye-vision: image files of other pixel types, output file modes, bounded kernels, refused
inputs of the library (complex kernels, NaN scenes) — each through ``main([...])`` or the call."""

from __future__ import annotations

import os

import cv2
import numpy as np
import pytest

import eye_vision as ev
import qcontrol as qc
from eye_vision import ocr
from eye_vision.cli import main
from eye_vision.image_files import read_image, write_image

CAMERA = ["--width", "64", "--height", "48", "--hfov", "60"]
WINDOW = ["--exposure", "0.0", "0.01"]


@pytest.fixture
def src(tmp_path):
    rng = np.random.default_rng(0)
    (tmp_path / "step.json").write_text(qc.Timeline.step(0, 2).to_json(), encoding="utf-8")
    write_image(tmp_path / "u8.png", (rng.random((48, 64)) * 255).astype(np.uint8))
    cv2.imwrite(str(tmp_path / "i16.tif"), (rng.random((48, 64)) * 1000).astype(np.int16))
    cv2.imwrite(str(tmp_path / "f32.tif"), rng.random((48, 64)).astype(np.float32))
    np.save(tmp_path / "k.npy", np.ones((1, 5)) / 5)
    np.save(tmp_path / "complex.npy", np.ones((1, 5)) * (1 + 1j))
    return tmp_path


def _one_line_error(capsys, *names):
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("eye-vision: error: "), err
    for name in names:
        assert name in err[0], (name, err[0])
    return err[0]


@pytest.mark.parametrize("image", ["i16.tif", "f32.tif"])
@pytest.mark.parametrize("command", ["deblur", "render", "evaluate"])
def test_unsupported_pixel_types_are_one_line_naming_the_file(src, capsys, command, image):
    path = str(src / image)
    out = src / "out.png"
    argv = {"deblur": ["deblur", path, "--psf", str(src / "k.npy"), "-o", str(out)],
            "render": ["render", path, str(src / "step.json"), *WINDOW, "-o", str(out), *CAMERA],
            "evaluate": ["evaluate", path, str(src / "u8.png")]}[command]
    assert main(argv) == 2
    line = _one_line_error(capsys, path, "pixel type")
    assert "uint8 or uint16" in line
    assert not out.exists()


def test_the_pixel_type_is_checked_before_any_work(src, capsys, monkeypatch):
    import eye_vision.render as render

    def never(*args, **kwargs):
        raise AssertionError("rendered before the scene was checked")
    monkeypatch.setattr(render, "render_blurred", never)
    argv = ["render", str(src / "i16.tif"), str(src / "step.json"), *WINDOW, "-o", str(src / "o.png"), *CAMERA]
    assert main(argv) == 2
    _one_line_error(capsys, "i16.tif")


def test_uint16_frames_deblur_render_and_evaluate(src, capsys):
    frame = (np.random.default_rng(1).random((48, 64)) * 65535).astype(np.uint16)
    write_image(src / "u16.png", frame)
    assert main(["deblur", str(src / "u16.png"), "--psf", str(src / "k.npy"), "-o", str(src / "d.png")]) == 0
    out = read_image(src / "d.png")
    assert out.dtype == np.uint16 and out.shape == frame.shape
    assert main(["render", str(src / "u16.png"), str(src / "step.json"), *WINDOW, "-o", str(src / "r.png"),
                 *CAMERA]) == 0
    assert read_image(src / "r.png").dtype == np.uint16
    assert main(["evaluate", str(src / "d.png"), str(src / "u16.png")]) == 0
    assert "psnr" in capsys.readouterr().out


@pytest.mark.skipif(ocr.unavailable_reason() is not None, reason=str(ocr.unavailable_reason()))
def test_evaluate_reads_a_uint16_page_with_tesseract(tmp_path, capsys):
    page = np.full((80, 400), 255, np.uint8)
    cv2.putText(page, "HELLO 42", (20, 55), cv2.FONT_HERSHEY_SIMPLEX, 1.5, 0, 3)
    write_image(tmp_path / "page.png", page.astype(np.uint16) * 257)
    assert main(["evaluate", str(tmp_path / "page.png"), str(tmp_path / "page.png"), "--text", "HELLO 42"]) == 0
    out = capsys.readouterr().out
    assert "ocr (image): 7/7 characters (100%)" in out


@pytest.mark.parametrize("mask", [0o022, 0o077, 0o002])
def test_every_file_the_commands_write_gets_the_umask_mode(src, mask):
    expected = 0o666 & ~mask
    old = os.umask(mask)
    try:
        k, d = str(src / "k.npy"), str(src / "d.png")
        runs = [["psf", str(src / "step.json"), *WINDOW, "-o", str(src / "p.npy"), *CAMERA],
                ["psf", str(src / "step.json"), *WINDOW, "-o", str(src / "p.png"), *CAMERA],
                ["render", str(src / "u8.png"), str(src / "step.json"), *WINDOW, "-o", str(src / "r.png"),
                 "--sharp", str(src / "s.tif"), *CAMERA],
                ["deblur", str(src / "u8.png"), "--psf", k, "-o", d]]
        for argv in runs:
            assert main(argv) == 0, argv
    finally:
        os.umask(old)
    for name in ("p.npy", "p.png", "r.png", "s.tif", "d.png"):
        assert oct(os.stat(src / name).st_mode & 0o777) == oct(expected), name


def test_experiment_tables_get_the_umask_mode_and_replaced_files_keep_theirs(tmp_path):
    from eye_vision.experiments import ExperimentResult, write_result

    result = ExperimentResult("demo", "Demo", "none", ("a",), ((1,),), {"dot": np.zeros((2, 2), np.uint8)})
    old = os.umask(0o027)
    try:
        paths = write_result(result, tmp_path)
    finally:
        os.umask(old)
    assert {oct(p.stat().st_mode & 0o777) for p in paths} == {oct(0o640)}
    os.chmod(tmp_path / "demo.md", 0o604)
    write_result(result, tmp_path)
    assert oct((tmp_path / "demo.md").stat().st_mode & 0o777) == oct(0o604)


@pytest.mark.parametrize("extra, match", [(["--focal-length-px", "1.5e5"], "kernel would be 2299x2299 px"),
                                          (["--focal-length-px", "1e9"], "samples"),
                                          (["--exposure", "0", "1e9"], "samples")])
def test_absurd_kernels_are_refused_with_their_size_and_the_limit(src, capsys, extra, match):
    argv = ["psf", str(src / "step.json"), "-o", str(src / "p.npy"), "--width", "64", "--height", "48"]
    argv += extra if "--exposure" in extra else [*WINDOW, *extra]
    assert main(argv) == 2
    line = _one_line_error(capsys, match, "limit")
    assert not (src / "p.npy").exists(), line


def test_complex_kernels_are_refused(src, capsys):
    argv = ["deblur", str(src / "u8.png"), "--psf", str(src / "complex.npy"), "-o", str(src / "d.png")]
    assert main(argv) == 2
    _one_line_error(capsys, "complex.npy", "complex128 must be real")
    with pytest.raises(TypeError, match="psf dtype complex128 must be real"):
        ev.deblur(np.zeros((16, 16)), np.ones((3, 3)) * (1 + 1j))


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_the_renderer_refuses_a_non_finite_scene(bad):
    scene = np.zeros((60, 80), np.float32)
    scene[3, 4] = bad
    camera, plant = ev.Camera(64, 48, 100.0), qc.Plant.thesis()
    with pytest.raises(ValueError, match="scene contains NaN or infinite values"):
        ev.render_blurred(scene, camera, plant, qc.Timeline.step(0, 2), (0.0, 0.01))
    with pytest.raises(ValueError, match="scene contains NaN"):
        ev.render_view(scene, camera)
