"""The device state machine, driven frame by frame as firmware would be (no adapter)."""

from __future__ import annotations

import struct

import pytest
from test_export_timelines import pursuit_timeline, saccade_timeline

import qcontrol as qc
from qcontrol.export import SwitchingTable, build_table
from qcontrol.hardware import Device, DeviceConfig
from qcontrol.hardware.protocol import (
    ROWS_PER_CHUNK,
    DeviceState,
    Frame,
    FrameDecoder,
    MsgType,
    Nak,
    NakCode,
    encode_frame,
)


class Raw:
    """Minimal host: one request -> the decoded reply frame."""

    def __init__(self, device: Device) -> None:
        self.device, self.seq = device, 0

    def __call__(self, kind: MsgType, payload: bytes = b"") -> Frame:
        self.seq += 1
        (reply,) = FrameDecoder().feed(self.device.receive(encode_frame(kind, self.seq, payload)))
        return reply

    def ok(self, kind: MsgType, payload: bytes = b"") -> bytes:
        reply = self(kind, payload)
        assert reply.type == kind | 0x80, Nak.unpack(reply.payload)
        return reply.payload

    def nak(self, kind: MsgType, payload: bytes = b"") -> Nak:
        reply = self(kind, payload)
        assert reply.type == MsgType.NAK, f"expected a NAK to {kind.name}"
        return Nak.unpack(reply.payload)

    def chunk(self, table: SwitchingTable, start: int, stop: int) -> Frame:
        return self(MsgType.CHUNK, struct.pack("<I", start) + table.row_bytes(start, stop))

    def upload(self, table: SwitchingTable, *, verify: bool = True) -> None:
        self.ok(MsgType.BEGIN, table.header_bytes())
        for start in range(0, table.n_rows, ROWS_PER_CHUNK):
            assert self.chunk(table, start, min(start + ROWS_PER_CHUNK, table.n_rows)).type == 0x83
        if verify:
            self.ok(MsgType.VERIFY, struct.pack("<I", table.checksum()))


def rows_of(table: SwitchingTable, scale: int = 1) -> list[tuple]:
    return [(t * scale, a, u, s, lv) for t, _, a, u, s, lv in table.rows()]


def executed(device: Device) -> list[tuple]:
    return [(r.tick, r.actuator, r.unit, r.state, r.level) for r in device.log if not r.safety]


@pytest.fixture
def pursuit_table() -> SwitchingTable:
    return build_table(pursuit_timeline(), policy="fifo")


def test_happy_path_executes_exactly_the_table(pursuit_table):
    device = Device()
    host = Raw(device)
    host.upload(pursuit_table)
    assert device.state == DeviceState.VERIFIED
    host.ok(MsgType.ARM)
    host.ok(MsgType.START, b"\x00")
    assert device.state == DeviceState.RUNNING
    device.advance(1000)  # 10 ms of simulated time: only the rows due so far
    assert executed(device) == [r for r in rows_of(pursuit_table) if r[0] <= 1000]
    device.run_to_end()
    assert device.state == DeviceState.DONE and device.runs == 1
    assert executed(device) == rows_of(pursuit_table)
    assert device.level == pursuit_table.final_level


def test_nothing_runs_before_a_complete_verified_upload():
    table = build_table(saccade_timeline())
    device = Device()
    host = Raw(device)
    assert host.nak(MsgType.ARM).code == NakCode.BAD_STATE
    assert host.nak(MsgType.START, b"\x00").code == NakCode.BAD_STATE
    host.ok(MsgType.BEGIN, table.header_bytes())
    host.chunk(table, 0, 3)
    nak = host.nak(MsgType.VERIFY, struct.pack("<I", table.checksum()))
    assert nak.code == NakCode.INCOMPLETE and nak.detail == 3
    assert host.nak(MsgType.ARM).code == NakCode.BAD_STATE
    host.chunk(table, 3, table.n_rows)
    nak = host.nak(MsgType.VERIFY, struct.pack("<I", table.checksum() ^ 1))
    assert nak.code == NakCode.BAD_CHECKSUM and device.state == DeviceState.IDLE  # discarded
    assert host.nak(MsgType.ARM).code == NakCode.BAD_STATE
    assert device.log == [] and device.level == 0 and device.runs == 0


