"""The eye-vision command: every subcommand against the library, and every bad input -> exit 2,
one line on stderr, nothing written."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import eye_vision as ev
import qcontrol as qc
from eye_vision import ocr, quality
from eye_vision.cli import main
from eye_vision.experiments.scenes import natural_scene, printed_page
from eye_vision.image_files import read_image, write_image

CAMERA = ["--width", "160", "--height", "120", "--hfov", "60"]
WINDOW = ["--exposure", "0.0", "0.02"]


@pytest.fixture
def files(tmp_path):
    src, out = tmp_path / "in", tmp_path / "out"
    src.mkdir()
    out.mkdir()
    write_image(src / "scene.png", natural_scene("camera", size=(200, 260)))
    (src / "step.json").write_text(qc.Timeline.step(0, 2).to_json(), encoding="utf-8")
    one = qc.Timeline(times=np.array([0.0]), deltas=np.array([2]), exposures=(qc.Exposure(0.0, 0.02),))
    two = qc.Timeline(times=np.array([0.0]), deltas=np.array([2]),
                      exposures=(qc.Exposure(0.0, 0.02), qc.Exposure(0.05, 0.07)))
    (src / "one.json").write_text(one.to_json(), encoding="utf-8")
    (src / "two.json").write_text(two.to_json(), encoding="utf-8")
    (src / "fake.png").write_text("not an image", encoding="utf-8")
    (src / "binary.json").write_bytes(bytes(range(256)))
    np.save(src / "big.npy", np.ones((251, 251)))   # the scene is 200 x 260
    np.save(src / "nan.npy", np.full((3, 3), np.nan))
    np.save(src / "cube.npy", np.ones((3, 3, 3)))
    return src, out


def _camera():
    return ev.Camera.from_field_of_view(160, 120, horizontal_fov_deg=60.0)


def test_psf_writes_the_library_kernel(files, capsys):
    src, out = files
    assert main(["psf", str(src / "step.json"), *WINDOW, "-o", str(out / "k.npy"), *CAMERA]) == 0
    kernel = np.load(out / "k.npy")
    expected = ev.psf_from_timeline(qc.Plant.thesis(), qc.Timeline.step(0, 2), (0.0, 0.02), _camera())
    np.testing.assert_array_equal(kernel, expected)
    assert "centre of gravity" in capsys.readouterr().out
    assert main(["psf", str(src / "step.json"), *WINDOW, "-o", str(out / "k.png"), *CAMERA]) == 0
    assert main(["psf", str(src / "one.json"), "-o", str(out / "k1.npy"), *CAMERA]) == 0   # its only exposure
    np.testing.assert_array_equal(np.load(out / "k1.npy"), expected)
    picture = read_image(out / "k.png")
    assert picture.shape == kernel.shape and picture.max() == 255
    peak = np.unravel_index(np.argmax(kernel), kernel.shape)
    assert np.unravel_index(np.argmax(picture), picture.shape) == peak


def test_render_then_deblur_then_evaluate(files, capsys):
    src, out = files
    scene = read_image(src / "scene.png")
    plant, tl, cam = qc.Plant.thesis(), qc.Timeline.step(0, 2), _camera()
    assert main(["render", str(src / "scene.png"), str(src / "step.json"), *WINDOW, "-o", str(out / "b.png"),
                 "--sharp", str(out / "s.png"), *CAMERA]) == 0
    blurry, sharp = read_image(out / "b.png"), read_image(out / "s.png")
    np.testing.assert_array_equal(blurry, ev.render_blurred(scene, cam, plant, tl, (0.0, 0.02)))
    np.testing.assert_array_equal(sharp, ev.render_view(scene, cam, float(qc.simulate(plant, tl, [0.0])[0])))
    assert "eye-vision: rendering" in capsys.readouterr().err        # progress on stderr

    kernel = ev.psf_from_timeline(plant, tl, (0.0, 0.02), cam)
    np.save(src / "k.npy", kernel)
    assert main(["deblur", str(out / "b.png"), "--psf", str(src / "k.npy"), "-o", str(out / "w.png")]) == 0
    np.testing.assert_array_equal(read_image(out / "w.png"), ev.deblur(blurry, kernel))
    assert main(["deblur", str(out / "b.png"), "--timeline", str(src / "step.json"), *WINDOW,
                 "--method", "richardson_lucy", "--iterations", "5", "-o", str(out / "r.png"), *CAMERA]) == 0
    # the camera is known: deconvolved on its cylinder by default, on the plane with --plane
    np.testing.assert_array_equal(read_image(out / "r.png"),
                                  ev.deblur(blurry, kernel, method="richardson_lucy", iterations=5, camera=cam))
    assert main(["deblur", str(out / "b.png"), "--timeline", str(src / "step.json"), *WINDOW, "--plane",
                 "--method", "richardson_lucy", "--iterations", "5", "-o", str(out / "r2.png"), *CAMERA]) == 0
    np.testing.assert_array_equal(read_image(out / "r2.png"),
                                  ev.deblur(blurry, kernel, method="richardson_lucy", iterations=5))
    assert not np.array_equal(read_image(out / "r.png"), read_image(out / "r2.png"))
    assert main(["deblur", str(out / "b.png"), "--psf", str(src / "k.npy"), "--method", "sparse",
                 "--weight", "500", "-o", str(out / "p.png")]) == 0
    np.testing.assert_array_equal(read_image(out / "p.png"),
                                  ev.deblur(blurry, kernel, method="sparse", weight=500.0))
    capsys.readouterr()

    assert main(["evaluate", str(out / "w.png"), str(out / "s.png")]) == 0
    text = capsys.readouterr().out
    assert f"psnr: {quality.psnr(read_image(out / 'w.png'), sharp):.2f} dB" in text
    for word in ("ssim", "difference value", "mean peak gradient", "ocr: not scored"):
        assert word in text


def test_evaluate_scores_ocr_against_the_given_text(files, capsys):
    src, out = files
    page = printed_page("HELLO 42", "large", size=(120, 320))
    write_image(src / "page.png", page)
    assert main(["evaluate", str(src / "page.png"), str(src / "page.png"), "--text", "HELLO 42"]) == 0
    text = capsys.readouterr().out
    reason = ocr.unavailable_reason()
    if reason is not None:
        assert f"ocr: skipped: {reason}" in text
    else:
        assert "ocr (image): 7/7 characters (100%)" in text and "ocr (reference): 7/7" in text


@pytest.mark.slow
def test_experiment_writes_its_table_and_images(files, capsys):
    _, out = files
    assert main(["experiment", "mismatch", "--quick", "-o", str(out / "exp")]) == 0
    table = (out / "exp" / "mismatch.md").read_text(encoding="utf-8")
    assert "| frame | parameter | error % |" in table
    assert (out / "exp" / "mismatch_step_exact_psf.png").is_file()
    captured = capsys.readouterr()
    assert "experiment mismatch done in" in captured.err and "mismatch.md" in captured.out


def test_evaluate_says_why_ocr_is_skipped(files, capsys, monkeypatch):
    src, _ = files
    reason = "OCR unavailable: pytesseract is not installed; pip install 'qcontrol[vision-ocr]'"
    monkeypatch.setattr(ocr, "unavailable_reason", lambda: reason)
    assert main(["evaluate", str(src / "scene.png"), str(src / "scene.png"), "--text", "x"]) == 0
    assert capsys.readouterr().out.splitlines()[-1] == f"ocr: skipped: {reason}"


def test_ctrl_c_exits_130_and_leaves_no_partial_file(files, capsys, monkeypatch):
    import cv2

    src, out = files

    def interrupted_write(path, image):
        Path(path).write_bytes(b"half")        # a partial file under the temporary name ...
        raise KeyboardInterrupt

    monkeypatch.setattr(cv2, "imwrite", interrupted_write)
    argv = ["render", str(src / "scene.png"), str(src / "step.json"), *WINDOW, "-o", str(out / "b.png"),
            *CAMERA]
    assert main(argv) == 130
    assert capsys.readouterr().err.strip().splitlines()[-1] == "eye-vision: interrupted"
    assert list(out.iterdir()) == []             # ... removed; the target never appeared


def test_existing_subcommands_still_work(files, capsys):
    src, _ = files
    assert main(["camera", *CAMERA]) == 0
    assert main(["motion", str(src / "step.json"), *WINDOW, *CAMERA]) == 0
    assert "blur extent" in capsys.readouterr().out


BAD = {
    "psf: missing timeline": (["psf", "{src}/nope.json", *WINDOW, "-o", "{out}/k.npy"], "nope.json"),
    "psf: binary timeline": (["psf", "{src}/binary.json", *WINDOW, "-o", "{out}/k.npy"], "binary.json"),
    "psf: end before start": (["psf", "{src}/step.json", "--exposure", "0.02", "0.01", "-o", "{out}/k.npy"],
                              "--exposure 0.02 0.01"),
    "psf: NaN exposure": (["psf", "{src}/step.json", "--exposure", "nan", "0.01", "-o", "{out}/k.npy"],
                          "must be finite"),
    "psf: non-numeric exposure": (["psf", "{src}/step.json", "--exposure", "abc", "1", "-o", "{out}/k.npy"],
                                  "--exposure"),
    "psf: no exposure at all": (["psf", "{src}/step.json", "-o", "{out}/k.npy"], "--exposure"),
    "psf: which of two exposures": (["psf", "{src}/two.json", "-o", "{out}/k.npy"], "has 2 exposures"),
    "motion: binary timeline": (["motion", "{src}/binary.json"], "binary.json"),
    "motion: end before start": (["motion", "{src}/step.json", "--exposure", "0.02", "0.01"], "--exposure"),
    "psf: output dir missing": (["psf", "{src}/step.json", *WINDOW, "-o", "{out}/no/k.npy"], "does not exist"),
    "psf: output type": (["psf", "{src}/step.json", *WINDOW, "-o", "{out}/k.txt"], "file type"),
    "psf: output is a directory": (["psf", "{src}/step.json", *WINDOW, "-o", "{out}/d.png"], "is a directory"),
    "render: missing scene": (["render", "{src}/none.png", "{src}/step.json", *WINDOW, "-o", "{out}/b.png"],
                              "none.png"),
    "render: unreadable image": (["render", "{src}/fake.png", "{src}/step.json", *WINDOW, "-o", "{out}/b.png"],
                                 "not a readable image"),
    "render: output dir missing": (["render", "{src}/scene.png", "{src}/step.json", *WINDOW,
                                    "-o", "{out}/x/b.png"], "does not exist"),
    "render: sharp equals output": (["render", "{src}/scene.png", "{src}/step.json", *WINDOW,
                                     "-o", "{out}/b.png", "--sharp", "{out}/b.png"], "must differ"),
    "render: seed without noise": (["render", "{src}/scene.png", "{src}/step.json", *WINDOW,
                                    "-o", "{out}/b.png", "--seed", "3"], "--seed needs --noise"),
    "render: huge frame": (["render", "{src}/scene.png", "{src}/step.json", *WINDOW, "-o", "{out}/b.png",
                            "--width", "100000"], "--width 100000"),
    "deblur: missing frame": (["deblur", "{src}/none.png", "--psf", "{src}/big.npy", "-o", "{out}/o.png"],
                              "none.png"),
    "deblur: psf larger than frame": (["deblur", "{src}/scene.png", "--psf", "{src}/big.npy",
                                       "-o", "{out}/o.png"], "larger than the frame"),
    "deblur: NaN psf": (["deblur", "{src}/scene.png", "--psf", "{src}/nan.npy", "-o", "{out}/o.png"],
                        "finite, non-negative"),
    "deblur: 3-D psf": (["deblur", "{src}/scene.png", "--psf", "{src}/cube.npy", "-o", "{out}/o.png"],
                        "must be 2-D"),
    "deblur: psf and timeline": (["deblur", "{src}/scene.png", "--psf", "{src}/big.npy", "--timeline",
                                  "{src}/step.json", "-o", "{out}/o.png"], "exactly one of"),
    "deblur: neither": (["deblur", "{src}/scene.png", "-o", "{out}/o.png"], "exactly one of"),
    "deblur: plane with psf": (["deblur", "{src}/scene.png", "--psf", "{src}/nan.npy", "--plane", "-o",
                                "{out}/o.png"], "--plane belongs with --timeline"),
    "deblur: bad nsr": (["deblur", "{src}/scene.png", "--psf", "{src}/big.npy", "--nsr", "-1",
                         "-o", "{out}/o.png"], "--nsr"),
    "deblur: iterations for wiener": (["deblur", "{src}/scene.png", "--psf", "{src}/big.npy",
                                       "--iterations", "3", "-o", "{out}/o.png"], "--iterations"),
    "deblur: weight for RL": (["deblur", "{src}/scene.png", "--psf", "{src}/big.npy", "--method",
                               "richardson_lucy", "--weight", "5", "-o", "{out}/o.png"], "--weight"),
    "deblur: bad weight": (["deblur", "{src}/scene.png", "--psf", "{src}/big.npy", "--method", "sparse",
                            "--weight", "-5", "-o", "{out}/o.png"], "--weight -5.0"),
    "deblur: unknown method": (["deblur", "{src}/scene.png", "--psf", "{src}/big.npy", "--method", "magic",
                                "-o", "{out}/o.png"], "--method"),
    "deblur: frame vs camera size": (["deblur", "{src}/scene.png", "--timeline", "{src}/step.json", *WINDOW,
                                      "-o", "{out}/o.png", *CAMERA], "set --width/--height"),
    "evaluate: shapes differ": (["evaluate", "{src}/scene.png", "{src}/page.png"], "must match"),
    "evaluate: missing reference": (["evaluate", "{src}/scene.png", "{src}/none.png"], "none.png"),
    "evaluate: empty text": (["evaluate", "{src}/scene.png", "{src}/scene.png", "--text", " "], "--text"),
    "experiment: unknown": (["experiment", "nope", "-o", "{out}/e"], "experiment 'nope'"),
    "experiment: parent missing": (["experiment", "ocr", "-o", "{out}/a/b"], "does not exist"),
    "no subcommand": ([], "required"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_input_exits_2_with_one_line_and_writes_nothing(case, files, capsys):
    src, out = files
    write_image(src / "page.png", np.zeros((10, 10), np.uint8))
    (out / "d.png").mkdir()
    argv, needle = BAD[case]
    argv = [a.format(src=src, out=out) for a in argv]
    assert main(argv) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1, captured.err
    assert lines[0].startswith("eye-vision: error: ") and needle in lines[0], lines[0]
    assert "Traceback" not in captured.err
    assert sorted(p.name for p in out.iterdir()) == ["d.png"]


@pytest.mark.parametrize("stage", ["mkstemp", "save"])
def test_a_failing_write_names_the_output_not_the_temporary_file(files, capsys, monkeypatch, stage):
    """review11: `-o /proc/p.npy` failed with `/proc/.p.npy.4dd3_57_.npy: No such file ...`."""
    import errno
    import tempfile
    src, out = files
    target = out / "k.npy"
    if stage == "mkstemp":
        def refuse(*args, **kwargs):
            raise FileNotFoundError(errno.ENOENT, "No such file or directory", str(out / ".k.npy.x.npy"))
        monkeypatch.setattr(tempfile, "mkstemp", refuse)
    else:
        def refuse(file, *args, **kwargs):
            raise OSError(errno.ENOSPC, "No space left on device", str(file))
        monkeypatch.setattr(np, "save", refuse)
    assert main(["psf", str(src / "step.json"), *WINDOW, "-o", str(target), *CAMERA]) == 2
    error = capsys.readouterr().err.strip().splitlines()
    assert len(error) == 1 and str(target) in error[0] and ".k.npy." not in error[0], error
    assert list(out.iterdir()) == []
