"""The adapter and ``qcontrol send`` against the emulator in a separate process, over real
pseudo-terminals (``os.openpty``).

Robust on a loaded machine: execution is in simulated time, and where the test needs the
emulator to have noticed something (a hang-up, the watchdog) it waits — with a bounded
deadline — for the line the emulator prints about it, instead of sleeping and hoping.
"""

from __future__ import annotations

import json
import os
import select
import signal
import subprocess
import sys
import time
import tty

import pytest
from test_export_timelines import designed_timeline, pursuit_timeline, saccade_timeline

import qcontrol as qc
from qcontrol.cli import main
from qcontrol.export import build_table, read_table
from qcontrol.hardware import (
    Adapter,
    DeviceRefused,
    DeviceState,
    FaultyPort,
    FdPort,
    LinkLost,
    LinkTimeout,
    RunAborted,
)
from qcontrol.hardware.protocol import FrameDecoder, MsgType, NakCode

pytestmark = pytest.mark.skipif(not hasattr(os, "openpty"), reason="needs POSIX pseudo-terminals")

EMULATOR = [sys.executable, "-m", "qcontrol.cli.emulate"]
LINK = dict(timeout_s=0.5, retries=3)
DEADLINE_S = 30.0  # generous, bounded: only a broken emulator takes that long


def _stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=10)


class EmulatorProcess:
    """An emulator subprocess whose stdout lines (its event log) the test can wait for."""

    def __init__(self, argv: list[str]) -> None:
        self.proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
        self._buffer = b""
        self.lines: list[str] = []

    def wait_for(self, text: str, timeout: float = DEADLINE_S) -> str:
        """The first not yet consumed stdout line containing ``text`` (AssertionError after ``timeout``)."""
        deadline = time.monotonic() + timeout
        fd = self.proc.stdout.fileno()
        while True:
            for i, line in enumerate(self.lines):
                if text in line:
                    del self.lines[: i + 1]
                    return line
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                raise AssertionError(f"the emulator did not print {text!r} within {timeout} s; "
                                     f"got {self.lines}")
            ready, _, _ = select.select([fd], [], [], remaining)
            if ready:
                data = os.read(fd, 65536)
                if not data:
                    raise AssertionError(f"the emulator exited (status {self.proc.poll()}) before {text!r}")
                self._buffer += data
                *complete, self._buffer = self._buffer.split(b"\n")
                self.lines += [x.decode() for x in complete]

    def close(self) -> None:
        _stop(self.proc)


class EmulatorOnPty(EmulatorProcess):
    """``python -m qcontrol.cli.emulate --port pty``: it owns the pty, prints the path."""

    def __init__(self, tmp_path, *extra: str) -> None:
        self.report = tmp_path / f"report-{time.monotonic_ns()}.json"
        super().__init__([*EMULATOR, "--port", "pty", "--report", str(self.report), *extra])
        self.path = self.wait_for("listening on").rsplit(" ", 1)[-1]
        assert self.path.startswith("/dev/")

    def reports(self) -> list[dict]:
        return json.loads(self.report.read_text()) if self.report.exists() else []

    def wait_for_reports(self, n: int, timeout: float = DEADLINE_S) -> None:
        """Until the report file holds ``n`` runs (bounded; the emulator simulates on a worker)."""
        deadline = time.monotonic() + timeout
        while True:
            try:
                if len(self.reports()) >= n:
                    return
            except ValueError:  # caught mid-write
                pass
            if time.monotonic() > deadline:
                raise AssertionError(f"the emulator reported {len(self.reports())} of {n} runs in {timeout} s")
            time.sleep(0.01)


@pytest.fixture
def emulator(tmp_path):
    emu = EmulatorOnPty(tmp_path, "--device-id", "7")
    yield emu
    emu.close()


@pytest.mark.parametrize("make", [  # one hand-made and one designed command in the default run
    saccade_timeline, pytest.param(pursuit_timeline, marks=pytest.mark.slow),
    pytest.param(lambda: designed_timeline("saccade"), marks=pytest.mark.slow),
    lambda: designed_timeline("pursuit")], ids=["saccade", "pursuit", "qc.saccade", "qc.pursuit"])
def test_qcontrol_send_runs_the_exported_table_end_to_end(emulator, tmp_path, capsys, make):
    timeline = tmp_path / "tl.json"
    timeline.write_text(make().to_json())
    exported = tmp_path / "table.csv"
    assert main(["export", str(timeline), "--policy", "fifo", "--tick", "10us", "-o", str(exported)]) == 0
    capsys.readouterr()
    assert main(["send", str(timeline), "--port", emulator.path, "--device-id", "7", "--policy", "fifo",
                 "--tick", "10us"]) == 0
    out = capsys.readouterr().out
    assert "executed transitions equal the table" in out and "simulated response" in out
    assert "session 1; the device was IDLE" in out and "plant from host" in out
    table = read_table(exported)
    (report,) = emulator.reports()
    assert report["transitions"] == [[t, a, u, s, lv] for t, _, a, u, s, lv in table.rows()]
    assert report["final_level"] == table.final_level
    assert report["plant"] == table.plant.for_move(table.initial_level, table.final_level).describe()
    # the exported file itself can be sent too (the new session switches the held level OFF first)
    assert main(["send", str(exported), "--port", emulator.path]) == 0
    assert len(emulator.reports()) == 2 and emulator.reports()[1]["transitions"] == report["transitions"]