def test_a_missing_chunk_is_refused_and_never_runs(pursuit_table):
    device = Device()
    host = Raw(device)
    host.ok(MsgType.BEGIN, pursuit_table.header_bytes())
    host.chunk(pursuit_table, 0, 30)
    reply = host.chunk(pursuit_table, 31, 39)  # row 30 missing
    nak = Nak.unpack(reply.payload)
    assert nak.code == NakCode.OUT_OF_ORDER and nak.detail == 30 and "expected row offset 30" in nak.message
    assert host.nak(MsgType.VERIFY, struct.pack("<I", pursuit_table.checksum())).code == NakCode.INCOMPLETE
    assert host.nak(MsgType.START, b"\x00").code == NakCode.BAD_STATE
    assert device.log == [] and device.status().masks == (0, 0)


def test_oversize_table_and_wrong_tick_are_refused_at_begin():
    table = build_table(pursuit_timeline())
    device = Device(DeviceConfig(max_rows=16))
    host = Raw(device)
    nak = host.nak(MsgType.BEGIN, table.header_bytes())
    assert nak.code == NakCode.TOO_LARGE and "exceeds the device capacity of 16 rows" in nak.message
    fine = build_table(saccade_timeline(), tick_s="2.5us")
    assert host.nak(MsgType.BEGIN, fine.header_bytes()).code == NakCode.BAD_TICK
    assert device.state == DeviceState.IDLE


def test_bad_rows_discard_the_upload():
    good = build_table(qc.Timeline(times=[0.0, 0.01], deltas=[2, -1]))
    data = bytearray(good.row_bytes())
    data[7] = 5  # level column of row 0 corrupted (CRC of the frame is fine: a buggy host)
    device = Device()
    host = Raw(device)
    host.ok(MsgType.BEGIN, good.header_bytes())
    nak = Nak.unpack(host(MsgType.CHUNK, struct.pack("<I", 0) + bytes(data)).payload)
    assert nak.code == NakCode.BAD_ROW and nak.detail == 0 and "level column says 5" in nak.message
    assert device.state == DeviceState.IDLE and host.nak(MsgType.VERIFY, b"\0\0\0\0").code == NakCode.BAD_STATE


def test_the_device_enforces_its_own_minimum_interval():
    fast = build_table(qc.Timeline(times=[0.0, 5e-4], deltas=[1, -1]), min_interval_s=None)
    device = Device()  # 90 ticks = 0.9 ms protection, whatever the header says
    host = Raw(device)
    host.ok(MsgType.BEGIN, fast.header_bytes())
    nak = Nak.unpack(host.chunk(fast, 0, 2).payload)
    assert nak.code == NakCode.BAD_ROW and "minimum 90 device ticks" in nak.message
    lenient = Raw(Device(DeviceConfig(min_interval_ticks=0)))
    lenient.ok(MsgType.BEGIN, fast.header_bytes())
    assert lenient.chunk(fast, 0, 2).type == MsgType.CHUNK | 0x80


def test_duplicated_frames_are_answered_from_the_cache_not_executed_twice():
    table = build_table(saccade_timeline())
    device = Device()
    begin = encode_frame(MsgType.BEGIN, 1, table.header_bytes())
    chunk = encode_frame(MsgType.CHUNK, 2, struct.pack("<I", 0) + table.row_bytes())
    replies = device.receive(begin + begin + chunk + chunk)
    frames = FrameDecoder().feed(replies)
    assert [f.type for f in frames] == [0x82, 0x82, 0x83, 0x83]
    assert frames[2] == frames[3] and struct.unpack("<I", frames[3].payload)[0] == 8
    assert device.status().rows_received == 8


