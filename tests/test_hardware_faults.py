"""Issue 10: the attacks on the PZT link, one test per defect, in-process (deterministic).

Each test drives the public API (``Adapter``, ``Emulator``, ``Device.receive``) the way the
attack did (a man in the middle that delays, duplicates and drops frames; hostile resources;
a second host; a frozen device) and fails on the protocol-1 code: the pty versions of the
timing-dependent attacks are in ``tests/test_hardware_faults_pty.py``.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import threading
import time
import tty

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_export_timelines import pursuit_timeline, saccade_timeline

import qcontrol as qc
from qcontrol.cli import main
from qcontrol.cli.support import run_command
from qcontrol.export import build_table
from qcontrol.hardware import (
    Adapter,
    Device,
    DeviceRefused,
    DeviceState,
    Emulator,
    FdPort,
    HardwareError,
    LoopbackPort,
)
from qcontrol.hardware.protocol import RESOURCE_PLANT, FrameDecoder, MsgType, Nak, NakCode, encode_frame

LINK = dict(timeout_s=0.05, retries=3)
NO_PORT = "/dev/qcontrol-no-such-port"


class FakeClock:
    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def frame_type(frame: bytes) -> int:
    return FrameDecoder().feed(frame)[0].type


class MitmPort(LoopbackPort):
    """A man in the middle between the host and an in-process emulator.

    ``schedule(i, frame) -> (deliver_now, delays, lose_reply)`` for the host's ``i``-th frame:
    deliver it now or not, deliver a copy after each ``i + d``-th frame (``d`` in ``delays``;
    copies still due when the host closes the port arrive then), and lose the reply to the
    delivery made now.  ``after_each(emulator)`` runs after every delivery.
    """

    def __init__(self, emulator: Emulator, schedule, *, after_each=None) -> None:
        super().__init__(emulator)
        self.schedule, self.after_each = schedule, after_each
        self.index = 0
        self.late: list[tuple[int, bytes]] = []
        self._pending = bytearray()

    def _deliver(self, frame: bytes, *, lose_reply: bool = False) -> None:
        reply = self.target.feed(frame)
        if not lose_reply:
            self._buffer += reply
        if self.after_each is not None:
            self.after_each(self.target)

    def write(self, data: bytes) -> int:
        if self.closed:
            raise OSError(5, "port is closed")
        self._pending += data
        while b"\x00" in self._pending:
            end = self._pending.index(b"\x00") + 1
            frame = bytes(self._pending[:end])
            del self._pending[:end]
            if frame == b"\x00":
                self._deliver(frame)
                continue
            i = self.index
            self.index += 1
            now, delays, lose_reply = self.schedule(i, frame)
            if now:
                self._deliver(frame, lose_reply=lose_reply)
            self.late += [(i + d, frame) for d in delays]
            due = sorted(x for x in self.late if x[0] <= i)
            self.late = [x for x in self.late if x[0] > i]
            for _, copy in due:
                self._deliver(copy)
        return len(data)

    def close(self) -> None:
        for _, copy in sorted(self.late):  # the copies still in the network arrive after all
            self._deliver(copy)
        self.late = []
        super().close()


def _first(kind: MsgType, *, delays=(), now=True, lose_reply=False, nth: int = 0):
    """A schedule that treats the ``nth`` frame of type ``kind`` specially (the rest pass)."""
    seen = []

    def schedule(i: int, frame: bytes):
        if frame_type(frame) == kind:
            seen.append(i)
            if len(seen) == nth + 1:
                return now, delays, lose_reply
        return True, (), False

    return schedule


# ---------------------------------------------------------------------- defect 4: late duplicates
def test_defect4_a_late_begin_after_the_run_neither_clears_the_log_nor_leaves_receiving_with_units_on():
    table = build_table(saccade_timeline())
    emulator = Emulator()
    port = MitmPort(emulator, _first(MsgType.BEGIN, delays=(10_000,)))  # its copy comes after everything
    host = Adapter(port, **LINK)
    report = host.run(table)
    host.close()  # ... now the late BEGIN arrives
    assert report.matches_table
    device = emulator.device
    assert device.state == DeviceState.DONE and device.level == table.final_level
    assert [r.unit for r in device.log] == [u for _, _, _, u, _, _ in table.rows()]  # the log is intact


def test_defect4_a_late_open_mid_upload_does_not_reset_the_device():
    table = build_table(pursuit_timeline(), policy="fifo")  # 39 rows: two CHUNKs
    emulator = Emulator()
    port = MitmPort(emulator, _first(MsgType.OPEN, delays=(4,)))  # OPEN's copy arrives after the 1st CHUNK
    with Adapter(port, **LINK) as host:
        report = host.run(table)
    assert report.matches_table and emulator.device.session == 1 and emulator.device.runs == 1


def test_defect4_a_late_chunk_does_not_abort_the_upload():
    """CHUNK 0 is held past the host's timeout (the retry goes through), CHUNK 1's reply is lost,
    then the held CHUNK 0 arrives: protocol 1 executed it, evicting CHUNK 1 from the cache, and
    refused the retry of CHUNK 1 OUT_OF_ORDER."""
    table = build_table(pursuit_timeline(), policy="fifo")
    plan = {}

    def schedule(i: int, frame: bytes):
        kind = frame_type(frame)
        if kind == MsgType.CHUNK and "chunk0" not in plan:
            plan["chunk0"] = i
            return False, (2,), False  # held: arrives right after CHUNK 1 (frame i + 2)
        if kind == MsgType.CHUNK and i == plan["chunk0"] + 2:
            return True, (), True  # CHUNK 1 executed, its reply lost
        return True, (), False

    emulator = Emulator()
    with Adapter(MitmPort(emulator, schedule), **LINK) as host:
        report = host.run(table)
    assert report.matches_table and host.retransmissions == 2


class Recorder:
    """Counts what the device really executed, and checks the state after every delivery."""

    def __init__(self, emulator: Emulator) -> None:
        self.executed: list[tuple[int, int]] = []
        self.violations: list[str] = []
        device = emulator.device
        handle = device.handle

        def recording_handle(frame):
            before = device.frames_executed
            reply = handle(frame)
            if device.frames_executed != before:
                self.executed.append((getattr(frame, "token", 0), frame.seq))
            return reply

        device.handle = recording_handle

    def __call__(self, emulator: Emulator) -> None:
        device = emulator.device
        if device.state == DeviceState.RECEIVING and device.status().masks != (0, 0):
            self.violations.append("RECEIVING with units ON")


_fates = st.tuples(st.booleans(), st.lists(st.sampled_from([1, 2, 3, 5, 8, 10_000]), max_size=2),
                   st.booleans())


@pytest.mark.slow
@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.tuples(st.integers(0, 30), _fates), max_size=6), st.sampled_from([1, 4]))
def test_defect4_no_schedule_of_delays_and_duplicates_executes_a_request_twice(faults, window):
    """Stateful property: any frames of a run delayed, duplicated (late copies) or lost (with
    their replies): no request executes twice, the device never sits in RECEIVING with units
    ON, and the run either matches the table exactly or fails with a clear link error —
    stop-and-wait and with 4 CHUNKs in flight."""
    plan = dict(faults)
    table = build_table(pursuit_timeline(), policy="fifo")
    emulator = Emulator()
    recorder = Recorder(emulator)

    def schedule(i: int, frame: bytes):
        if i not in plan:
            return True, (), False
        now, delays, lose = plan.pop(i)  # only the first transmission of frame i is affected
        return now, tuple(delays), lose

    port = MitmPort(emulator, schedule, after_each=recorder)
    host = Adapter(port, timeout_s=0.02, retries=4, **({"window": window} if window > 1 else {}))
    try:
        report = host.run(table)
    except HardwareError as error:
        assert "MISMATCH" not in str(error)
        report = None
    host.close()  # the copies still in flight arrive now
    assert len(recorder.executed) == len(set(recorder.executed)), "a request was executed twice"
    assert recorder.violations == []
    if report is not None:
        assert report.matches_table
        assert emulator.device.state == DeviceState.DONE and emulator.device.level == table.final_level


# ---------------------------------------------------------------------- defect 5: false MISMATCH
class ChangesTheLogDuringARead(LoopbackPort):
    """Between the READ pieces of the log the device's log is another for one piece (what a late
    BEGIN or another host's OPEN did): the host must not mix the two."""

    def __init__(self, emulator: Emulator) -> None:
        super().__init__(emulator)
        self.reads = 0

    def write(self, data: bytes) -> int:
        frames = [f for f in FrameDecoder().feed(data) if hasattr(f, "payload")]
        is_log_read = frames and frames[0].type == MsgType.READ and frames[0].payload[:1] == b"\x00"
        device = self.target.device
        if is_log_read and self.reads == 1:
            saved = device.log
            device.log = saved[:3]  # for this one piece the log is a fresh, short one
            try:
                return super().write(data)
            finally:
                device.log = saved
                self.reads += 1
        self.reads += bool(is_log_read)
        return super().write(data)