def test_send_errors_are_one_line(emulator, tmp_path, capsys):
    timeline = tmp_path / "tl.json"
    timeline.write_text(saccade_timeline().to_json())
    assert main(["send", str(timeline), "--port", emulator.path, "--device-id", "8"]) == 2
    assert capsys.readouterr().err.strip() == \
        "qcontrol: error: wrong device: expected id 8, found id 7 (qcontrol PZT driver emulator)"
    assert main(["send", str(timeline), "--port", "/dev/does-not-exist"]) == 2
    assert "cannot open port '/dev/does-not-exist'" in capsys.readouterr().err
    exported = tmp_path / "t.json"
    assert main(["export", str(timeline), "-o", str(exported)]) == 0
    capsys.readouterr()
    assert main(["send", str(exported), "--port", emulator.path, "--policy", "fifo", "--tick", "1ms"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("qcontrol: error: --tick, --policy cannot be applied to ") and err.count("\n") == 1
    assert emulator.reports() == []


def test_pyserial_adapter_faults_and_recovery_over_the_pty(emulator):
    table = build_table(pursuit_timeline(), policy="fifo")
    # corrupted bytes on every CHUNK: a clear error, nothing executed, STOP discards the half upload
    with Adapter.open(emulator.path, **LINK) as host:
        host.identify()
        host.port = FaultyPort(host.port, lambda i, f: "corrupt" if FrameDecoder().feed(f)[0].type == 3
                               else "pass")
        with pytest.raises(LinkTimeout, match="no valid reply to CHUNK .*4 request.s. reported damaged"):
            host.run(table)
        host.port = host.port.port
        status = host.status()
        assert status.state == DeviceState.IDLE and status.runs == 0 and status.frame_errors == 4
    # dropped and duplicated frames: recovered, executed exactly once
    plan = {2: "drop", 3: "duplicate", 4: "corrupt"}
    with Adapter.open(emulator.path, **LINK) as host:
        host.port = FaultyPort(host.port, lambda i, f: plan.get(i, "pass"))
        report = host.run(table)
        assert report.matches_table and host.retransmissions >= 2 and report.status.runs == 1
    assert len(emulator.reports()) == 1


def test_the_same_device_recovers_after_an_unplug_mid_upload(emulator):
    """The host's side of the cable goes mid-upload (a real hang-up of the pty): the emulator
    switches everything OFF and drops the half table; the same process then runs the next one."""
    table = build_table(pursuit_timeline(), policy="fifo")
    host = Adapter.open(emulator.path, **LINK)

    def pull_the_cable(i: int, frame: bytes) -> str:
        if i == 3:  # OPEN, IDENTIFY, BEGIN went through; now the first CHUNK
            host.port.port.close()
            return "unplug"
        return "pass"

    host.port = FaultyPort(host.port, pull_the_cable)
    with pytest.raises(LinkLost):
        host.upload(table)
    emulator.wait_for("link lost")
    with Adapter.open(emulator.path, session=False, **LINK) as probe:
        status = probe.status()
        assert status.state == DeviceState.IDLE and status.rows_expected == 0 and status.runs == 0
    with Adapter.open(emulator.path, **LINK) as host:
        assert host.run(table).matches_table
    (report,) = emulator.reports()
    assert report["n_transitions"] == table.n_rows


def test_timeout_when_the_device_hangs_and_recovery(emulator):
    table = build_table(saccade_timeline())
    with Adapter.open(emulator.path, timeout_s=0.2, retries=1) as host:
        host.identify()
        emulator.proc.send_signal(signal.SIGSTOP)
        try:
            # the upload's first request (STATUS: which units the device holds) gets no answer
            with pytest.raises(LinkTimeout, match=r"no reply to STATUS .* 2 attempt\(s\) of 0.2 s"):
                host.upload(table)
        finally:
            emulator.proc.send_signal(signal.SIGCONT)
        host.timeout_s = 5.0
        host.stop()  # answered; the stale BEGIN replies are ignored by sequence number
        assert host.run(table).matches_table


def test_host_hang_up_switches_everything_off(tmp_path):
    """High 1, deterministically: the test waits for the emulator to report the hang-up
    before it reopens the port, so a loaded machine cannot hide the link loss."""
    table = build_table(pursuit_timeline(), policy="fifo")
    emu = EmulatorOnPty(tmp_path, "--speed", "0.05")  # 0.36 s of command takes 7 s
    try:
        with Adapter.open(emu.path, **LINK) as host:  # slow run, then the host closes the port
            host.upload(table)
            host.arm()
            host.start()
            assert host.status().state == DeviceState.RUNNING
        assert "all units OFF" in emu.wait_for("link lost")
        with Adapter.open(emu.path, session=False, **LINK) as probe:  # look before a session resets it
            status = probe.status()
            assert status.state == DeviceState.IDLE and status.masks == (0, 0) and status.level == 0
            assert status.last_error == NakCode.LINK_LOST
            info = probe.open_session()
            assert info.found_state == DeviceState.IDLE and info.found_error == NakCode.LINK_LOST
        emu.wait_for_reports(1)  # the cut-short run's report (simulated off the request path)
    finally:
        emu.close()
    (cut,) = emu.reports()  # the run the hang-up ended is reported, cut short
    assert not cut["completed"] and cut["ended_by"] == "link loss" and cut["rows_run"] < table.n_rows


@pytest.mark.slow
def test_watchdog_switches_everything_off_when_the_host_goes_silent(tmp_path):
    table = build_table(saccade_timeline())
    emu = EmulatorOnPty(tmp_path, "--watchdog", "0.3")
    try:
        with Adapter.open(emu.path, **LINK) as host:
            host.request(MsgType.BEGIN, table.header_bytes())  # an upload, then silence
            assert "watchdog: no valid frame for 0.3 s" in emu.wait_for("watchdog:")
            with pytest.raises(DeviceRefused, match="BAD_STATE"):  # the watchdog discarded it
                host.request(MsgType.VERIFY, table.checksum().to_bytes(4, "little"))
            # a finished run holds its level only while frames keep coming
            report = host.run(table)
            assert report.matches_table and host.status().level == 4
            emu.wait_for("watchdog:")
            status = host.status()
            assert status.level == 0 and status.masks == (0, 0) and status.last_error == NakCode.LINK_LOST
    finally:
        emu.close()


@pytest.mark.slow
def test_a_quick_replug_does_not_inherit_the_running_table(tmp_path):
    """The old host vanishes and a new one opens the port at once — the emulator may or may not
    have seen the hang-up; either way the new session starts with every unit OFF and no run."""
    table = build_table(pursuit_timeline(), policy="fifo")
    emu = EmulatorOnPty(tmp_path, "--speed", "0.05")
    try:
        old = Adapter.open(emu.path, **LINK)
        old.upload(table)
        old.arm()
        old.start()
        old.close()
        with Adapter.open(emu.path, **LINK) as host:
            status = host.status()
            assert host.session.found_state in (DeviceState.RUNNING, DeviceState.IDLE)
            assert status.state == DeviceState.IDLE and status.masks == (0, 0)
            with pytest.raises(RunAborted):  # nothing is running any more
                host.wait(timeout_s=1.0)
            assert host.run(build_table(saccade_timeline()), timeout_s=20.0).matches_table
        emu.wait_for_reports(2)  # the old run, cut short, is reported too
    finally:
        emu.close()
    # only the new session's run completed; the old one is reported cut short (by the hang-up or the OPEN)
    assert [(r["completed"], r["rows_run"] if r["completed"] else r["ended_by"] in ("link loss", "OPEN"))
            for r in emu.reports()] == [(False, True), (True, 8)]


@pytest.mark.slow
def test_emulator_on_a_test_owned_openpty_through_qcontrol_emulate(tmp_path):
    master, slave = os.openpty()
    tty.setraw(slave)
    path = os.ttyname(slave)
    cli = "import sys; from qcontrol.cli import main; sys.exit(main(sys.argv[1:]))"
    emu = EmulatorProcess([sys.executable, "-c", cli, "emulate", "--port", path, "--trigger-after", "0.2"])
    try:
        emu.wait_for("serving")
        os.close(slave)
        with Adapter(FdPort(master), **LINK) as host:
            report = host.run(build_table(saccade_timeline()), trigger="hardware")
        assert report.matches_table and report.simulation["final_level"] == 4
        assert emu.proc.wait(timeout=DEADLINE_S) == 0  # our close was a hang-up: the emulator left
    finally:
        emu.close()


def test_send_a_timeline_from_another_level_over_the_pty(emulator, tmp_path, capsys):
    """Refused before the port is opened (the session would start all OFF); with --from-rest the
    designed move from rest is prepended and the whole command runs as exported."""
    step = tmp_path / "step.json"
    step.write_text(qc.Timeline.step(4, 8, plant=qc.Plant.thesis()).to_json())
    assert main(["send", str(step), "--port", emulator.path]) == 2
    assert "but the device holds every unit OFF" in capsys.readouterr().err
    assert main(["send", str(step), "--port", emulator.path, "--from-rest"]) == 0
    out = capsys.readouterr().out
    assert "from rest: prepended qc.saccade (msdsvs, min_switches) 0 -> 4" in out
    assert "session 1;" in out  # the refused send never opened a session
    assert "levels 0 -> 8" in out and "executed transitions equal the table" in out
    exported = tmp_path / "step.csv"
    assert main(["export", str(step), "--from-rest", "-o", str(exported)]) == 0
    (report,) = emulator.reports()
    table = read_table(exported)
    assert report["transitions"] == [[t, a, u, s, lv] for t, _, a, u, s, lv in table.rows()]
    assert report["initial_level"] == 0 and report["final_level"] == 8
