"""How compare/design report failures (issue 9, item 6)."""

from __future__ import annotations

import pytest

from qcontrol.cli import main
from qcontrol.scenario import shipped_scenarios

NEVER = """version: 1
plant: {preset: thesis}
task: {kind: saccade, target_level: 4}
methods:
  - {name: msdsvs, max_switches: 4, min_interval_s: 0.05}
  - {name: msdsvs, label: also, max_switches: 5, min_interval_s: 0.06}
metrics: {include: [n_switches, settling_time_ms]}
"""
SOME = NEVER.replace("methods:\n", "methods:\n  - step\n")


@pytest.mark.parametrize("command", ["compare", "design"])
def test_a_run_in_which_every_method_failed_exits_non_zero(tmp_path, capsys, command):
    path = tmp_path / "never.yaml"
    path.write_text(NEVER, encoding="utf-8")
    extra = ["-o", str(tmp_path / "out")] if command == "design" else []
    assert main([command, str(path), *extra]) == 1
    err = capsys.readouterr().err
    assert "every method failed on every case" in err


def test_some_failures_exit_zero_unless_strict(tmp_path, capsys):
    path = tmp_path / "some.yaml"
    path.write_text(SOME, encoding="utf-8")
    assert main(["compare", str(path), "--quiet"]) == 0
    assert main(["compare", str(path), "--quiet", "--strict"]) == 1
    assert "2 (case, method) pair(s) failed (--strict)" in capsys.readouterr().err


@pytest.mark.parametrize("form", ["text", "markdown"])
def test_failure_text_goes_under_the_table_not_in_a_cell(tmp_path, capsys, form):
    path = tmp_path / "some.yaml"
    path.write_text(SOME, encoding="utf-8")
    main(["compare", str(path), "--quiet", "--format", form])
    out = capsys.readouterr().out
    table, _, below = out.partition("ailed:\n")
    assert "failed [1]" in table and "failed [2]" in table
    assert "no zero-vibration command" not in table
    assert max(len(line) for line in table.splitlines() if "0->4" in line) < 80
    assert "[1] 0->4 / msdsvs: no zero-vibration command with at most 4 switches" in below
    assert "[2] 0->4 / also: no zero-vibration command with at most 5 switches" in below


def test_a_pursuit_that_can_never_work_is_refused_up_front(tmp_path, capsys):
    text = shipped_scenarios()["table13_test2"].read_text(encoding="utf-8")
    path = tmp_path / "t13.yaml"
    path.write_text(text.replace("target_level: 1", "target_level: 3"), encoding="utf-8")
    assert main(["compare", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert err[0].startswith(f"qcontrol: error: {path}: task: target_level - start_level = 3 "
                             "must be +1 or -1")