def test_defect5_a_log_that_changes_between_read_pieces_is_never_a_false_mismatch():
    table = build_table(pursuit_timeline(), policy="fifo")  # 39 rows: the log needs two READs
    emulator = Emulator()
    with Adapter(ChangesTheLogDuringARead(emulator), **LINK) as host:
        report = host.run(table)
    assert report.matches_table, report.mismatch


# ---------------------------------------------------------------------- defect 6: back-off
class NoiseBurst(LoopbackPort):
    """Every frame written within ``burst_s`` of the first CHUNK is damaged (a noise burst)."""

    def __init__(self, emulator: Emulator, burst_s: float) -> None:
        super().__init__(emulator)
        self.burst_s, self.started, self.damaged = burst_s, None, 0

    def write(self, data: bytes) -> int:
        decoded = FrameDecoder().feed(data)
        if self.started is None and decoded and getattr(decoded[0], "type", 0) == MsgType.CHUNK:
            self.started = time.monotonic()
        if self.started is not None and time.monotonic() - self.started < self.burst_s:
            self.damaged += 1
            data = bytes(data[:3]) + bytes([data[3] ^ 0x5A or 1]) + bytes(data[4:])
        return super().write(data)


def test_defect6_a_7_ms_noise_burst_does_not_abort_the_upload():
    table = build_table(pursuit_timeline(), policy="fifo")
    emulator = Emulator()
    port = NoiseBurst(emulator, 0.007)
    with Adapter(port, timeout_s=0.5, retries=3) as host:
        report = host.run(table)
    assert report.matches_table and port.damaged >= 1 and host.retransmissions == port.damaged


