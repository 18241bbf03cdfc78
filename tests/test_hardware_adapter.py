"""The host adapter against the in-process emulator, with faults injected on the wire."""

from __future__ import annotations

import struct
import time

import pytest
from test_export_timelines import pursuit_timeline, saccade_timeline

import qcontrol as qc
from qcontrol.export import build_table
from qcontrol.hardware import (
    Adapter,
    DeviceConfig,
    DeviceRefused,
    DeviceState,
    Emulator,
    FaultyPort,
    LinkLost,
    LinkTimeout,
    LoopbackPort,
    WrongDevice,
)
from qcontrol.hardware.protocol import ROWS_PER_CHUNK, Frame, FrameDecoder, MsgType, NakCode

FAST_LINK = dict(timeout=0.05, retries=3)


def frame_type(frame: bytes) -> int:
    (decoded,) = FrameDecoder().feed(frame)
    return decoded.type


def chunk_offset(frame: bytes) -> int | None:
    (decoded,) = FrameDecoder().feed(frame)
    return struct.unpack("<I", decoded.payload[:4])[0] if decoded.type == MsgType.CHUNK else None


def nothing_ran(emulator: Emulator) -> bool:
    device = emulator.device
    return device.runs == 0 and device.log == [] and device.status().masks == (0, 0)


def assert_recovers(emulator: Emulator, table) -> None:
    """After a fault the same device accepts and runs the next upload on a clean link."""
    with Adapter(LoopbackPort(emulator), **FAST_LINK) as host:
        report = host.run(table)
    assert report.matches_table and emulator.device.runs >= 1


@pytest.fixture(params=["saccade", "pursuit"])
def table(request):
    tl = saccade_timeline() if request.param == "saccade" else pursuit_timeline()
    return build_table(tl, policy="fifo")


