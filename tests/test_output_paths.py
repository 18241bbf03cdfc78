"""Output paths and arguments are checked before any work or writing (issue 9, item 9)."""

from __future__ import annotations

import time

import pytest

import qcontrol as qc
from qcontrol.cli import main
from qcontrol.scenario import shipped_scenarios

STEP = shipped_scenarios()["step_fig9"]


@pytest.fixture
def timeline_file(tmp_path):
    path = tmp_path / "t.json"
    path.write_text(qc.Timeline.step(0, 4).to_json(), encoding="utf-8")
    return path


def _refused(capsys, *needles: str) -> None:
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("qcontrol: error: "), lines
    assert all(n in lines[0] for n in needles), lines[0]
    assert captured.out == ""  # no work was done (nothing printed before the refusal)


@pytest.mark.parametrize(("extra", "flag"), [
    (["--plot", "/nonexistent/x.png"], "--plot"), (["--csv", "/nonexistent/x.csv"], "--csv"),
])
def test_simulate_checks_output_paths_first(capsys, timeline_file, extra, flag):
    assert main(["simulate", str(timeline_file), *extra]) == 2
    _refused(capsys, flag, "the folder /nonexistent does not exist")


@pytest.mark.parametrize("flag", ["-o", "--vectors"])
def test_sensitivity_checks_output_paths_first(capsys, timeline_file, flag):
    assert main(["sensitivity", str(timeline_file), flag, "/nonexistent/x.png"]) == 2
    _refused(capsys, flag, "does not exist")


def test_export_refuses_a_bad_band_before_writing(tmp_path, capsys, timeline_file):
    out = tmp_path / "tb.csv"
    assert main(["export", str(timeline_file), "--band", "2", "-o", str(out)]) == 2
    _refused(capsys, "--band 2.0")
    assert not out.exists()
    assert main(["export", str(timeline_file), "-o", str(tmp_path / "no" / "tb.csv")]) == 2
    _refused(capsys, "-o", "does not exist")


def test_design_refuses_an_existing_file_as_folder_before_designing(tmp_path, capsys):
    existing = tmp_path / "taken"
    existing.write_text("keep me", encoding="utf-8")
    started = time.perf_counter()
    assert main(["design", str(STEP), "-o", str(existing)]) == 2
    assert time.perf_counter() - started < 5.0
    _refused(capsys, "-o", "is an existing file, not a folder")
    assert existing.read_text() == "keep me"
    assert main(["demo", "-o", str(existing)]) == 2
    _refused(capsys, "is an existing file")


def test_emulate_checks_the_report_path_at_start_up(capsys):
    assert main(["emulate", "--port", "loop://", "--max-seconds", "0.05",
                 "--report", "/nonexistent/r.json"]) == 2
    _refused(capsys, "--report /nonexistent/r.json", "does not exist")
