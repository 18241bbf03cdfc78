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


@pytest.mark.slow
def test_compare_console_script_prints_table():
    proc = run("qcontrol", "compare", str(STEP))
    assert proc.returncode == 0, proc.stderr
    assert "settling [ms]" in proc.stdout
    assert "220.25" in proc.stdout  # matches the analytic value pinned in test_scenario


@pytest.mark.slow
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


@pytest.mark.slow
def test_demo_writes_report(tmp_path):
    folder = tmp_path / "scenarios"
    folder.mkdir()
    shutil.copy(STEP, folder)
    proc = run("qcontrol", "demo", "--scenarios", str(folder), "-o", "demo", "--no-vision", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    report = (tmp_path / "demo" / "report.md").read_text()
    assert "## step_fig9" in report and "[1/1] step_fig9" in proc.stderr
    assert "Vision experiments" not in report


@pytest.mark.slow
def test_demo_has_a_vision_section(tmp_path, capsys):
    folder = tmp_path / "scenarios"
    folder.mkdir()
    shutil.copy(STEP, folder)
    assert main(["demo", "--scenarios", str(folder), "-o", str(tmp_path / "demo"), "--quick"]) == 0
    report = (tmp_path / "demo" / "report.md").read_text()
    from eye_vision.experiments import EXPERIMENTS

    assert "# Vision experiments (eye_vision)" in report
    assert report.count("## vision: ") == len(EXPERIMENTS)
    assert all((tmp_path / "demo" / "vision" / f"{name}.md").exists() for name in EXPERIMENTS)
    assert "vision experiment ocr" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["compare", "missing.yaml"],
         "missing.yaml: cannot read the scenario (No such file or directory)"),
        pytest.param(["simulate", "missing.json"], "missing.json: No such file or directory",
                     marks=pytest.mark.slow),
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


_TIMELINE = {"format": "qcontrol.timeline/1", "events": [{"t": 0.0, "delta": 2}]}
_SCENARIO = "version: 1\nplant: {preset: thesis}\ntask: {kind: saccade, target_level: 2}\n"


def _malformed_inputs():
    """(file name, content, extra args, expected message part) a user might really feed in."""
    thesis = qc.Plant.thesis().to_dict()
    return [
        ("expo.json", json.dumps({**_TIMELINE, "exposures": 5}), [], "'exposures' must be a list"),
        ("meta.json", json.dumps({**_TIMELINE, "meta": [1]}), [], "meta=[1] must be a mapping"),
        ("huge.json", json.dumps({**_TIMELINE, "max_level": 16,
                                  "events": [{"t": 0.0, "delta": 10**23}]}), [],
         "event 0 at t=0.0 s: deltas[0]=100000000000000000000000 is far outside"),
        ("half.json", json.dumps({**_TIMELINE, "events": [{"t": 0.0, "delta": 1},
                                                           {"t": 0.01, "delta": 1.5}]}), [],
         "event 1 at t=0.01 s: deltas[1]=1.5 must be a nonzero integer"),
        ("angles.json", json.dumps({**_TIMELINE, "plant": {**thesis, "level_angles_deg": 5}}), [],
         "plant.level_angles_deg: 5 must be a list"),
        ("fn0.json", json.dumps({**_TIMELINE, "plant": {
            "order": 2, "natural_frequency_hz": 0, "damping_ratio": 0.19, "residue": 6650}}), [],
         "natural_frequency_hz=0.0 must be within [0.001, 1e+06] Hz"),
        ("ok.json", json.dumps(_TIMELINE), ["--dt", "0", "--csv", "x.csv"],
         "--dt 0.0 must be a positive sample period"),
        ("ok.json", json.dumps(_TIMELINE), ["--dt", "-1", "--csv", "x.csv"],
         "--dt -1.0 must be a positive sample period"),
        ("kind.yaml", "version: 1\nplant: {preset: thesis}\ntask: {kind: [saccade]}\n"
                      "methods: [step]\n", [], "task.kind: ['saccade'] is not one of"),
        ("include.yaml", _SCENARIO + "methods: [step]\nmetrics: {include: [[1]]}\n", [],
         "metrics.include[0]: [1] is not a metric"),
        ("preset.yaml", "version: 1\nplant: {preset: [thesis]}\ntask: {kind: saccade}\n"
                        "methods: [step]\n", [], "plant.preset: ['thesis'] is not one of"),
        ("method.yaml", _SCENARIO + "methods: [teleport]\n", [], "teleport"),
        ("broken.yaml", _SCENARIO + "methods: [step\n", [], "not valid YAML"),
        ("string.yaml", "version: 1\nplant: {preset: thesis, natural_frequency_hz: '14.4'}\n"
                        "task: {kind: saccade, target_level: 2}\nmethods: [step]\n", [],
         "natural_frequency_hz='14.4' must be a real number"),
    ]


