"""The smaller defects of issue 9, item 13 (each one a class: every flag / key like it)."""

from __future__ import annotations

import json

import pytest

import qcontrol as qc
from qcontrol.cli import main
from qcontrol.scenario import ScenarioError, parse_scenario
from qcontrol.scenario.outputs import write_outputs


@pytest.fixture
def timeline_file(tmp_path):
    path = tmp_path / "t.json"
    path.write_text(qc.saccade(qc.Plant.thesis(), 0, 4).to_json(), encoding="utf-8")
    return path


@pytest.mark.parametrize(("command", "flag"), [("simulate", "--plot"), ("sensitivity", "-o"),
                                               ("sensitivity", "--vectors")])
def test_a_figure_name_without_suffix_is_reported_as_written(tmp_path, capsys, timeline_file,
                                                              command, flag):
    target = tmp_path / "adir"
    assert main([command, str(timeline_file), flag, str(target)]) == 0
    assert f"wrote {target}.png" in capsys.readouterr().out
    assert (tmp_path / "adir.png").is_file() and not target.exists()


def test_a_figure_suffix_matplotlib_cannot_write_is_refused_before_work(tmp_path, capsys,
                                                                       timeline_file):
    assert main(["simulate", str(timeline_file), "--plot", str(tmp_path / "x.docx")]) == 2
    captured = capsys.readouterr()
    assert "--plot" in captured.err and "cannot write '.docx'" in captured.err
    assert captured.out == ""  # nothing computed or printed first


@pytest.mark.parametrize("name", ["t.xml", "t.txt", "t.yaml"])
def test_export_refuses_an_unknown_suffix_instead_of_writing_csv(tmp_path, capsys, timeline_file,
                                                                 name):
    out = tmp_path / name
    assert main(["export", str(timeline_file), "-o", str(out)]) == 2
    assert f"unknown suffix '{out.suffix}'" in capsys.readouterr().err
    assert not out.exists()
    assert main(["export", str(timeline_file), "-o", str(out), "--format", "csv"]) == 0
    assert out.read_text().startswith("#") or "tick" in out.read_text()


def test_a_timeline_without_events_is_refused():
    with pytest.raises(ValueError, match="'events' is required"):
        qc.Timeline.from_json('{"format": "qcontrol.timeline/1", "initial_level": 0}')
    assert qc.Timeline.from_json('{"format": "qcontrol.timeline/1", "events": []}').n_events == 0


@pytest.mark.parametrize("event", ['{"t": "0.02", "delta": 1}', '{"t": 0.02, "delta": "1"}',
                                   '{"t": true, "delta": 1}'])
def test_event_values_given_as_strings_or_bools_are_refused(event):
    with pytest.raises(ValueError, match="must be a number"):
        qc.Timeline.from_json('{"format": "qcontrol.timeline/1", "events": [' + event + "]}")


def test_no_unit_switching_twice_is_na_not_zero_hz(tmp_path, capsys):
    path = tmp_path / "step.json"
    path.write_text(qc.Timeline.step(0, 4).to_json(), encoding="utf-8")
    assert main(["simulate", str(path)]) == 0
    assert "max unit switching rate: n/a (no unit switches twice)" in capsys.readouterr().out
    result = qc.run_scenario(parse_scenario(
        "{version: 1, plant: {preset: thesis}, task: {kind: saccade, target_level: 4},"
        " methods: [step], metrics: {include: [max_unit_rate_hz]}}"))
    assert result.rows()[1][-1] == "n/a"


def test_metrics_json_stores_counts_as_integers(tmp_path):
    result = qc.run_scenario(parse_scenario(
        "{version: 1, plant: {preset: thesis}, task: {kind: saccade, target_level: 4,"
        " frames: {count: 2, rate_hz: 30, exposure_s: 0.02, start_s: 0.1}},"
        " methods: [msdsvs], metrics: {include: [n_switches, first_still_frame, settling_time_ms]}}"))
    write_outputs(result, tmp_path)
    stored = json.loads((tmp_path / "metrics.json").read_text())["results"][0]["metrics"]
    assert stored["n_switches"] == 4 and isinstance(stored["n_switches"], int)
    assert isinstance(stored["first_still_frame"], int)
    assert isinstance(stored["settling_time_ms"], float)


@pytest.mark.parametrize(("kind", "task", "metric"), [
    ("saccade", "{kind: saccade, target_level: 4}", "rms_error_deg"),
    ("saccade", "{kind: saccade, target_level: 4}", "total_time_ms"),
    ("pursuit", "{kind: pursuit, duration_s: 0.3, profile: {shape: ramp}, pulses: 20}",
     "overshoot_pct"),
])
def test_a_metric_the_task_kind_lacks_is_refused(kind, task, metric):
    method = "step" if kind == "saccade" else "pursuit"
    with pytest.raises(ScenarioError, match=rf"metrics.include\[0\]: '{metric}' is not defined for "
                                            rf"a {kind} task; a {kind} has: "):
        parse_scenario(f"{{version: 1, plant: {{preset: thesis}}, task: {task}, "
                       f"methods: [{method}], metrics: {{include: [{metric}]}}}}")
