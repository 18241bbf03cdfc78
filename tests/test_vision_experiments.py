"""eye_vision.experiments in quick mode: every experiment runs, writes its files, and its
numbers show what the thesis's figures show (checked against the ground truth renders)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import qcontrol as qc
from eye_vision import experiments, ocr
from eye_vision.experiments.common import DEBLUR_METHODS, mean_rate, window_for_mean_rate
from eye_vision.experiments.result import ExperimentResult, write_result

#: This file's experiments (the panorama ones are tested in tests/test_vision_panorama*.py).
SINGLE_FRAME = ("saccade_vs_step", "oscillation", "mismatch", "ocr", "ocr_seeds")


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    out = tmp_path_factory.mktemp("vision-experiments")
    messages: list[str] = []
    runs = experiments.run_all(out, progress=messages.append, quick=True, names=SINGLE_FRAME)
    return out, {r.name: r for r in runs}, messages


@pytest.mark.slow
def test_run_all_writes_a_table_and_images_per_experiment(results):
    out, by_name, messages = results
    assert list(by_name) == list(SINGLE_FRAME) and set(SINGLE_FRAME) <= set(experiments.EXPERIMENTS)
    for name, result in by_name.items():
        text = (out / f"{name}.md").read_text(encoding="utf-8")
        assert text.strip() == result.to_markdown().strip()
        assert f"| {' | '.join(result.columns)} |" in text and result.rows
        for key in result.images:
            assert (out / f"{name}_{key}.png").stat().st_size > 0
    assert any("saccade_vs_step" in m for m in messages) and any("ocr" in m for m in messages)
    assert not list(out.glob(".*"))      # no temporary files left behind


@pytest.mark.slow
def test_saccade_leaves_less_blur_than_the_step_and_deblurring_helps(results):
    r = results[1]["saccade_vs_step"]
    rows = {row[0]: dict(zip(r.columns, row, strict=True)) for row in r.rows}
    msdsvs, step = rows["MSDSVS 0->4"], rows["step 0->4"]
    assert msdsvs["path px"] < step["path px"] / 3
    assert msdsvs["PSNR blurry dB"] > step["PSNR blurry dB"] + 3
    assert msdsvs["psf centroid col"] < 0          # Fig 16: mass left of the centre (settled at the target)
    for m in DEBLUR_METHODS:
        assert step[f"PSNR {m} dB"] > step["PSNR blurry dB"] + 2
        assert step[f"grad {m}"] > step["grad blurry"]


@pytest.mark.slow
def test_oscillation_psfs_have_several_peaks_and_grow_with_amplitude(results):
    r = results[1]["oscillation"]
    assert r.column("levels") == [1, 2]
    assert all(p >= 2 for p in r.column("psf peaks"))
    sizes = [int(s.split("x")[0]) for s in r.column("psf")]
    assert sizes[1] > sizes[0]
    for row in r.rows:
        d = dict(zip(r.columns, row, strict=True))
        assert all(d[f"PSNR {m} dB"] > d["PSNR blurry dB"] + 3 for m in DEBLUR_METHODS)


@pytest.mark.slow
def test_model_errors_cost_psnr(results):
    r = results[1]["mismatch"]
    rows = {(row[1], row[2]): dict(zip(r.columns, row, strict=True)) for row in r.rows}
    exact = rows["exact", 0.0]
    assert exact["RMS path error px"] == 0 and all(exact[f"lost {m} dB"] == 0 for m in DEBLUR_METHODS)
    damping = rows["damping ratio", 20.0]
    assert damping["RMS path error px"] > 0.5
    assert all(damping[f"lost {m} dB"] > 0.5 for m in DEBLUR_METHODS)


@pytest.mark.slow
def test_ocr_recovers_the_blurred_sentence(results):
    r = results[1]["ocr"]
    if ocr.unavailable_reason() is not None:
        assert ocr.unavailable_reason() in r.notes and r.column("sharp %") == ["n/a"]
        pytest.skip(ocr.unavailable_reason())
    row = dict(zip(r.columns, r.rows[0], strict=True))
    assert row["text"] == "sentence" and row["path px"] == pytest.approx(32.5 / 30 * 9.6746, abs=0.1)
    assert row["sharp %"] >= 95
    # The deblurred readings are steady (98.8-100 % over noise draws); the blurry one swings between
    # draws (59-88 %), so a single draw is held to a 10-point gain; the 30-point figure is a mean
    # over draws, measured by the ocr_seeds experiment (docs/vision.md).
    for m in (*DEBLUR_METHODS, "unsupervised_wiener"):
        assert row[f"{m} %"] >= 95 and row[f"{m} %"] >= row["blurry %"] + 10, m
        assert row[f"{m} %"] >= 0.9 * row["sharp %"], m


def test_window_for_mean_rate_hits_the_rate():
    plant = qc.Plant.thesis()
    tl = qc.saccade(plant, 0, 2)
    w = window_for_mean_rate(plant, tl, 1 / 30, 32.5, latest_start=0.02)
    assert w[1] - w[0] == pytest.approx(1 / 30)
    assert mean_rate(plant, tl, w) == pytest.approx(32.5, abs=1e-6)
    with pytest.raises(ValueError, match="mean rate of 500"):
        window_for_mean_rate(plant, tl, 1 / 30, 500.0, latest_start=0.02)


def test_result_markdown_and_writer(tmp_path):
    r = ExperimentResult("x", "Title", "Setup.", ("a", "b"), ((1.23456, math.inf), ("s", math.nan)),
                         {"img": np.zeros((3, 4), np.uint8)}, ("a note",))
    md = r.to_markdown()
    assert "| 1.235 | inf |" in md and "| s | n/a |" in md and "- a note" in md and "`x_img.png`" in md
    assert r.column("a") == [1.23456, "s"]
    names = sorted(p.name for p in write_result(r, tmp_path))
    assert names == ["x.json", "x.md", "x_img.png"]
    data = json.loads((tmp_path / "x.json").read_text())   # the demo report's source
    assert data["rows"] == [[1.23456, "inf"], ["s", None]] and data["columns"] == ["a", "b"]
    with pytest.raises(ValueError, match="must be an existing directory"):
        write_result(r, tmp_path / "missing")


@pytest.mark.slow
def test_ocr_experiment_says_why_when_tesseract_is_absent(monkeypatch):
    from eye_vision.experiments import ocr_text

    reason = "OCR unavailable: the tesseract binary is not on PATH; apt-get install tesseract-ocr"
    monkeypatch.setattr(ocr_text.ocr, "unavailable_reason", lambda: reason)
    r = ocr_text.ocr_experiment(quick=True)
    assert r.notes == (reason,) and r.column("blurry %") == ["n/a"] and "(absent)" in r.setup


@pytest.mark.slow
def test_ocr_seed_sweep_reports_every_draw(results):
    r = results[1]["ocr_seeds"]
    if ocr.unavailable_reason() is not None:
        pytest.skip(ocr.unavailable_reason())
    rows = {row[0]: dict(zip(r.columns, row, strict=True)) for row in r.rows}
    assert list(rows) == ["blurry", *DEBLUR_METHODS]
    for m in DEBLUR_METHODS:
        d = rows[m]
        assert d["min %"] <= d["mean %"] <= d["max %"] and d["mean %"] >= 95
        gain = d["mean %"] - rows["blurry"]["mean %"]
        assert d["gain over blurry (mean, points)"] == pytest.approx(gain, abs=0.11)
        draws = [d["seed 1 %"], d["seed 2 %"]]
        assert d["min %"] == min(draws) and d["max %"] == max(draws)


def test_run_all_refuses_unknown_names(tmp_path):
    with pytest.raises(ValueError, match=r"names=\['nope'\] must be experiments"):
        experiments.run_all(tmp_path, names=["nope"])
    assert not list(tmp_path.iterdir())


def test_result_is_read_only_and_checks_its_table():
    r = ExperimentResult("x", "T", "S", ("a",), ([1],), {"img": np.zeros((2, 2), np.uint8)})
    assert r.rows == ((1,),)
    with pytest.raises(TypeError):
        r.images["new"] = np.zeros(1)
    with pytest.raises(ValueError, match="read-only"):
        r.images["img"][0, 0] = 1
    with pytest.raises(ValueError, match=r"rows\[0\] has 2 cells; the table has 1 columns"):
        ExperimentResult("x", "T", "S", ("a",), ((1, 2),))
