"""``eye-vision panorama``: files in, panorama out, one-line errors for bad input."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.ndimage as ndi

import eye_vision as ev
import qcontrol as qc
from eye_vision.cli import main
from eye_vision.image_files import read_image, write_image

CAM = ev.Camera.from_field_of_view(160, 120, horizontal_fov_deg=60.0)


@pytest.fixture(scope="module")
def scene() -> np.ndarray:
    texture = ndi.gaussian_filter(np.random.default_rng(2).random((400, 640)), 1.5)
    return (255 * (texture - texture.min()) / np.ptp(texture)).astype(np.uint8)


@pytest.fixture()
def scan(tmp_path, scene):
    plant = qc.Plant.thesis()
    tl = qc.saccade(plant, 0, 8).replace(exposures=[(0.0, 0.01), (0.03, 0.04), (0.2, 0.21)], plant=plant)
    paths = []
    for i, window in enumerate(tl.exposures):
        paths.append(str(write_image(tmp_path / f"f{i}.png", ev.render_blurred(scene, CAM, plant, tl, window))))
    timeline = tmp_path / "scan.json"
    timeline.write_text(tl.to_json(), encoding="utf-8")
    return plant, tl, paths, str(timeline)


def test_panorama_from_a_timeline_matches_the_library(tmp_path, scan, capsys):
    plant, tl, paths, timeline = scan
    out = tmp_path / "pano.png"
    assert main(["panorama", *paths, "--timeline", timeline, "--hfov", "60", "-o", str(out)]) == 0
    frames = [read_image(p) for p in paths]
    expected = ev.stitch(frames, plant=plant, timeline=tl, camera=CAM)
    np.testing.assert_array_equal(read_image(out), expected.image)
    text = capsys.readouterr().out
    assert "PSF centroid" in text and "frame 2: pan" in text and str(out) in text


@pytest.mark.parametrize("method", ["wiener", "sparse"])
def test_panorama_with_deblurring_matches_the_library(tmp_path, scan, capsys, method):
    plant, tl, paths, timeline = scan
    out = tmp_path / "pano.png"
    assert main(["panorama", *paths, "--timeline", timeline, "--deblur", method, "-o", str(out)]) == 0
    expected = ev.stitch([read_image(p) for p in paths], plant=plant, timeline=tl, camera=CAM, deblur=method)
    np.testing.assert_array_equal(read_image(out), expected.image)
    assert f"{method} deblurring" in capsys.readouterr().out


@pytest.mark.parametrize(("flags", "method", "options"), [
    (["--nsr", "0.05"], "wiener", {"nsr": 0.05}),
    (["--nsr", "auto"], "wiener", {"nsr": "auto"}),
    (["--iterations", "3"], "richardson_lucy", {"iterations": 3}),
])
def test_panorama_deblur_regularisation_is_passed_to_the_library(tmp_path, scan, flags, method, options):
    plant, tl, paths, timeline = scan
    out = tmp_path / "pano.png"
    assert main(["panorama", *paths, "--timeline", timeline, "--deblur", method, *flags, "-o", str(out)]) == 0
    frames = [read_image(p) for p in paths]
    chosen = ev.stitch(frames, plant=plant, timeline=tl, camera=CAM, deblur=method, deblur_options=options)
    np.testing.assert_array_equal(read_image(out), chosen.image)
    other = {"nsr": 1e-4} if method == "wiener" and options["nsr"] != 1e-4 else {"iterations": 30}
    if method == "wiener" and options["nsr"] == "auto":
        other = {"nsr": 0.5}
    different = ev.stitch(frames, plant=plant, timeline=tl, camera=CAM, deblur=method, deblur_options=other)
    assert np.abs(different.image.astype(float) - chosen.image).max() > 2      # the flag matters


def test_panorama_from_angles_with_refinement(tmp_path, scan, capsys):
    _, _, paths, _ = scan
    out = tmp_path / "pano.png"
    args = ["panorama", *paths, "--angles", "0", "1.2", "5.1,0", "--refine", "--band-deg", "0.5",
            "--blend", "multiband", "-o", str(out)]
    assert main(args) == 0
    assert read_image(out).shape[1] > 160
    assert "given angles" in capsys.readouterr().out


@pytest.mark.parametrize(("extra", "message"), [
    (["--angles", "0", "1"], "3 frames but 2 --angles"),
    (["--angles", "0", "1", "2", "--deblur", "wiener"], "--deblur needs --timeline"),
    (["--angles", "0", "1", "2", "--refine"], "--refine with --angles needs --band-deg"),
    (["--angles", "0", "x,y", "2"], "must be PAN or PAN,TILT"),
    (["--angles", "0", "1", "2", "--hfov", "200"], "--hfov 200"),
    (["--angles", "0", "1", "2", "--projection", "fisheye"], "invalid choice"),
    (["--angles", "0", "1", "2", "--nsr", "0.1"], "--nsr needs --deblur wiener"),
    (["--angles", "0", "1", "2", "--nsr", "-1"], "'-1' must be a positive number or 'auto'"),
    (["--angles", "0", "1", "2", "--nsr", "nan"], "'nan' must be a positive number or 'auto'"),
    (["--angles", "0", "1", "2", "--nsr", "lots"], "'lots' must be a positive number or 'auto'"),
    (["--angles", "0", "1", "2", "--iterations", "0"], "'0' must be an integer in [1, 1000]"),
    (["--angles", "0", "1", "2", "--iterations", "2.5"], "'2.5' must be an integer in [1, 1000]"),
    (["--angles", "0", "1", "2", "--iterations", "5"], "--iterations needs --deblur richardson_lucy"),
])
def test_bad_options_exit_2_with_one_line(tmp_path, scan, capsys, extra, message):
    _, _, paths, _ = scan
    out = tmp_path / "pano.png"
    assert main(["panorama", *paths, *extra, "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1 and err.startswith("eye-vision: error:")
    assert not out.exists()


def test_bad_files_exit_2(tmp_path, scan, capsys):
    _, _, paths, timeline = scan
    out = str(tmp_path / "pano.png")
    cases = []
    assert main(["panorama", *paths[:2], "--timeline", timeline, "-o", out]) == 2
    cases.append(("2 frames but the timeline has 3 exposures", capsys.readouterr().err))
    small = write_image(tmp_path / "small.png", np.zeros((60, 80), np.uint8))
    assert main(["panorama", paths[0], str(small), paths[2], "--timeline", timeline, "-o", out]) == 2
    cases.append(("all frames must have one size", capsys.readouterr().err))
    junk = tmp_path / "junk.png"
    junk.write_bytes(b"not an image")
    assert main(["panorama", paths[0], str(junk), paths[2], "--timeline", timeline, "-o", out]) == 2
    cases.append(("not a readable image file", capsys.readouterr().err))
    assert main(["panorama", paths[0], "missing.png", paths[2], "--timeline", timeline, "-o", out]) == 2
    cases.append(("No such file", capsys.readouterr().err))
    assert main(["panorama", *paths, "--timeline", timeline, "-o", str(tmp_path / "p.jpg")]) == 2
    cases.append(("file type must be one of", capsys.readouterr().err))
    assert main(["panorama", *paths, "--timeline", str(tmp_path / "none.json"), "-o", out]) == 2
    cases.append(("No such file", capsys.readouterr().err))
    colour = write_image(tmp_path / "colour.png", np.zeros((120, 160, 3), np.uint8))
    assert main(["panorama", paths[0], str(colour), paths[2], "--timeline", timeline, "-o", out]) == 2
    cases.append((f"{colour} is 160x120 with 3 channels but {paths[0]} is 160x120 grey",
                  capsys.readouterr().err))
    deep = write_image(tmp_path / "deep.png", np.zeros((120, 160), np.uint16))
    assert main(["panorama", paths[0], paths[1], str(deep), "--timeline", timeline, "-o", out]) == 2
    cases.append((f"{deep} is uint16 but {paths[0]} is uint8", capsys.readouterr().err))
    assert main(["panorama", *paths, "--timeline", paths[0], "-o", out]) == 2
    cases.append((f"{paths[0]}: not a text timeline file", capsys.readouterr().err))
    assert main(["panorama", *paths, "--timeline", timeline, "--plant", paths[0], "-o", out]) == 2
    cases.append((f"{paths[0]}: not a text plant file", capsys.readouterr().err))
    for expected, err in cases:
        assert expected in err and err.count("\n") == 1, (expected, err)
    assert not (tmp_path / "pano.png").exists()


@pytest.mark.parametrize("umask", [0o022, 0o077])
def test_written_panorama_gets_the_umask_mode_and_a_replaced_file_keeps_its_own(tmp_path, scan, umask):
    import os
    import stat

    _, _, paths, timeline = scan
    out = tmp_path / "pano.png"
    old = os.umask(umask)
    try:
        assert main(["panorama", *paths, "--timeline", timeline, "-o", str(out)]) == 0
        assert stat.S_IMODE(out.stat().st_mode) == 0o666 & ~umask
        out.chmod(0o640)
        assert main(["panorama", *paths, "--timeline", timeline, "-o", str(out)]) == 0
        assert stat.S_IMODE(out.stat().st_mode) == 0o640
    finally:
        os.umask(old)
    assert not [p.name for p in tmp_path.iterdir() if p.name.startswith(".pano.png")]   # no temporaries left