@pytest.mark.parametrize(("name", "content", "extra", "message"), _malformed_inputs(),
                         ids=[case[0] + ("".join(case[2])) for case in _malformed_inputs()])
def test_malformed_files_are_one_line_errors(tmp_path, capsys, name, content, extra, message):
    path = tmp_path / name
    path.write_text(content, encoding="utf-8")
    command = "compare" if name.endswith(".yaml") else "simulate"
    assert main([command, str(path), *extra]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("qcontrol: error: "), err
    assert message in err, err


@pytest.mark.parametrize("name", [  # one subprocess case stays in the default run
    pytest.param("expo.json", marks=pytest.mark.slow), pytest.param("huge.json", marks=pytest.mark.slow),
    "kind.yaml", pytest.param("broken.yaml", marks=pytest.mark.slow)])
def test_malformed_files_in_a_subprocess(tmp_path, name):
    _, content, extra, message = next(c for c in _malformed_inputs() if c[0] == name)
    path = tmp_path / name
    path.write_text(content, encoding="utf-8")
    proc = run("qcontrol", "compare" if name.endswith(".yaml") else "simulate", str(path), *extra)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert proc.stderr.count("\n") == 1 and message in proc.stderr


def test_yaml_exponents_without_a_dot_are_numbers(tmp_path, capsys):
    """PyYAML (YAML 1.1) reads ``1e-4`` as a string; scenarios read it as YAML 1.2 does."""
    path = tmp_path / "exp.yaml"
    path.write_text(_SCENARIO + "methods: [step]\nmetrics: {sample_period_s: 1e-4, band: 2e-2}\n",
                    encoding="utf-8")
    scenario = qc.load_scenario(path)
    assert scenario.metrics.sample_period_s == 1e-4 and scenario.metrics.band == 0.02


def test_simulate_applies_the_amplitude_dependent_frequency(tmp_path, capsys):
    """A 16-level step without a plant runs on 16.1 Hz (§3.2.2), as `compare` does."""
    path = tmp_path / "t16.json"
    path.write_text(qc.Timeline.step(0, 16).to_json(), encoding="utf-8")
    assert main(["simulate", str(path)]) == 0
    out = capsys.readouterr().out
    assert "16.1 Hz for this 16-level move" in out
    expected = qc.metrics.settling_time(qc.Plant.thesis().for_move(0, 16), qc.Timeline.step(0, 16))
    assert f"settling time (2% band, from first switch): {expected * 1e3:.3f} ms" in out
    assert abs(expected - 0.19699) < 1e-4


def test_demo_fails_when_a_scenario_cannot_be_designed(tmp_path, capsys):
    folder = tmp_path / "scenarios"
    folder.mkdir()
    (folder / "impossible.yaml").write_text(
        _SCENARIO.replace("target_level: 2", "target_level: 4")
        + "methods: [{name: msdsvs, min_interval_s: 0.03}]\n", encoding="utf-8")
    assert main(["demo", "--scenarios", str(folder), "-o", str(tmp_path / "demo"), "--no-vision"]) == 1
    assert "could not be designed" in capsys.readouterr().err
    assert (tmp_path / "demo" / "report.md").exists()


def test_broken_pipe_is_quiet(tmp_path):
    path = tmp_path / "t.json"
    path.write_text(qc.Timeline.step(0, 2).to_json(), encoding="utf-8")
    exe = Path(sys.executable).parent / "qcontrol"
    reader = subprocess.Popen(["head", "-c", "1"], stdin=subprocess.PIPE, stdout=subprocess.DEVNULL)
    proc = subprocess.run([str(exe), "simulate", str(path), "--csv", "/dev/stdout"],
                          stdout=reader.stdin, stderr=subprocess.PIPE, text=True, timeout=300)
    reader.stdin.close()
    reader.wait()
    assert "Traceback" not in proc.stderr and "Broken pipe" not in proc.stderr


def test_compare_shows_progress_on_stderr_unless_quiet(capsys):
    """Issue 9 item 16: a script (stderr not a terminal) sees progress too; --quiet hides it."""
    assert main(["compare", str(STEP)]) == 0
    assert "0->4" in capsys.readouterr().err  # captured stderr is not a terminal
    assert main(["compare", str(STEP), "--quiet"]) == 0
    assert capsys.readouterr().err == ""


def test_eye_vision_motion_applies_the_amplitude_dependent_frequency(tmp_path):
    """Every timeline-file command picks the per-move plant in one place (plant_for_timeline)."""
    from eye_vision.cli import main as vision_main

    path = tmp_path / "t16.json"
    path.write_text(qc.Timeline.step(0, 16, exposures=[(0.0, 0.01)]).to_json(), encoding="utf-8")
    proc = run("eye-vision", "motion", str(path))
    assert proc.returncode == 0, proc.stderr
    assert "fn 16.1 Hz" in proc.stdout and "16.1 Hz for this 16-level move" in proc.stdout
    assert vision_main(["motion", str(path)]) == 0
