"""The review of the hardened link (issue 10 follow-up): one test per remaining defect,
in-process and deterministic (fake clocks, injected slow writers), each failing before its fix."""

from __future__ import annotations

import time

import pytest
from test_export_timelines import pursuit_timeline

import qcontrol as qc
from qcontrol.export import build_table
from qcontrol.hardware import Adapter, Emulator, LoopbackPort, SessionTakenOver
from qcontrol.hardware.protocol import FrameDecoder, MsgType

LINK = dict(timeout_s=0.05, retries=3)


class FakeClock:
    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


class TakenOverAt(LoopbackPort):
    """Another host OPENs the emulator right after this host's first frame of type ``when``;
    every frame this host sends is recorded (type names)."""

    def __init__(self, emulator: Emulator, when: MsgType) -> None:
        super().__init__(emulator)
        self.when, self.sent, self.second = when, [], None

    def write(self, data: bytes) -> int:
        kinds = [f.type for f in FrameDecoder().feed(data) if hasattr(f, "type")]
        self.sent += [MsgType(k).name for k in kinds]
        written = super().write(data)
        if self.second is None and self.when in kinds:
            self.second = Adapter(LoopbackPort(self.target), host_name="the second host", **LINK)
            self.second.status()  # its OPEN switches everything OFF and ends our session
        return written


@pytest.mark.parametrize(("window", "when"), [(4, MsgType.CHUNK), (1, MsgType.CHUNK), (1, MsgType.START)])
def test_a_takeover_is_session_taken_over_on_every_path_and_no_stop_goes_into_the_new_session(window, when):
    """The windowed upload mapped BAD_SESSION to DeviceRefused: the safety STOP then went out with the
    dead token and a false "STOP failed, units may still be ON" was printed."""
    table = build_table(pursuit_timeline(), policy="fifo")  # 39 rows: several CHUNKs of 8 rows
    emulator = Emulator(speed=1.0, clock=FakeClock())  # the run (if it starts) holds units ON
    port = TakenOverAt(emulator, when)
    host = Adapter(port, window=window, **LINK) if window > 1 else Adapter(port, **LINK)
    with pytest.raises(SessionTakenOver, match="opened by 'the second host'") as caught:
        host.run(table)
    assert caught.value.safety_outcome.startswith("STOP not sent: another host's session owns the device")
    after = port.sent[port.sent.index(when.name):]
    assert "STOP" not in after  # nothing into the second host's session
    assert emulator.device.session == 2 and emulator.device.state.name == "IDLE" and emulator.device.level == 0
    port.second.close()


# ---------------------------------------------------------------------- the watchdog's heartbeat
class Recorder(LoopbackPort):
    """A loopback that keeps every frame the host sent (to replay it later)."""

    def __init__(self, emulator: Emulator) -> None:
        super().__init__(emulator)
        self.frames: list[bytes] = []

    def write(self, data: bytes) -> int:
        self.frames += [part + b"\x00" for part in data.split(b"\x00") if part]
        return super().write(data)


class ScriptedPort:
    """What the emulator's serve loop reads: ``script(i)`` bytes on the ``i``-th read, each read
    stepping the fake clock by ``step_s``; replies are written nowhere (the host never reads)."""

    def __init__(self, clock: FakeClock, script, step_s: float = 0.05) -> None:
        self.clock, self.script, self.step_s, self.reads = clock, script, step_s, 0
        self.write_timeout = None
        self.in_waiting = 0

    def read(self, size: int) -> bytes:
        self.clock.now += self.step_s
        self.reads += 1
        return self.script(self.reads)

    def write(self, data: bytes) -> int:
        return len(data)