# ---------------------------------------------------------------------- defect 7: two hosts
def test_defect7_a_host_whose_session_was_taken_over_is_told_who_took_it():
    table = build_table(pursuit_timeline(), policy="fifo")
    clock = FakeClock()
    emulator = Emulator(speed=1.0, clock=clock)
    first = Adapter(LoopbackPort(emulator), **LINK)
    first.upload(table)
    first.arm()
    first.start()
    with Adapter(LoopbackPort(emulator), **LINK) as second:
        second.host_name = "the second host"
        second.status()
        with pytest.raises(HardwareError, match=r"took over") as caught:
            first.wait(timeout_s=5.0)
        assert "opened by 'the second host'" in str(caught.value)
        assert "MISMATCH" not in str(caught.value)


# ---------------------------------------------------------------------- defect 2: hostile resources
@pytest.mark.parametrize(("content", "why"), [
    (b"[" * 30_000 + b"]" * 30_000, "nested"),  # protocol 1: RecursionError killed the emulator
    (json.dumps({"natural_frequency_hz": 1e-300, "damping_ratio": 0.19, "residue": 6650}).encode(),
     "natural_frequency_hz=1e-300 must be within [0.001, 1e+06] Hz"),
    (json.dumps({"natural_frequency_hz": 1e300, "damping_ratio": 0.19, "residue": 6650}).encode(),
     "natural_frequency_hz=1e+300 must be within"),
    (json.dumps({**qc.Plant.thesis().to_dict(), "degrees_per_level": 1e308}).encode(),
     "degrees_per_level=1e+308 must be within [1e-09, 1000] deg/level"),
    # these two passed the protocol-2 checks and broke the simulation (review, finding 1)
    (json.dumps({**qc.Plant.thesis().to_dict(), "natural_frequency_hz": 1e150}).encode(),
     "natural_frequency_hz=1e+150 must be within"),
    (json.dumps({**qc.Plant.thesis().to_dict(), "degrees_per_level": 5e-324}).encode(),
     "degrees_per_level=5e-324 must be within"),
    (b'{"natural_frequency_hz": NaN, "damping_ratio": 0.19}', "not a number"),
    (b"\xff\xfe", "not a plant"),
])
def test_defect2_a_hostile_plant_write_is_bad_data_and_the_emulator_lives(content, why):
    emulator = Emulator()
    with Adapter(LoopbackPort(emulator), **LINK) as host:
        with pytest.raises(DeviceRefused, match="BAD_DATA") as caught:
            host.write_resource(RESOURCE_PLANT, content)
        assert why in caught.value.nak.message and emulator.session_plant is None
        assert host.run(build_table(saccade_timeline())).matches_table  # and the next run is fine


