"""Console scripts, run as users run them (subprocess) and in-process via main()."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import qcontrol as qc
from qcontrol.cli import main
from qcontrol.scenario import shipped_scenarios

STEP = shipped_scenarios()["step_fig9"]


def run(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    exe = Path(sys.executable).parent / args[0]
    return subprocess.run([str(exe), *args[1:]], capture_output=True, text=True, cwd=cwd,
                          timeout=300)


def test_compare_console_script_prints_table():
    proc = run("qcontrol", "compare", str(STEP))
    assert proc.returncode == 0, proc.stderr
    assert "settling [ms]" in proc.stdout
    assert "220.25" in proc.stdout  # matches the analytic value pinned in test_scenario


def test_design_writes_outputs_and_simulate_reads_them(tmp_path):
    proc = run("qcontrol", "design", str(STEP), "-o", str(tmp_path / "out"))
    assert proc.returncode == 0, proc.stderr
    out = tmp_path / "out"
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["scenario"] == "step_fig9"
    assert (out / "table.md").read_text().count("| 0->") == 3
    assert (out / "0-4.png").stat().st_size > 10_000
    timeline = out / "0-4__step.timeline.json"
    assert qc.Timeline.from_json(timeline.read_text()).final_level == 4
    proc = run("qcontrol", "simulate", str(timeline), "--csv", str(tmp_path / "s.csv"),
               "--plot", str(tmp_path / "s.png"))
    assert proc.returncode == 0, proc.stderr
    assert "settling time (2% band, from first switch): 220.251 ms" in proc.stdout
    header = (tmp_path / "s.csv").read_text().splitlines()[0]
    assert header == "time_s,level,angle_deg,velocity_deg_s"
    proc = run("eye-vision", "motion", str(timeline))
    assert proc.returncode == 0, proc.stderr
    assert "blur extent" in proc.stdout


def test_demo_writes_report(tmp_path):
    folder = tmp_path / "scenarios"
    folder.mkdir()
    shutil.copy(STEP, folder)
    proc = run("qcontrol", "demo", "--scenarios", str(folder), "-o", "demo", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    report = (tmp_path / "demo" / "report.md").read_text()
    assert "## step_fig9" in report and "[1/1] step_fig9" in proc.stderr


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["compare", "missing.yaml"],
         "missing.yaml: cannot read the scenario (No such file or directory)"),
        (["simulate", "missing.json"], "missing.json: No such file or directory"),
    ],
)
def test_bad_input_is_one_line_not_a_traceback(args, message):
    proc = run("qcontrol", *args)
    assert proc.returncode == 2
    assert proc.stderr.strip() == f"qcontrol: error: {message}"
    assert "Traceback" not in proc.stderr


def test_bad_scenario_and_timeline_in_process(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("version: 1\nplant: {preset: thesis}\ntask: {kind: saccade, target: 3}\n"
                   "methods: [step]\n")
    assert main(["compare", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"qcontrol: error: {bad}: task: unknown key(s) target; allowed:")
    timeline = tmp_path / "t.json"
    timeline.write_text('{"format": "qcontrol.timeline/9", "events": []}')
    assert main(["simulate", str(timeline)]) == 2
    assert "major version 9 is not supported" in capsys.readouterr().err


def test_compare_formats_and_methods(capsys):
    assert main(["compare", str(STEP), "--format", "json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["results"][0]["metrics"]["n_switches"] == 1
    assert main(["compare", str(STEP), "--format", "markdown"]) == 0
    assert capsys.readouterr().out.startswith("| case | method |")
    assert main(["methods"]) == 0
    assert "step: unshaped step" in capsys.readouterr().out


def test_simulate_default_plant_is_announced(tmp_path, capsys):
    path = tmp_path / "t.json"
    path.write_text(qc.Timeline(times=[0.0], deltas=[2]).to_json())
    assert main(["simulate", str(path)]) == 0
    assert "thesis 2nd-order default (the timeline carries none)" in capsys.readouterr().out