@pytest.mark.parametrize("kind", ["replayed", "stale", "anonymous", "garbage", "new"])
def test_only_valid_new_frames_of_the_session_feed_the_watchdog(kind):
    """A replayed last frame (answered from the reply cache), a stale one, an anonymous STATUS and
    garbage, sent every 0.1 s, must not keep units ON: the 2 s watchdog switches them OFF at most
    one loop step after 2 s.  A new valid frame of the session (control) does keep them ON."""
    from qcontrol.hardware.protocol import encode_frame

    clock = FakeClock()
    emulator = Emulator(clock=clock)
    port = Recorder(emulator)
    host = Adapter(port, **LINK)
    host.run(build_table(qc.Timeline(times=[0.0, 0.01], deltas=[2, 2])))  # ends holding level 4
    host.status()
    assert emulator.device.level == 4 and emulator.device.busy()
    seq = [host._seq]
    frames = {"replayed": lambda: port.frames[-1], "stale": lambda: port.frames[-3],
              "anonymous": lambda: encode_frame(MsgType.STATUS, 7),
              "garbage": lambda: b"\x01\x02\x03\x00"}

    def new_frame() -> bytes:
        seq[0] += 1
        return encode_frame(MsgType.STATUS, seq[0], token=host.token)

    make = frames.get(kind, new_frame)
    messages: list[str] = []
    emulator._on_message = messages.append
    scripted = ScriptedPort(clock, lambda i: make() if i % 2 == 0 else b"")
    emulator.serve(scripted, watchdog_s=2.0, max_seconds=5.0)
    watchdog = [m for m in messages if m.startswith("watchdog:")]
    if kind == "new":
        assert not watchdog and emulator.device.level == 4
    else:
        (line,) = watchdog
        assert emulator.device.level == 0 and float(line.split("last one ")[1].split(" s")[0]) <= 2.05 + 1e-9


# ---------------------------------------------------------------------- a failed simulation
def test_send_says_the_simulation_failed_instead_of_a_keyerror(monkeypatch, tmp_path, capsys):
    """A report whose simulation failed has no "plant": ``qcontrol send`` crashed with KeyError
    'plant' in _plant_note after a run that worked.  It prints the run and says the simulation failed."""
    from qcontrol.cli import main
    from qcontrol.hardware import emulator as emulator_module

    def broken(*args, **kwargs):
        raise OverflowError("Maximum allowed size exceeded")

    monkeypatch.setattr(emulator_module, "simulate_executed", broken)
    emulator = Emulator()
    monkeypatch.setattr(Adapter, "open", classmethod(
        lambda cls, url, baudrate=115200, **options: cls(LoopbackPort(emulator), **options)))
    path = tmp_path / "tl.json"
    path.write_text(qc.Timeline(times=[0.0, 0.01], deltas=[1, 1], plant=qc.Plant.thesis()).to_json())
    assert main(["send", str(path), "--port", "emulated"]) == 0
    out = capsys.readouterr()
    assert "executed transitions equal the table" in out.out and out.err == ""
    assert ("simulated response: none (the device's simulation of this run failed: OverflowError: Maximum "
            "allowed size exceeded)") in out.out
    assert emulator.reports[-1]["simulation_error"].startswith("OverflowError")


def _lags(fn: float) -> list[float | None]:
    """No lag, and the fastest and slowest lag the ranges allow at ``fn``."""
    low, high = qc.plant.TIME_CONSTANT_RANGE_S
    return [None, *(min(max(periods / fn, low), high) for periods in qc.plant.TIME_CONSTANT_PERIODS)]


CORNERS = [(fn, zeta, psi, tau) for fn in qc.plant.FREQUENCY_RANGE_HZ for zeta in qc.plant.DAMPING_RANGE
           for psi in qc.plant.DEGREES_PER_LEVEL_RANGE for tau in _lags(fn)]


@pytest.mark.parametrize(("fn", "zeta", "psi", "tau"), CORNERS)
def test_every_plant_the_ranges_allow_simulates_in_the_emulator(fn, zeta, psi, tau):
    """The corners of Plant's parameter ranges: the emulator's report is finite (no overflow, no
    invalid value) and its dense metrics are computed only for a bounded number of periods."""
    import numpy as np

    from qcontrol.hardware.emulator import METRICS_CYCLES, simulate_executed

    plant = qc.Plant(fn, zeta, degrees_per_level=psi, time_constant_s=tau, min_level=-16,
                     large_stroke_frequency_hz=fn)
    rows = [(0, 0, 1, 1, 1), (0, 0, 2, 1, 2), (3000, 0, 3, 1, 3), (3000, 0, 2, 0, 2)]
    with np.errstate(over="raise", invalid="raise", divide="raise"):
        report = simulate_executed(plant, rows, tick_s=1e-5, initial_level=0)
    angles = np.asarray(report["samples"]["angle_deg"])
    assert angles.size <= 2001 and np.all(np.isfinite(angles)) and np.isfinite(report["residual_levels"])
    if report["overshoot"] is None:
        assert "overshoot and settling not computed" in report["metrics_note"]
        assert f"{METRICS_CYCLES:g} cycles" in report["metrics_note"]
    else:
        assert np.isfinite(report["overshoot"]) and np.isfinite(report["settling_time_s"])