# ---------------------------------------------------------------------- defect 3: no simulation in START
def test_defect3_replies_and_stop_never_wait_for_a_simulation(monkeypatch):
    from qcontrol.hardware import emulator as emulator_module

    release = threading.Event()
    real = emulator_module.simulate_executed

    def slow_simulation(*args, **kwargs):
        release.wait(3.0)  # a simulation that takes seconds (a 10 000 s table, a zeta = 1e-4 plant)
        return real(*args, **kwargs)

    monkeypatch.setattr(emulator_module, "simulate_executed", slow_simulation)
    emulator = Emulator()
    with Adapter(LoopbackPort(emulator), **LINK) as host:
        host.upload(build_table(saccade_timeline()))
        host.arm()
        started = time.monotonic()
        host.start()  # the run ends at once (speed inf); its simulation must not hold the reply
        host.stop()
        status = host.status()
        answered = time.monotonic() - started
        release.set()
    assert answered < 1.0 and status.level == 0 and status.state == DeviceState.IDLE


def test_defect3_a_report_is_bounded_whatever_the_run_length():
    table = build_table(qc.Timeline(times=[0.0, 10_000.0], deltas=[1, 1]))  # legal: ends at 10 000 s
    emulator = Emulator()
    started = time.monotonic()
    with Adapter(LoopbackPort(emulator), **LINK) as host:
        report = host.run(table, timeout_s=60.0)
    assert report.matches_table and time.monotonic() - started < 10.0
    (full,) = emulator.reports
    assert len(full["samples"]["angle_deg"]) <= 2001 and len(json.dumps(full)) < 200_000


# ---------------------------------------------------------------------- defect 8: safety outcomes
class FreezesAfterStart(LoopbackPort):
    """The device stops answering once START has been delivered (units ON, no replies)."""

    def __init__(self, emulator: Emulator) -> None:
        super().__init__(emulator)
        self.frozen = False

    def write(self, data: bytes) -> int:
        if self.frozen:
            return len(data)
        decoded = [f for f in FrameDecoder().feed(data) if hasattr(f, "type")]
        written = super().write(data)
        if decoded and decoded[0].type == MsgType.START:
            self.frozen = True
            self._buffer.clear()  # not even START's reply
        return written


