"""``qcontrol emulate`` and ``qcontrol send`` options: every bad value is one line naming the
option and its range, before any port is opened (no pty needed here)."""

from __future__ import annotations

import pytest
from test_export_timelines import saccade_timeline

import qcontrol as qc
from qcontrol.cli import main

NO_PORT = "/dev/qcontrol-no-such-port"  # validation must come before any attempt to open it
WHOLE_NS = "whole number of nanoseconds in [1, 4294967295]"


@pytest.mark.parametrize(("options", "message"), [
    (["--tick", "0.2ns"], f"--tick='0.2ns' must be a {WHOLE_NS} (it is 0.2 ns)"),  # was a ZeroDivisionError
    (["--tick", "1.5ns"], f"--tick='1.5ns' must be a {WHOLE_NS} (it is 1.5 ns)"),  # was rounded to 2 ns
    (["--tick", "5s"], f"--tick='5s' must be a {WHOLE_NS} (it is 5e+09 ns)"),
    (["--watchdog", "-1"], "--watchdog='-1' must be a positive, finite number of seconds, or 'off'"),
    (["--watchdog", "nan"], "--watchdog='nan' must be a positive, finite number of seconds, or 'off'"),
    (["--watchdog", "soon"], "--watchdog='soon' must be a number of seconds > 0, or 'off'"),
    (["--speed", "0"], "--speed=0.0 must be > 0 simulated seconds per wall second (inf: at once)"),
    (["--speed", "nan"], "--speed=nan must be > 0 simulated seconds per wall second (inf: at once)"),
    (["--capacity", "-1"], "--capacity=-1 must be an integer in [0, 4294967295]"),
    (["--device-id", "-1"], "--device-id=-1 must be an integer in [0, 4294967295]"),
    (["--max-payload", "12"], "--max-payload=12 must be an integer in [24, 244]"),
    (["--max-payload", "245"], "--max-payload=245 must be an integer in [24, 244]"),
    (["--trigger-after", "-1"], "--trigger-after=-1.0 must be a number of seconds >= 0, finite"),
    (["--trigger-after", "inf"], "--trigger-after=inf must be a number of seconds >= 0, finite"),
    (["--max-seconds", "0"], "--max-seconds=0.0 must be a number of seconds > 0, finite"),
    (["--baud", "0"], "--baud=0 must be an integer in [1, 2147483647]"),
    (["--min-interval=-1ms"], "--min-interval='-1ms' must be a duration like"),
])
def test_emulate_options_are_checked_by_name(capsys, options, message):
    assert main(["emulate", "--port", NO_PORT, *options]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"qcontrol: error: {message}") and err.count("\n") == 1, err


def test_emulate_says_how_it_is_configured_and_rounds_only_the_interval_up(capsys):
    assert main(["emulate", "--port", "loop://", "--tick", "7us", "--watchdog", "off", "--max-seconds",
                 "0.05"]) == 0
    first, second = capsys.readouterr().out.splitlines()[:2]
    assert first == "qcontrol emulator (device id 1) serving loop://"  # the port first, as it always was
    assert second == ("device: tick 7us, minimum interval 0.903 ms (129 ticks; --min-interval 0.9ms rounded up "
                     "to whole ticks), capacity 4096 rows, max payload 244 bytes, watchdog off")
    assert main(["emulate", "--port", "loop://", "--tick", "2.5us", "--max-seconds", "0.05"]) == 0
    assert capsys.readouterr().out.splitlines()[1] == (
        "device: tick 2.5us, minimum interval 0.9 ms (360 ticks), capacity 4096 rows, max payload 244 bytes, "
        "watchdog 2 s")


def test_the_library_refuses_a_nan_watchdog():
    from qcontrol.hardware import Emulator
    from qcontrol.hardware.ports import open_port

    port = open_port("loop://")
    with pytest.raises(ValueError, match=r"watchdog_s=nan must be a positive, finite number of seconds"):
        Emulator().serve(port, watchdog_s=float("nan"), max_seconds=0.01)
    port.close()


@pytest.mark.parametrize(("options", "message"), [
    (["--run-timeout", "nan"], "--run-timeout=nan must be a positive, finite number of seconds"),
    (["--run-timeout", "-1"], "--run-timeout=-1.0 must be a positive, finite number of seconds"),
    (["--run-timeout", "inf"], "--run-timeout=inf must be a positive, finite number of seconds"),
    (["--trigger-timeout", "-1"], "--trigger-timeout=-1.0 must be a positive, finite number of seconds"),
    (["--timeout", "0"], "--timeout=0.0 must be a positive, finite number of seconds"),
    (["--baud", "0"], "--baud=0 must be an integer in [1, 2147483647]"),
    (["--retries", "-1"], "--retries=-1 must be an integer in [0, 1000]"),
    (["--device-id", "-2"], "--device-id=-2 must be an integer in [0, 4294967295]"),
])
def test_send_options_are_checked_by_name_before_the_port_is_opened(tmp_path, capsys, options, message):
    timeline = tmp_path / "tl.json"
    timeline.write_text(saccade_timeline().to_json())
    assert main(["send", str(timeline), "--port", NO_PORT, *options]) == 2
    assert capsys.readouterr().err == f"qcontrol: error: {message}\n"


def test_send_refuses_a_table_that_cannot_start_before_opening_the_port(tmp_path, capsys):
    step = tmp_path / "step.json"
    step.write_text(qc.Timeline.step(4, 8, plant=qc.Plant.thesis()).to_json())
    assert main(["send", str(step), "--port", NO_PORT]) == 2
    err = capsys.readouterr().err
    assert err.startswith("qcontrol: error: the table starts from level 4 (units ON 0xf/0x0) but the device "
                          "holds every unit OFF") and "--from-rest" in err and err.count("\n") == 1
    # an exported table file cannot take --from-rest: the timeline can
    table = tmp_path / "step.csv"
    assert main(["export", str(step), "-o", str(table)]) == 0
    capsys.readouterr()
    assert main(["send", str(table), "--port", NO_PORT, "--from-rest"]) == 2
    assert capsys.readouterr().err.startswith(f"qcontrol: error: --from-rest cannot be applied to {table}: it "
                                              "is already a switching table")


@pytest.mark.parametrize(("command", "options", "message"), [
    ("send", ["--window", "0"], "--window=0 must be an integer in [1, 16]"),
    ("send", ["--window", "17"], "--window=17 must be an integer in [1, 16]"),
    ("link-test", ["--window", "0"], "--window=0 must be an integer in [1, 16]"),
    ("link-test", ["--rows", "0"], "--rows=0 must be an integer in [1, 100000]"),
    ("link-test", ["--timeout", "nan"], "--timeout=nan must be a positive, finite number of seconds"),
])
def test_window_and_link_test_options_are_checked_before_the_port_is_opened(tmp_path, capsys, command, options,
                                                                            message):
    timeline = tmp_path / "tl.json"
    timeline.write_text(saccade_timeline().to_json())
    argv = [command, str(timeline)] if command == "send" else [command]
    assert main([*argv, "--port", NO_PORT, *options]) == 2
    assert capsys.readouterr().err == f"qcontrol: error: {message}\n"