# ---------------------------------------------------------------------- reports: off the lock, bounded
def test_a_read_of_the_report_answers_while_the_report_file_is_being_written(monkeypatch, tmp_path):
    """The worker held the emulator's lock while serialising and writing every report ever made;
    READ resource 1 (the I/O thread) took the same lock, so a READ waited behind the write (and
    with it the serve loop, the watchdog and STOP).  Injected: a report writer that blocks until
    released (at most 10 s).  The READ must answer while it is still blocked."""
    import json
    import os
    import threading

    from qcontrol.hardware import emulator as emulator_module
    from qcontrol.hardware.protocol import RESOURCE_SIMULATION

    release, writing, done = threading.Event(), threading.Event(), threading.Event()
    real_replace = os.replace

    def slow_replace(src, dst, *args, **kwargs):  # the report file's atomic rename: a slow disk
        if str(dst).endswith("report.json"):
            writing.set()
            release.wait(10.0)
            done.set()
        return real_replace(src, dst, *args, **kwargs)

    monkeypatch.setattr(emulator_module.os, "replace", slow_replace)
    emulator = Emulator(report_path=tmp_path / "report.json")
    with Adapter(LoopbackPort(emulator), **LINK) as host:
        host.upload(build_table(qc.Timeline(times=[0.0, 0.01], deltas=[1, 1])))
        host.arm()
        host.start()
        assert writing.wait(10.0)
        blob = host.read_resource(RESOURCE_SIMULATION)  # the I/O thread's READ
        answered_while_blocked = not done.is_set()
        host.stop()  # and STOP is answered too
        stopped_while_blocked = not done.is_set()
        release.set()
    assert emulator.wait_for_reports(10.0)
    assert answered_while_blocked and stopped_while_blocked
    assert json.loads(blob) == {"pending": True, "runs_pending": 1}  # the report is coming


def test_reports_in_memory_are_bounded_the_file_has_every_run_and_run_numbers_never_repeat(
        monkeypatch, tmp_path):
    """Every run, completed or cut short, gets the next number (two consecutive cut-short runs were
    both "run 1"); the printed lines agree with the report (rows run of the table, safety OFF rows
    said separately); memory keeps the last REPORT_HISTORY reports, the --report file all of them."""
    import json

    from qcontrol.hardware import emulator as emulator_module

    monkeypatch.setattr(emulator_module, "REPORT_HISTORY", 3)
    clock = FakeClock()
    messages: list[str] = []
    emulator = Emulator(speed=1.0, clock=clock, on_message=messages.append,
                        report_path=tmp_path / "report.json")
    table = build_table(pursuit_timeline(), policy="fifo")
    with Adapter(LoopbackPort(emulator), **LINK) as host:
        for i in range(5):
            host.upload(table)
            host.arm()
            host.start()
            if i in (0, 1, 3):  # cut short by STOP, twice in a row, then once more
                clock.now += 0.2
                host.status()
                host.stop()
            else:
                clock.now += 1.0
                host.wait(timeout_s=5.0)
                host.stop()
            assert emulator.wait_for_reports(10.0)
            clock.now += 2.0  # past the log's rate limit: every STOP line printed
    runs = json.loads((tmp_path / "report.json").read_text())
    assert [r["run"] for r in runs] == [1, 2, 3, 4, 5]
    assert [r["completed"] for r in runs] == [False, False, True, False, True]
    assert [r["run"] for r in emulator.reports] == [3, 4, 5]
    cut = runs[3]
    assert (f"run 4 cut short by STOP after {cut['rows_run']} of {table.n_rows} rows: all units OFF"
            in messages)
    reported = (f"run 4 (cut short by STOP) reported: {cut['rows_run']} of {table.n_rows} rows run "
                f"+ {len(cut['safety_off_rows'])} safety OFF row(s), final level 0")
    assert any(m.startswith(reported) for m in messages)
    assert any(m.startswith(f"run 3 complete: {table.n_rows} transitions, final level") for m in messages)


