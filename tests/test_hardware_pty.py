"""The adapter and ``qcontrol send`` against the emulator in a separate process, over real
pseudo-terminals (``os.openpty``).  Every wait is bounded; execution is in simulated time."""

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

from qcontrol.cli import main
from qcontrol.export import build_table, read_table
from qcontrol.hardware import Adapter, DeviceRefused, DeviceState, FaultyPort, FdPort, LinkLost, LinkTimeout
from qcontrol.hardware.protocol import FrameDecoder, MsgType, NakCode

pytestmark = pytest.mark.skipif(not hasattr(os, "openpty"), reason="needs POSIX pseudo-terminals")

EMULATOR = [sys.executable, "-m", "qcontrol.hardware.emulator"]
LINK = dict(timeout=0.5, retries=3)


def _first_line(proc: subprocess.Popen, timeout: float = 60.0) -> str:
    ready, _, _ = select.select([proc.stdout], [], [], timeout)
    if not ready:
        proc.kill()
        raise AssertionError(f"emulator did not start within {timeout} s")
    line = proc.stdout.readline().decode()
    assert line, f"emulator exited: {proc.stderr.read().decode() if proc.stderr else ''}"
    return line.strip()


def _stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=10)


class EmulatorOnPty:
    """``python -m qcontrol.hardware.emulator --port pty``: it owns the pty, prints the path."""

    def __init__(self, tmp_path, *extra: str) -> None:
        self.report = tmp_path / f"report-{time.monotonic_ns()}.json"
        self.proc = subprocess.Popen([*EMULATOR, "--port", "pty", "--report", str(self.report), *extra],
                                     stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
        self.path = _first_line(self.proc).rsplit(" ", 1)[-1]
        assert self.path.startswith("/dev/")

    def reports(self) -> list[dict]:
        return json.loads(self.report.read_text()) if self.report.exists() else []

    def close(self) -> None:
        _stop(self.proc)


@pytest.fixture
def emulator(tmp_path):
    emu = EmulatorOnPty(tmp_path, "--device-id", "7")
    yield emu
    emu.close()


@pytest.mark.parametrize("make", [saccade_timeline, pursuit_timeline, lambda: designed_timeline("saccade"),
                                  lambda: designed_timeline("pursuit")],
                         ids=["saccade", "pursuit", "qc.saccade", "qc.pursuit"])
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
    table = read_table(exported)
    (report,) = emulator.reports()
    assert report["transitions"] == [[t, a, u, s, lv] for t, _, a, u, s, lv in table.rows()]
    assert report["final_level"] == table.final_level
    # the exported file itself can be sent too
    assert main(["send", str(exported), "--port", emulator.path, "--stop-first"]) == 0
    assert len(emulator.reports()) == 2 and emulator.reports()[1]["transitions"] == report["transitions"]


def test_send_errors_are_one_line(emulator, tmp_path, capsys):
    timeline = tmp_path / "tl.json"
    timeline.write_text(saccade_timeline().to_json())
    assert main(["send", str(timeline), "--port", emulator.path, "--device-id", "8"]) == 2
    assert capsys.readouterr().err.strip() == \
        "qcontrol: error: wrong device: expected id 8, found id 7 (qcontrol PZT driver emulator)"
    assert main(["send", str(timeline), "--port", "/dev/does-not-exist"]) == 2
    assert "cannot open port '/dev/does-not-exist'" in capsys.readouterr().err
    assert emulator.reports() == []


def test_pyserial_adapter_faults_and_recovery_over_the_pty(emulator):
    table = build_table(pursuit_timeline(), policy="fifo")
    # corrupted bytes on every CHUNK: a clear error, nothing executed
    with Adapter.open(emulator.path, **LINK) as host:
        host.port = FaultyPort(host.port, lambda i, f: "corrupt" if FrameDecoder().feed(f)[0].type == 3
                               else "pass")
        with pytest.raises(LinkTimeout, match="no reply to CHUNK"):
            host.upload(table)
        host.port = host.port.port
        status = host.status()
        assert status.state == DeviceState.RECEIVING and status.runs == 0 and status.frame_errors == 4
    # dropped and duplicated frames: recovered, executed exactly once
    plan = {1: "drop", 2: "duplicate", 3: "corrupt"}
    with Adapter.open(emulator.path, **LINK) as host:
        host.port = FaultyPort(host.port, lambda i, f: plan.get(i, "pass"))
        report = host.run(table)
        assert report.matches_table and host.retransmissions >= 2 and report.status.runs == 1
    assert len(emulator.reports()) == 1


def test_device_unplugged_mid_upload_then_replugged(tmp_path):
    table = build_table(pursuit_timeline(), policy="fifo")
    first = EmulatorOnPty(tmp_path)
    try:
        with Adapter.open(first.path, **LINK) as host:
            host.port = FaultyPort(host.port, lambda i, f: (first.proc.kill(), first.proc.wait(10), "drop")[2]
                                   if i == 3 else "pass")
            with pytest.raises(LinkLost):
                host.upload(table)
        assert first.reports() == []  # the device died holding half a table: nothing ran
    finally:
        first.close()
    second = EmulatorOnPty(tmp_path)
    try:
        with Adapter.open(second.path, **LINK) as host:
            assert host.run(table).matches_table
    finally:
        second.close()


def test_timeout_when_the_device_hangs_and_recovery(emulator):
    table = build_table(saccade_timeline())
    with Adapter.open(emulator.path, timeout=0.2, retries=1) as host:
        host.identify()
        emulator.proc.send_signal(signal.SIGSTOP)
        try:
            with pytest.raises(LinkTimeout, match=r"no reply to BEGIN .* 2 attempt\(s\) of 0.2 s"):
                host.upload(table)
        finally:
            emulator.proc.send_signal(signal.SIGCONT)
        host.timeout = 2.0
        host.stop()  # answered; the stale BEGIN replies are ignored by sequence number
        assert host.run(table).matches_table


def test_host_hang_up_and_watchdog_switch_everything_off(tmp_path):
    table = build_table(pursuit_timeline(), policy="fifo")
    emu = EmulatorOnPty(tmp_path, "--watchdog", "0.3", "--speed", "0.05")
    try:
        with Adapter.open(emu.path, **LINK) as host:  # slow run, then the host closes the port
            host.upload(table)
            host.arm()
            host.start()
            assert host.status().state == DeviceState.RUNNING
        with Adapter.open(emu.path, **LINK) as host:
            status = host.status()
            assert status.state == DeviceState.IDLE and status.masks == (0, 0) and status.level == 0
            assert status.last_error == NakCode.LINK_LOST
            host.request(MsgType.BEGIN, table.header_bytes())  # an upload, then silence
            time.sleep(1.0)
            with pytest.raises(DeviceRefused, match="BAD_STATE"):  # the watchdog discarded it
                host.request(MsgType.VERIFY, table.checksum().to_bytes(4, "little"))
    finally:
        emu.close()
    assert emu.reports() == []


def test_emulator_on_a_test_owned_openpty_through_qcontrol_emulate(tmp_path):
    master, slave = os.openpty()
    tty.setraw(slave)
    path = os.ttyname(slave)
    cli = "import sys; from qcontrol.cli import main; sys.exit(main(sys.argv[1:]))"
    proc = subprocess.Popen([sys.executable, "-c", cli, "emulate", "--port", path],
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
    try:
        assert "serving" in _first_line(proc)
        os.close(slave)
        with Adapter(FdPort(master), **LINK) as host:
            report = host.run(build_table(saccade_timeline()))
        assert report.matches_table and report.simulation["final_level"] == 4
        assert proc.wait(timeout=20) == 0  # our close was a hang-up: the emulator left
    finally:
        _stop(proc)