def test_stop_is_answered_in_every_state_and_switches_everything_off():
    table = build_table(pursuit_timeline())
    for stop_at in ("idle", "receiving", "verified", "armed", "trigger", "running", "done"):
        device = Device()
        host = Raw(device)
        if stop_at != "idle":
            host.upload(table, verify=stop_at != "receiving")
        if stop_at in ("armed", "trigger", "running", "done"):
            host.ok(MsgType.ARM)
        if stop_at in ("trigger", "running", "done"):
            host.ok(MsgType.START, b"\x01" if stop_at == "trigger" else b"\x00")
        if stop_at == "running":
            device.advance(20_000)
            assert device.level != 0
        if stop_at == "done":
            device.run_to_end()
        host.ok(MsgType.STOP)
        assert device.state == DeviceState.IDLE, stop_at
        assert device.status().masks == (0, 0) and device.level == 0, stop_at
        assert host.nak(MsgType.ARM).code == NakCode.BAD_STATE  # nothing left to run


def test_link_loss_mid_run_switches_all_units_off():
    table = build_table(saccade_timeline())
    device = Device()
    host = Raw(device)
    host.upload(table)
    host.ok(MsgType.ARM)
    host.ok(MsgType.START, b"\x00")
    device.advance(2300)  # after the second switch instant: level 1
    assert device.level == 1
    device.link_lost()
    assert device.status().masks == (0, 0) and device.state == DeviceState.IDLE
    safety = [r for r in device.log if r.safety]
    assert len(safety) == 1 and safety[0].state == 0 and safety[0].level == 0
    assert device.status().last_error == NakCode.LINK_LOST


def test_link_loss_mid_upload_discards_the_staged_table():
    table = build_table(pursuit_timeline())
    device = Device()
    host = Raw(device)
    host.ok(MsgType.BEGIN, table.header_bytes())
    host.chunk(table, 0, 30)
    device.link_lost()
    assert device.state == DeviceState.IDLE
    assert host.chunk(table, 30, 39).type == MsgType.NAK
    host.upload(table)  # the next upload works
    assert device.state == DeviceState.VERIFIED


def test_start_on_trigger_waits_for_the_trigger():
    table = build_table(saccade_timeline())
    device = Device()
    host = Raw(device)
    host.upload(table)
    host.ok(MsgType.ARM)
    host.ok(MsgType.START, b"\x01")
    device.advance(10_000)
    assert device.state == DeviceState.WAIT_TRIGGER and device.log == []
    device.trigger()
    device.run_to_end()
    assert executed(device) == rows_of(table)


def test_a_table_starts_only_from_its_initial_unit_state():
    up = build_table(saccade_timeline())
    device = Device()
    host = Raw(device)
    host.upload(up)
    host.ok(MsgType.ARM)
    host.ok(MsgType.START, b"\x00")
    device.run_to_end()
    assert device.level == 4
    host.upload(up)
    host.ok(MsgType.ARM)
    nak = host.nak(MsgType.START, b"\x00")
    assert nak.code == NakCode.STATE_MISMATCH and "STOP switches all OFF" in nak.message
    down = build_table(qc.Timeline(times=[0.0], deltas=[-4], initial_level=4), initial_units=up.final_units())
    host.upload(down)
    host.ok(MsgType.ARM)
    host.ok(MsgType.START, b"\x00")
    device.run_to_end()
    assert device.level == 0 and device.runs == 2


def test_a_coarser_table_tick_runs_on_the_device_clock():
    table = build_table(saccade_timeline(), tick_s="20us")
    device = Device()
    host = Raw(device)
    host.upload(table)
    host.ok(MsgType.ARM)
    host.ok(MsgType.START, b"\x00")
    device.run_to_end()
    assert executed(device) == rows_of(table, scale=2)


def test_read_returns_the_log_in_pieces_and_refuses_unknown_resources():
    table = build_table(pursuit_timeline())
    device = Device()
    host = Raw(device)
    host.upload(table)
    host.ok(MsgType.ARM)
    host.ok(MsgType.START, b"\x00")
    device.run_to_end()
    first = host.ok(MsgType.READ, struct.pack("<BIH", 0, 0, 40))
    assert struct.unpack("<BII", first[:9]) == (0, 0, 8 * table.n_rows) and len(first) == 9 + 40
    assert host.nak(MsgType.READ, struct.pack("<BIH", 9, 0, 40)).code == NakCode.BAD_RESOURCE
    assert host.nak(MsgType.READ, b"\x00").code == NakCode.BAD_LENGTH


def test_config_validation():
    with pytest.raises(ValueError, match="units_per_actuator=40 must be an integer in"):
        DeviceConfig(units_per_actuator=40)