def test_defect8_qcontrol_send_prints_that_the_safety_stop_failed(monkeypatch, tmp_path, capsys):
    clock = FakeClock()
    emulator = Emulator(speed=1.0, clock=clock)  # the run holds units ON while the device is frozen
    monkeypatch.setattr(Adapter, "open", classmethod(
        lambda cls, url, baudrate=115200, **options: cls(FreezesAfterStart(emulator), **options)))
    timeline = tmp_path / "tl.json"
    timeline.write_text(saccade_timeline().to_json())
    assert main(["send", str(timeline), "--port", "frozen", "--timeout", "0.05", "--retries", "1"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert err[0].startswith("qcontrol: error: no reply to START")
    assert err[1].startswith("qcontrol: safety: STOP after the error failed too")
    assert "units may still be ON" in err[1] and len(err) == 2


def test_defect8_run_command_prints_the_safety_outcome_on_its_own_line():
    parser = argparse.ArgumentParser(prog="demo")

    def fail(args):
        error = OSError("no reply to START (seq 5)\nSTOP after the error failed too")
        error.safety_outcome = "STOP after the error failed too: the device may still be RUNNING at level 3"
        raise error

    parser.set_defaults(run=fail)
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        assert run_command("demo", parser, []) == 2
    assert err.getvalue().splitlines() == [
        "demo: error: no reply to START (seq 5)",
        "demo: safety: STOP after the error failed too: the device may still be RUNNING at level 3"]


# ---------------------------------------------------------------------- defects 9 and 10: inputs
def _timeline_with(tmp_path, **changes) -> str:
    data = qc.Timeline(times=[0.0, 0.01], deltas=[1, 1]).to_dict()
    for key, value in changes.items():
        if key == "plant":
            data["plant"] = value
        else:
            index, field = key.split("_")
            data["events"][int(index[1:])][field] = value
    path = tmp_path / "tl.json"
    path.write_text(json.dumps(data))
    return str(path)


TINY = {"natural_frequency_hz": 1e-300, "damping_ratio": 0.19, "residue": 6650}
HUGE = {"natural_frequency_hz": 1e300, "damping_ratio": 0.19, "residue": 6650}
STEEP = {"natural_frequency_hz": 14.4, "damping_ratio": 0.19, "degrees_per_level": 1e308}


@pytest.mark.parametrize(("command", "plant"), [("send", TINY), ("send", HUGE), ("send", STEEP),
                                                ("simulate", TINY), ("simulate", HUGE)])
def test_defect9_extreme_plant_values_are_one_line_errors(tmp_path, capsys, plant, command):
    path = _timeline_with(tmp_path, plant=plant)
    argv = [command, path] + (["--port", NO_PORT] if command == "send" else [])
    status = main(argv)
    err = capsys.readouterr().err
    assert status == 2 and err.startswith("qcontrol: error: ") and err.count("\n") == 1, err
    assert "cannot open port" not in err  # refused before the port is opened


@pytest.mark.parametrize(("changes", "message"), [
    ({"e0_delta": "1"}, "events[0].delta='1' must be a number, not str"),
    ({"e1_t": "0.01"}, "events[1].t='0.01' must be a number, not str"),
])
def test_defect10_strings_for_delta_and_t_are_refused(tmp_path, capsys, changes, message):
    assert main(["send", _timeline_with(tmp_path, **changes), "--port", NO_PORT]) == 2
    assert message in capsys.readouterr().err


@pytest.mark.parametrize("kind", [MsgType.STOP, MsgType.STATUS, MsgType.IDENTIFY])
def test_defect10_stop_status_identify_with_a_payload_are_bad_length(kind):
    device = Device()
    (reply,) = FrameDecoder().feed(device.receive(encode_frame(kind, 1, b"x")))
    assert reply.type == MsgType.NAK and Nak.unpack(reply.payload).code == NakCode.BAD_LENGTH


# ---------------------------------------------------------------------- defect 11: observability
def test_defect11_a_run_cut_short_by_stop_is_reported_printed_and_counted(tmp_path):
    table = build_table(pursuit_timeline(), policy="fifo")
    clock = FakeClock()
    messages: list[str] = []
    report_path = tmp_path / "report.json"
    emulator = Emulator(speed=1.0, clock=clock, on_message=messages.append, report_path=report_path)
    with Adapter(LoopbackPort(emulator), **LINK) as host:
        host.upload(table)
        host.arm()
        host.start()
        clock.now = 0.2
        status = host.status()
        host.stop()
    deadline = time.monotonic() + 10.0
    while not report_path.exists() and time.monotonic() < deadline:
        time.sleep(0.01)
    (cut,) = json.loads(report_path.read_text())
    assert not cut["completed"] and cut["ended_by"] == "STOP"
    assert cut["rows_run"] == status.executed and cut["table_rows"] == table.n_rows
    assert f"STOP: all units OFF (the device was RUNNING at level {status.level})" in messages
    assert f"run 1 cut short by STOP after {status.executed} of {table.n_rows} rows: all units OFF" in messages


# ---------------------------------------------------------------------- defect 1: back-pressure (pty)
@pytest.mark.slow
@pytest.mark.skipif(not hasattr(os, "openpty"), reason="needs POSIX pseudo-terminals")
def test_defect1_a_host_that_never_reads_cannot_starve_the_watchdog():
    """In-process: the emulator serves a pty master; the other end writes ``01 00`` (each a
    damaged frame) for 1.5 s and never reads.  Protocol 1 blocked in ``write`` (then died)."""
    emulator = Emulator()
    with Adapter(LoopbackPort(emulator), **LINK) as host:
        host.run(build_table(saccade_timeline()))  # the run ends holding level 4
    assert emulator.device.level == 4
    master, slave = os.openpty()
    tty.setraw(slave)
    messages: list[str] = []
    emulator._on_message = messages.append
    port = FdPort(master, timeout=0.01)
    server = threading.Thread(target=emulator.serve, args=(port,),
                              kwargs=dict(watchdog_s=0.5, max_seconds=2.5), daemon=True)
    started = time.monotonic()
    server.start()
    os.set_blocking(slave, False)
    flood = b"\x01\x00" * 2048
    sent = 0
    while time.monotonic() - started < 1.5:
        try:
            sent += os.write(slave, flood)
        except BlockingIOError:
            time.sleep(0.001)
    watchdog = [m for m in messages if m.startswith("watchdog:")]  # fired while the flood went on
    server.join(timeout=10.0)
    os.close(slave)
    port.close()
    assert sent > 40_000 and emulator.device.level == 0 and not server.is_alive()
    (line,) = watchdog
    # in-process the flood shares the interpreter with the emulator: a generous bound (the pty test
    # holds the emulator process to 2.1 s for a 2 s watchdog); protocol 1 never fired at all
    assert float(line.split("last one ")[1].split(" s")[0]) < 0.5 + 1.0


# ---------------------------------------------------------------------- beyond: the sliding window
def test_a_windowed_upload_recovers_from_losses_and_keeps_the_atomic_commit():
    """4 CHUNKs in flight: losses and damage recover (go-back to the row the device names), and
    a bad row anywhere in the window still discards the whole upload (nothing runs)."""
    times = [i * 1e-3 for i in range(300)]
    table = build_table(qc.Timeline(times=times, deltas=[1 if i % 2 == 0 else -1 for i in range(300)]),
                        policy="fifo")
    plan = {3: (False, (), False), 6: (True, (), True), 9: (True, (2, 5), False)}  # lost; reply lost; copies
    emulator = Emulator()
    with Adapter(MitmPort(emulator, lambda i, f: plan.pop(i, (True, (), False))), window=4, **LINK) as host:
        report = host.run(table)
    assert report.matches_table and report.upload.retransmissions >= 1 and emulator.device.runs == 1
    bad = bytearray(table.row_bytes())
    bad[8 * 100 + 7] ^= 0x10  # row 100's level column: inside the 4th CHUNK
    broken = Emulator()
    with Adapter(LoopbackPort(broken), window=4, **LINK) as host:
        per_chunk = host.identify().rows_per_chunk
        host.request(MsgType.BEGIN, table.header_bytes())
        with pytest.raises(DeviceRefused, match="BAD_ROW"):
            host._send_chunks_windowed(_WithRows(table, bytes(bad)), per_chunk)
        status = host.status()
    assert status.state == DeviceState.IDLE and status.rows_expected == 0 and status.runs == 0


class _WithRows:
    """A table whose row bytes are replaced (to send a bad row the host would refuse to build)."""

    def __init__(self, table, rows: bytes) -> None:
        self.n_rows, self._rows = table.n_rows, rows

    def row_bytes(self, start: int = 0, stop: int | None = None) -> bytes:
        stop = self.n_rows if stop is None else stop
        return self._rows[8 * start : 8 * stop]
