"""Ctrl-C during a long run stops cleanly (issue 9, item 10): exit 130, one line on stderr,
no traceback, no half-written output file."""

from __future__ import annotations

import signal
import subprocess
import sys

import pytest

from qcontrol.cli import main

#: 48 (case, method) designs, tens of seconds in all: long enough to be interrupted mid-way
SLOW_SCENARIO = """version: 1
name: slow_sweep
plant: {preset: thesis}
task: {kind: saccade, start_level: 0, target_level: {from: 1, to: 16}}
methods:
  - {name: msdsvs, label: a, objective: min_switches, levels: actuator}
  - {name: msdsvs, label: b, objective: min_time, levels: actuator}
  - {name: msdsvs, label: c, objective: min_time, levels: pair}
"""


def _interrupt_after_first_design(args: list[str]) -> tuple[int, str, str]:
    """Run ``qcontrol ARGS`` as the console script does, send SIGINT once the first design
    is reported on stderr (the run is working), return (status, stdout, rest of stderr)."""
    proc = subprocess.Popen(
        [sys.executable, "-c", "import sys; from qcontrol.cli import main; sys.exit(main())", *args],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        first = proc.stderr.readline()
        assert first.startswith("[1/48] "), first + proc.stderr.read()
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=120)
    finally:
        proc.kill()
    return proc.returncode, out, err


@pytest.mark.slow
@pytest.mark.parametrize("command", ["compare", "design"])
def test_ctrl_c_during_a_long_run_exits_130_with_one_line(tmp_path, command):
    scenario = tmp_path / "slow.yaml"
    scenario.write_text(SLOW_SCENARIO, encoding="utf-8")
    out_dir = tmp_path / "out"
    args = [command, str(scenario)] + (["-o", str(out_dir)] if command == "design" else [])
    status, out, err = _interrupt_after_first_design(args)
    assert status == 130
    lines = [line for line in err.splitlines() if not line.startswith("[")]  # progress lines
    assert lines == ["qcontrol: interrupted"], err
    assert "Traceback" not in err and out == ""  # no table printed halfway
    assert not out_dir.exists() or not any(out_dir.iterdir())  # nothing written at all


def test_ctrl_c_while_the_parser_is_built_is_one_line(monkeypatch, capsys):
    import qcontrol.cli.app as app

    def interrupted(*args):
        raise KeyboardInterrupt

    monkeypatch.setattr(app, "_parser", interrupted)  # as if Ctrl-C hit while importing/building
    assert main(["compare", "x.yaml"]) == 130
    assert capsys.readouterr().err == "qcontrol: interrupted\n"


def test_ctrl_c_while_outputs_are_written_leaves_no_partial_file(tmp_path, monkeypatch):
    from pathlib import Path

    import qcontrol as qc
    from qcontrol.scenario import parse_scenario
    from qcontrol.scenario.outputs import write_outputs

    result = qc.run_scenario(parse_scenario(
        "{version: 1, plant: {preset: thesis}, task: {kind: saccade, target_level: 2}, methods: [step]}"))
    real = Path.write_text

    def half_then_interrupted(self, text, *args, **kwargs):
        real(self, text[: len(text) // 2], *args, **kwargs)
        raise KeyboardInterrupt  # Ctrl-C in the middle of the first file

    monkeypatch.setattr(Path, "write_text", half_then_interrupted)
    with pytest.raises(KeyboardInterrupt):
        write_outputs(result, tmp_path)
    assert list(tmp_path.iterdir()) == []
    monkeypatch.setattr(Path, "write_text", real)
    written = write_outputs(result, tmp_path)
    assert sorted(p.name for p in written) == sorted(p.name for p in tmp_path.iterdir())
    assert qc.Timeline.from_json(written[0].read_text(encoding="utf-8")) == result.results[0].command


def _half_then_interrupted(real):
    def write(self, text, *args, **kwargs):
        real(self, text[: len(text) // 2], *args, **kwargs)
        raise KeyboardInterrupt

    return write


@pytest.mark.parametrize("command", ["export", "simulate"])
def test_ctrl_c_while_a_cli_output_is_written_leaves_no_partial_file(tmp_path, monkeypatch, capsys,
                                                                      command):
    from pathlib import Path

    import numpy as np

    import qcontrol as qc

    timeline = tmp_path / "tl.json"
    timeline.write_text(qc.saccade(qc.Plant.thesis(), 0, 4).to_json(), encoding="utf-8")
    out = tmp_path / "out.csv"
    if command == "export":
        monkeypatch.setattr(Path, "write_text", _half_then_interrupted(Path.write_text))
        args = ["export", str(timeline), "-o", str(out)]
    else:
        real = np.savetxt

        def half_savetxt(path, data, **kwargs):
            real(path, data[: len(data) // 2], **kwargs)
            raise KeyboardInterrupt

        monkeypatch.setattr(np, "savetxt", half_savetxt)
        args = ["simulate", str(timeline), "--csv", str(out)]
    assert main(args) == 130
    assert capsys.readouterr().err.splitlines()[-1] == "qcontrol: interrupted"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["tl.json"]  # no out.csv, no partial