# ---------------------------------------------------------------------- a STOP flood
def test_a_stop_flood_is_printed_as_one_line_per_second():
    """45 973 STOP lines in one second (each printed with flush) could block the serve loop on a slow
    terminal: repeated lines of one kind are printed once per second, the rest counted."""
    from qcontrol.hardware.protocol import encode_frame

    clock = FakeClock()
    messages: list[str] = []
    emulator = Emulator(clock=clock, on_message=messages.append)
    bursts = {1: range(1, 2001), 30: range(2001, 4001)}  # 2000 STOPs at t = 0.05 s, 2000 more at 1.5 s
    scripted = ScriptedPort(clock, lambda i: b"".join(encode_frame(MsgType.STOP, s) for s in bursts.get(i, ())))
    emulator.serve(scripted, watchdog_s=2.0, max_seconds=3.0)
    stop_lines = [m for m in messages if m.startswith("STOP")]
    assert stop_lines == [
        "STOP: all units OFF (the device was IDLE at level 0)",
        "STOP x 1999 more in the last second (the last: STOP: all units OFF (the device was IDLE at level 0))",
        "STOP: all units OFF (the device was IDLE at level 0)",
        "STOP x 1999 more in the last second (the last: STOP: all units OFF (the device was IDLE at level 0))",
    ]


# ---------------------------------------------------------------------- promises that had no test
def test_read_of_the_report_says_pending_while_the_simulation_runs(monkeypatch):
    import json
    import threading

    from qcontrol.hardware import emulator as emulator_module
    from qcontrol.hardware.protocol import RESOURCE_SIMULATION

    release, running = threading.Event(), threading.Event()
    real = emulator_module.simulate_executed

    def slow(*args, **kwargs):
        running.set()
        release.wait(10.0)
        return real(*args, **kwargs)

    monkeypatch.setattr(emulator_module, "simulate_executed", slow)
    emulator = Emulator()
    with Adapter(LoopbackPort(emulator), **LINK) as host:
        host.upload(build_table(qc.Timeline(times=[0.0, 0.01], deltas=[1, 1])))
        host.arm()
        host.start()
        assert running.wait(10.0)
        pending = json.loads(host.read_resource(RESOURCE_SIMULATION))
        assert host.simulation_report(wait_s=0.05) is None  # the host polls, then gives up without waiting
        release.set()
        report = host.simulation_report(wait_s=10.0)
    assert pending == {"pending": True, "runs_pending": 1}
    assert report["final_level"] == 2 and report["run"] == 1 and "samples" not in report


@pytest.mark.parametrize(("plant", "end_s", "why"), [
    (qc.Plant.thesis(), 100.0, "lasts"),                               # beyond 60 s
    (qc.Plant.second_order(1e4, 1e-3), 0.01, "cycles"),               # 0.13 s, but 1300 periods of 10 kHz
])
def test_the_report_leaves_out_dense_metrics_beyond_60_s_or_1000_periods_and_says_so(plant, end_s, why):
    from qcontrol.hardware.emulator import METRICS_CYCLES, METRICS_SPAN_S, simulate_executed

    rows = [(0, 0, 1, 1, 1), (round(end_s / 1e-5), 0, 2, 1, 2)]
    report = simulate_executed(plant, rows, tick_s=1e-5, initial_level=0)
    assert report["overshoot"] is None and report["settling_time_s"] is None
    note = report["metrics_note"]
    assert note.startswith("overshoot and settling not computed: the response lasts ") and why in note
    assert f"more than {METRICS_SPAN_S:g} s or {METRICS_CYCLES:g} cycles" in note
    short = simulate_executed(qc.Plant.thesis(), [(0, 0, 1, 1, 1), (1000, 0, 2, 1, 2)], tick_s=1e-5,
                              initial_level=0)
    assert short["metrics_note"] == "" and 0 < short["overshoot"] < 1 and short["settling_time_s"] > 0