def test_run_executes_exactly_the_table_and_reports_the_response(table):
    emulator = Emulator()
    with Adapter(LoopbackPort(emulator), **FAST_LINK) as host:
        report = host.run(table)
    assert report.matches_table, report.mismatch
    assert [(r.tick, r.actuator, r.unit, r.state, r.level) for r in report.executed] == \
        [(t, a, u, s, lv) for t, _, a, u, s, lv in table.rows()]
    assert report.upload.frames == 2 + -(-table.n_rows // ROWS_PER_CHUNK)
    sim = report.simulation
    assert sim["final_level"] == table.final_level and sim["n_transitions"] == table.n_rows
    # the emulator's simulated response is the plant's exact response to the executed command
    expected = qc.metrics.residual_vibration(qc.Plant.thesis(pair=True).for_move(0, table.final_level),
                                             table.to_timeline())
    assert sim["residual_levels"] == pytest.approx(expected, rel=1e-9, abs=1e-12)
    assert "executed transitions equal the table" in report.to_text()


@pytest.mark.parametrize(("fault", "plan"), [
    ("corrupted bytes", lambda i, f: "corrupt" if i in (1, 3) else "pass"),
    ("dropped frames", lambda i, f: "drop" if i in (2, 4) else "pass"),
    ("duplicated frames", lambda i, f: "duplicate"),
])
def test_transient_faults_are_recovered_by_retries(table, fault, plan):
    emulator = Emulator()
    port = FaultyPort(LoopbackPort(emulator), plan)
    with Adapter(port, **FAST_LINK) as host:
        report = host.run(table)
    assert report.matches_table, fault
    assert emulator.device.runs == 1  # executed once, never twice
    assert len(emulator.device.log) == table.n_rows
    if fault != "duplicated frames":
        assert host.retransmissions >= 2
    assert set(port.log) >= {"pass"} or fault == "duplicated frames"


def test_persistent_corruption_gives_a_clear_error_and_runs_nothing(table):
    emulator = Emulator()
    port = FaultyPort(LoopbackPort(emulator),
                      lambda i, f: "corrupt" if frame_type(f) == MsgType.CHUNK else "pass")
    with Adapter(port, **FAST_LINK) as host, \
            pytest.raises(LinkTimeout, match=r"no reply to CHUNK of rows 0\.\."):
        host.run(table)
    assert nothing_ran(emulator) and emulator.device.frame_errors == 4
    assert_recovers(emulator, table)


def test_a_chunk_that_never_arrives_gives_a_clear_error():
    table = build_table(pursuit_timeline(), policy="fifo")
    emulator = Emulator()
    port = FaultyPort(LoopbackPort(emulator),
                      lambda i, f: "drop" if chunk_offset(f) == ROWS_PER_CHUNK else "pass")
    with Adapter(port, **FAST_LINK) as host, \
            pytest.raises(LinkTimeout, match=rf"no reply to CHUNK of rows {ROWS_PER_CHUNK}\.\.38 .* 4 attempt"):
        host.run(table)
    assert nothing_ran(emulator) and emulator.device.state == DeviceState.RECEIVING
    assert_recovers(emulator, table)


class SkippingAdapter(Adapter):
    """A buggy host that leaves out chunk 1 (rows 30..) of its upload."""

    def request(self, msg_type, payload=b"", *, what=None):
        if msg_type == MsgType.CHUNK and struct.unpack("<I", payload[:4])[0] == ROWS_PER_CHUNK:
            rows = (len(payload) - 4) // 8  # pretend it was acknowledged
            return Frame(1, MsgType.CHUNK | 0x80, 0, struct.pack("<I", ROWS_PER_CHUNK + rows))
        return super().request(msg_type, payload, what=what)


def test_a_missing_chunk_is_caught_by_the_device_and_nothing_runs():
    table = build_table(pursuit_timeline(), policy="fifo")
    emulator = Emulator()
    with SkippingAdapter(LoopbackPort(emulator), **FAST_LINK) as host, \
            pytest.raises(DeviceRefused, match="INCOMPLETE .only 30 of 39 rows received"):
        host.upload(table)
    assert nothing_ran(emulator)
    assert_recovers(emulator, table)


def test_device_unplugged_mid_upload(table):
    emulator = Emulator()
    port = FaultyPort(LoopbackPort(emulator), lambda i, f: "unplug" if i == 2 else "pass",
                      on_unplug=emulator.device.link_lost)
    with pytest.raises(LinkLost, match="device unplugged"), Adapter(port, **FAST_LINK) as host:
        host.run(table)
    assert nothing_ran(emulator) and emulator.device.state == DeviceState.IDLE
    assert_recovers(emulator, table)


class Silent:
    def feed(self, data: bytes) -> bytes:
        return b""


def test_timeout_when_nothing_answers():
    started = time.monotonic()
    with Adapter(LoopbackPort(Silent()), timeout=0.05, retries=2) as host, \
            pytest.raises(LinkTimeout, match=r"no reply to IDENTIFY .* after 3 attempt\(s\) of 0.05 s"):
        host.identify()
    assert time.monotonic() - started < 2.0


def test_wrong_device_id_is_refused_before_any_upload(table):
    emulator = Emulator(DeviceConfig(device_id=7))
    with Adapter(LoopbackPort(emulator), expected_device_id=8, **FAST_LINK) as host, \
            pytest.raises(WrongDevice, match="expected id 8, found id 7"):
        host.run(table)
    assert emulator.device.status().rows_expected == 0 and nothing_ran(emulator)
    with Adapter(LoopbackPort(emulator), expected_device_id=7, **FAST_LINK) as host:
        assert host.run(table).matches_table


class NotOurs:
    def feed(self, data: bytes) -> bytes:
        from qcontrol.hardware.protocol import encode_frame

        (frame,) = FrameDecoder().feed(data)
        return encode_frame(frame.type | 0x80, frame.seq, b"ACME" + bytes(24))


def test_a_device_speaking_another_dialect_is_refused():
    with Adapter(LoopbackPort(NotOurs()), **FAST_LINK) as host, \
            pytest.raises(WrongDevice, match="not a qcontrol"):
        host.identify()


def test_oversize_table_is_refused_on_the_host_and_by_the_device(table):
    emulator = Emulator(DeviceConfig(max_rows=5))
    with Adapter(LoopbackPort(emulator), **FAST_LINK) as host:
        with pytest.raises(ValueError, match="more than the device's capacity of 5: not sent"):
            host.upload(table)
        assert emulator.device.status().rows_expected == 0
        with pytest.raises(DeviceRefused, match="TOO_LARGE"):  # the device guards itself too
            host.request(MsgType.BEGIN, table.header_bytes())
    assert nothing_ran(emulator)
    small = build_table(qc.Timeline(times=[0.0], deltas=[3]))
    assert_recovers(emulator, small)


def test_the_adapter_never_sends_a_table_outside_the_plant_bounds():
    table = build_table(qc.Timeline(times=[0.0, 0.01], deltas=[3, 2]))
    emulator = Emulator()
    narrow = qc.Plant.thesis().replace(max_level=4)
    with Adapter(LoopbackPort(emulator), **FAST_LINK) as host:
        with pytest.raises(ValueError, match=r"row 4 commands level 5, outside the plant's bounds \[0, 4\]"):
            host.upload(table, plant=narrow)
    assert emulator.device.frames_handled == 1  # IDENTIFY only: not one table byte sent


def test_stop_interrupts_a_slow_run_and_everything_goes_off():
    table = build_table(pursuit_timeline(), policy="fifo")
    emulator = Emulator(speed=0.5)  # 0.36 s of command takes 0.7 s of wall time
    with Adapter(LoopbackPort(emulator), **FAST_LINK) as host:
        host.upload(table)
        host.arm()
        host.start()
        time.sleep(0.15)
        host.status()
        host.stop()
        status = host.status()
        rows = host.executed_rows()
    assert status.state == DeviceState.IDLE and status.masks == (0, 0) and status.level == 0
    normal = [r for r in rows if not r.safety]
    assert 0 < len(normal) < table.n_rows
    assert [(r.tick, r.unit) for r in normal] == [(t, u) for t, _, _, u, _, _ in table.rows()[: len(normal)]]


def test_start_on_trigger_through_the_adapter(table):
    emulator = Emulator()
    with Adapter(LoopbackPort(emulator), **FAST_LINK) as host:
        report = host.run(table, on_trigger=True)
    assert report.matches_table


def test_a_second_run_needs_the_initial_state():
    table = build_table(saccade_timeline())
    emulator = Emulator()
    with Adapter(LoopbackPort(emulator), **FAST_LINK) as host:
        host.run(table)
        with pytest.raises(DeviceRefused, match="STATE_MISMATCH"):
            host.run(table)
        host.stop()
        assert host.run(table).matches_table


def test_adapter_option_validation():
    with pytest.raises(ValueError, match="timeout=0 must be > 0"):
        Adapter(LoopbackPort(Silent()), timeout=0)
    with pytest.raises(ValueError, match="retries=-1 must be an integer >= 0"):
        Adapter(LoopbackPort(Silent()), retries=-1)
    assert NakCode.LINK_LOST.name == "LINK_LOST"