# ---------------------------------------------------------------------- the CLI
class InterruptedDuringRun(Recorder):
    """Ctrl-C arrives while the host polls STATUS during the run (the first STATUS after START)."""

    def write(self, data: bytes) -> int:
        kinds = [f.type for f in FrameDecoder().feed(data) if hasattr(f, "type")]
        started = any(FrameDecoder().feed(f)[0].type == MsgType.START for f in self.frames)
        if MsgType.STATUS in kinds and started:
            if not getattr(self, "interrupted", False):
                self.interrupted = True
                raise KeyboardInterrupt
        return super().write(data)


def test_ctrl_c_during_send_is_one_line_exit_130_and_the_safety_stop_is_said(monkeypatch, tmp_path, capsys):
    from qcontrol.cli import main

    emulator = Emulator(speed=1.0, clock=FakeClock())  # the run holds units ON until STOP
    port = InterruptedDuringRun(emulator)
    monkeypatch.setattr(Adapter, "open", classmethod(
        lambda cls, url, baudrate=115200, **options: cls(port, **options)))
    path = tmp_path / "tl.json"
    path.write_text(pursuit_timeline().to_json())
    assert main(["send", str(path), "--port", "emulated"]) == 130
    err = capsys.readouterr().err.splitlines()
    assert err == ["qcontrol: interrupted", "qcontrol: safety: STOP sent after the error: every unit is OFF"]
    assert emulator.device.level == 0 and emulator.device.state.name == "IDLE"


def test_link_test_checks_the_rows_against_the_capacity_before_timing_pings(monkeypatch, capsys):
    from qcontrol.cli import main
    from qcontrol.hardware import DeviceConfig

    emulator = Emulator(DeviceConfig(max_rows=100))
    port = Recorder(emulator)
    monkeypatch.setattr(Adapter, "open", classmethod(
        lambda cls, url, baudrate=115200, **options: cls(port, **options)))
    assert main(["link-test", "--port", "emulated", "--rows", "256", "--pings", "50"]) == 2
    out = capsys.readouterr()
    assert out.err == ("qcontrol: error: --rows=256 exceeds the device's capacity of 100 rows (device 1): "
                       "give --rows 100 or fewer\n") and "round trip" not in out.out
    kinds = [MsgType(FrameDecoder().feed(f)[0].type).name for f in port.frames if f != b"\x00"]
    assert "STATUS" not in kinds and "BEGIN" not in kinds


def test_the_emulators_lines_never_wait_for_a_blocked_stdout():
    """``qcontrol emulate`` printed every event line with flush on the serve loop's thread: a terminal
    or pipe that does not keep up held the loop (and the watchdog).  Injected: a stdout whose write
    blocks until released (at most 10 s); 5000 lines are handed over while it is still blocked."""
    import threading

    from qcontrol.cli.emulate import LinePrinter

    class Blocked:
        def __init__(self) -> None:
            self.release, self.lines = threading.Event(), []

        def write(self, text: str) -> int:
            self.release.wait(10.0)
            self.lines.append(text)
            return len(text)

        def flush(self) -> None:
            pass

    out = Blocked()
    printer = LinePrinter(out, limit=100)
    for i in range(5000):
        printer(f"STOP: all units OFF (#{i})")
    handed_over_while_blocked = not out.release.is_set()
    out.release.set()
    deadline = time.monotonic() + 10.0
    while "".join(out.lines).count("\n") < 101 and time.monotonic() < deadline:  # the queue drains
        time.sleep(0.01)
    printer("session 2: all units OFF")
    printer.close()
    text = "".join(out.lines).splitlines()
    assert handed_over_while_blocked and printer.dropped >= 5000 - 101
    assert text[0] == "STOP: all units OFF (#0)" and text[-1] == "session 2: all units OFF"
    notes = [line for line in text if line.endswith(" event line(s) dropped: stdout did not keep up)")]
    assert sum(int(note[1:].split()[0]) for note in notes) == printer.dropped  # every dropped line said
    assert len(text) == 5000 - printer.dropped + len(notes) + 1
