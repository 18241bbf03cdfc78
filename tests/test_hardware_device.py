"""The device state machine, driven frame by frame as firmware would be (no adapter)."""

from __future__ import annotations

import secrets
import struct

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from test_export_timelines import pursuit_timeline, saccade_timeline, timelines

import qcontrol as qc
from qcontrol.export import SwitchingTable, build_table
from qcontrol.export.wire import HEADER_STRUCT, ROW_STRUCT
from qcontrol.hardware import Device, DeviceConfig, check_table_for_device
from qcontrol.hardware.device import CLOCK_MAX
from qcontrol.hardware.protocol import (
    ROWS_PER_CHUNK,
    DeviceState,
    Frame,
    FrameDecoder,
    Identity,
    MsgType,
    Nak,
    NakCode,
    SessionInfo,
    Status,
    crc32,
    encode_frame,
    open_payload,
)


class Raw:
    """Minimal host: one request -> the decoded reply frame (an OPEN gets a fresh nonce and
    its token goes into every later frame; before any OPEN the token is 0)."""

    def __init__(self, device: Device) -> None:
        self.device, self.seq, self.token = device, 0, 0

    def frame(self, kind: MsgType, payload: bytes = b"") -> bytes:
        """The next request's wire bytes (a fresh seq), without sending it."""
        self.seq += 1
        if kind == MsgType.OPEN and not payload:
            payload = open_payload(secrets.randbits(32) or 1, "raw test host")
        return encode_frame(kind, self.seq, payload, token=self.token)

    def send(self, wire: bytes) -> Frame:
        (reply,) = FrameDecoder().feed(self.device.receive(wire))
        if reply.type == MsgType.OPEN | 0x80:
            self.token = SessionInfo.unpack(reply.payload).token
        return reply

    def __call__(self, kind: MsgType, payload: bytes = b"") -> Frame:
        return self.send(self.frame(kind, payload))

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

    def start(self, table: SwitchingTable) -> None:
        """Upload, arm and start the table now."""
        self.upload(table)
        self.ok(MsgType.ARM)
        self.ok(MsgType.START, b"\x00")

    def run(self, table: SwitchingTable) -> None:
        """Upload, arm, start now and run the table to its end."""
        self.start(table)
        self.device.run_to_end()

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
    assert nak.code == NakCode.BAD_ROW and nak.detail == 1
    assert "actuator 0 unit 1 toggles 0.5 ms (50 device ticks) after its previous toggle at t=0 s; " \
        "the minimum interval is 0.9 ms (90 device ticks)" in nak.message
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
    host.start(table)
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
    host.run(up)
    assert device.level == 4
    host.upload(up)
    host.ok(MsgType.ARM)
    nak = host.nak(MsgType.START, b"\x00")
    assert nak.code == NakCode.STATE_MISMATCH and nak.message == (
        "the device holds level 4 (units ON 0xf/0x0), the table starts from level 0 with units 0x0/0x0: a "
        "table must start from the units the device holds (all OFF after OPEN, STOP or link loss; else the "
        "final units of the previous run)")
    down = build_table(qc.Timeline(times=[0.0], deltas=[-4], initial_level=4), initial_units=up.final_units())
    host.run(down)
    assert device.level == 0 and device.runs == 2


def test_a_coarser_table_tick_runs_on_the_device_clock():
    table = build_table(saccade_timeline(), tick_s="20us")
    device = Device()
    host = Raw(device)
    host.run(table)
    assert executed(device) == rows_of(table, scale=2)


def test_read_returns_the_log_in_pieces_and_refuses_unknown_resources():
    table = build_table(pursuit_timeline())
    device = Device()
    host = Raw(device)
    host.run(table)
    first = host.ok(MsgType.READ, struct.pack("<BIH", 0, 0, 40))
    log = b"".join(r.pack() for r in device.log)
    assert struct.unpack("<BIII", first[:13]) == (0, 0, 8 * table.n_rows, crc32(log)) and len(first) == 13 + 40
    assert host.nak(MsgType.READ, struct.pack("<BIH", 9, 0, 40)).code == NakCode.BAD_RESOURCE
    assert host.nak(MsgType.READ, b"\x00").code == NakCode.BAD_LENGTH


def test_config_validation():
    with pytest.raises(ValueError, match="units_per_actuator=40 must be an integer in"):
        DeviceConfig(units_per_actuator=40)


# ---------------------------------------------------------------------- 32-bit clock
def test_a_row_beyond_the_32_bit_run_clock_is_refused_and_the_clock_saturates():
    far = build_table(qc.Timeline(times=[0.0, 60000.0], deltas=[2, -2]), tick_s="20us")  # 3e9 x 2 ticks
    device = Device()
    host = Raw(device)
    host.ok(MsgType.BEGIN, far.header_bytes())
    nak = Nak.unpack(host.chunk(far, 0, far.n_rows).payload)
    assert nak.code == NakCode.BAD_TICK and nak.detail == 2 and "overflows the 32-bit run clock" in nak.message
    assert device.state == DeviceState.IDLE  # discarded
    # the longest table that fits runs, and the clock never passes 2**32 - 1
    edge = build_table(qc.Timeline(times=[0.0, 42949.0], deltas=[1, -1]), tick_s="10us")
    host.start(edge)
    device.advance(10**12)
    assert device.state == DeviceState.DONE and device.clock <= CLOCK_MAX
    assert Status.unpack(host.ok(MsgType.STATUS)).clock_ticks == device.clock


# ---------------------------------------------------------------------- stateful fuzz
FUZZ_TABLES = (
    build_table(qc.Timeline(times=[0.0, 0.002, 0.004, 0.006], deltas=[1, 1, -1, -1]), policy="fifo"),
    build_table(qc.Timeline(times=[0.0, 0.002, 0.004, 0.006], deltas=[1, 1, -1, -1]), policy="fifo",
                tick_s="20us"),
    build_table(qc.Timeline(times=[0.0, 0.01], deltas=[-3, 1], min_level=-16), tick_s="1ms",
                plant=qc.Plant.thesis(pair=True)),
    build_table(qc.Timeline(times=[0.0, 60000.0], deltas=[2, -2]), tick_s="20us"),  # overflows the clock
    build_table(qc.Timeline(times=[0.0, 40000.0], deltas=[2, -2]), tick_s="1ms"),  # fits: 4e9 ticks
)

_actions = st.one_of(
    # whole valid sequences (so runs, overflow and long clocks are reached), then single requests
    st.tuples(st.sampled_from(["upload", "run"]), st.integers(0, len(FUZZ_TABLES) - 1)),
    st.tuples(st.just("begin"), st.integers(0, len(FUZZ_TABLES) - 1)),
    st.tuples(st.just("chunk"), st.integers(0, len(FUZZ_TABLES) - 1), st.integers(0, 6), st.integers(0, 6),
              st.none() | st.tuples(st.integers(0, 60), st.integers(0, 255))),
    st.tuples(st.just("verify"), st.integers(0, len(FUZZ_TABLES) - 1), st.booleans()),
    st.tuples(st.sampled_from(["arm", "stop", "open", "status", "trigger", "identify", "lost", "hw_trigger"])),
    st.tuples(st.just("start"), st.integers(0, 2)),
    st.tuples(st.just("read"), st.integers(0, 2), st.integers(0, 100), st.integers(0, 300)),
    st.tuples(st.just("advance"), st.sampled_from([0, 1, 100, 10**6, 10**10, CLOCK_MAX])),
    st.tuples(st.just("raw"), st.binary(max_size=40)),
)


def _check_invariants(device: Device) -> None:
    on = [[k for k in range(1, 17) if device.on[side][k]] for side in (0, 1)]
    assert not (on[0] and on[1]), "co-activation"
    assert device.level == len(on[0]) - len(on[1])
    assert 0 <= device.clock <= CLOCK_MAX
    Status.unpack(device.status().pack())  # always packable: no u32 overflow anywhere
    ticks = [r.tick for r in device.log]
    assert ticks == sorted(ticks)
    assert all(r.tick <= CLOCK_MAX for r in device.log)
    if device.state == DeviceState.IDLE:
        assert device.status().rows_expected == 0


@settings(max_examples=250, deadline=None)
@given(st.lists(_actions, max_size=25))
def test_stateful_fuzz_of_valid_and_invalid_uploads_never_breaks_the_invariants(actions):
    device = Device()
    seq = 0
    for action in actions:
        kind = action[0]
        seq = (seq + 1) % 0xFFFF
        if kind == "advance":
            device.advance(action[1])
        elif kind == "lost":
            device.link_lost()
        elif kind == "hw_trigger":
            device.trigger()
        elif kind == "raw":
            device.receive(action[1])
        elif kind in ("upload", "run"):
            table = FUZZ_TABLES[action[1]]
            steps = [(MsgType.BEGIN, table.header_bytes()),
                     (MsgType.CHUNK, struct.pack("<I", 0) + table.row_bytes()),
                     (MsgType.VERIFY, struct.pack("<I", table.checksum()))]
            if kind == "run":
                steps += [(MsgType.ARM, b""), (MsgType.START, b"\x00")]
            for request in steps:
                seq = (seq + 1) % 0xFFFF
                device.receive(encode_frame(request[0], seq, request[1], token=device.token))
        else:
            if kind == "begin":
                request = (MsgType.BEGIN, FUZZ_TABLES[action[1]].header_bytes())
            elif kind == "chunk":
                table = FUZZ_TABLES[action[1]]
                a, b = sorted((min(action[2], table.n_rows), min(action[3], table.n_rows)))
                payload = bytearray(struct.pack("<I", a) + table.row_bytes(a, b))
                if action[4] is not None and payload:
                    payload[action[4][0] % len(payload)] = action[4][1]
                request = (MsgType.CHUNK, bytes(payload))
            elif kind == "verify":
                crc = FUZZ_TABLES[action[1]].checksum() ^ (1 if action[2] else 0)
                request = (MsgType.VERIFY, struct.pack("<I", crc))
            elif kind == "start":
                request = (MsgType.START, bytes([action[1]]))
            elif kind == "read":
                request = (MsgType.READ, struct.pack("<BIH", *action[1:]))
            elif kind == "open":
                request = (MsgType.OPEN, open_payload(seq + 1, "fuzz"))
            else:
                request = (MsgType[kind.upper()], b"")
            replies = [f for f in FrameDecoder().feed(b"\x00" + device.receive(
                b"\x00" + encode_frame(request[0], seq, request[1], token=device.token)))
                if isinstance(f, Frame)]
            assert [r.seq for r in replies if r.seq != 0xFFFF] == [seq]
        _check_invariants(device)
    # whatever happened, OPEN and STOP are answered and leave every unit OFF
    for kind, payload in ((MsgType.OPEN, open_payload(0xFFFFFF, "last")), (MsgType.STOP, b"")):
        seq += 1
        wire = encode_frame(kind, seq, payload, token=device.token)
        (reply,) = [f for f in FrameDecoder().feed(device.receive(b"\x00" + wire))
                    if isinstance(f, Frame) and f.seq == seq]
        assert reply.type == kind | 0x80
        assert device.status().masks == (0, 0) and device.state == DeviceState.IDLE


# ---------------------------------------------------------------------- host and device agree
_raw_rows = st.lists(st.tuples(st.sampled_from([0, 0, 1, 3, 6]), st.sampled_from([0, 0, 1]), st.integers(1, 3),
                               st.integers(0, 1), st.integers(-3, 3)), min_size=1, max_size=6)


# level bounds and an initial level inside them, by construction (no draw is skipped)
_bounds_and_initial = st.sampled_from([(0, 16), (-16, 16), (-2, 3), (0, 2)]).flatmap(
    lambda b: st.tuples(st.just(b), st.sampled_from([v for v in (0, 1, 2, -1) if b[0] <= v <= b[1]])))


@settings(max_examples=400, deadline=None)
@given(_raw_rows, _bounds_and_initial, st.sampled_from([0, 0, 2, 5]))
def test_host_table_validation_and_device_row_checks_agree(raw, bounds_and_initial, min_ticks):
    """The reviewer's differential check: SwitchingTable accepts exactly what the device accepts."""
    (lo, hi), initial = bounds_and_initial
    tick, rows = 0, []
    for dt, a, u, s, lv in raw:
        tick += dt
        rows.append((tick, a, u, s, lv))
    columns = dict(zip(("tick", "actuator", "unit", "state", "level"), map(list, zip(*rows, strict=True)),
                       strict=True))
    try:
        SwitchingTable(**columns, initial_level=initial, min_level=lo, max_level=hi,
                       min_interval_s=min_ticks * 1e-5)
        host_ok = True
    except ValueError:
        host_ok = False
    device = Device(DeviceConfig(min_interval_ticks=0))
    host = Raw(device)
    mask = (1 << abs(initial)) - 1
    masks = (mask if initial > 0 else 0, mask if initial < 0 else 0)
    host.ok(MsgType.BEGIN, HEADER_STRUCT.pack(10_000, len(rows), initial, lo, hi, 16, *masks, min_ticks))
    reply = host(MsgType.CHUNK, struct.pack("<I", 0) + b"".join(ROW_STRUCT.pack(*r) for r in rows))
    assert (reply.type == MsgType.CHUNK | 0x80) == host_ok, Nak.unpack(reply.payload) if not host_ok else rows


@settings(max_examples=150, deadline=None)
@given(timelines(pair=False, max_events=8, min_gap=2e-4), st.sampled_from(["fixed", "fifo", "least_used"]),
       st.sampled_from([0, 20, 90, 150]), st.sampled_from(["10us", "20us"]))
def test_the_host_interval_check_predicts_the_device_exactly(tl, policy, device_min, tick):
    """check_table_for_device refuses a table iff the device would refuse its upload."""
    table = build_table(tl, tick_s=tick, policy=policy, min_interval_s=None)
    device = Device(DeviceConfig(min_interval_ticks=device_min))
    try:
        check_table_for_device(table, device.config.identity())
        host_ok = True
    except ValueError as error:
        host_ok = False
        assert "not sent" in str(error)
    host = Raw(device)
    host.ok(MsgType.BEGIN, table.header_bytes())
    accepted = all(host.chunk(table, a, min(a + ROWS_PER_CHUNK, table.n_rows)).type == 0x83
                   for a in range(0, table.n_rows, ROWS_PER_CHUNK))
    assert accepted == host_ok


# ---------------------------------------------------------------------- sessions and the cache
def test_open_ends_whatever_the_previous_host_left_running():
    table = build_table(pursuit_timeline(), policy="fifo")
    device = Device()
    host = Raw(device)
    host.start(table)
    device.advance(20_000)  # 0.2 s: inside the 12th pulse
    assert device.state == DeviceState.RUNNING and device.level == 1
    info = SessionInfo.unpack(Raw(device).ok(MsgType.OPEN))  # a new host, same seq numbers even
    assert info.found_state == DeviceState.RUNNING and info.found_masks[0] and info.session == 1
    assert device.state == DeviceState.IDLE and device.status().masks == (0, 0) and device.level == 0
    assert [r.safety for r in device.log][-1] and device.last_error == 0
    device.advance(10**6)
    assert device.state == DeviceState.IDLE and device.level == 0  # the old run never resumes


def test_a_late_stop_never_stops_the_next_run():
    """Protocol 2: the window refuses a late copy of an executed STOP (protocol 1 ran it again and
    cut the next run short)."""
    table = build_table(saccade_timeline())
    device = Device()
    host = Raw(device)
    host.ok(MsgType.OPEN)
    host.upload(table)
    host.ok(MsgType.ARM)
    stop = host.frame(MsgType.STOP)
    host.send(stop)
    host.run(table)
    assert device.level == 4
    late = FrameDecoder().feed(device.receive(stop))[0]  # the very same frame again, later
    assert Nak.unpack(late.payload).code == NakCode.STALE
    assert device.level == 4 and device.state == DeviceState.DONE


def test_the_last_request_and_its_nak_are_replayed_from_the_cache_even_after_link_loss():
    device = Device()
    arm = encode_frame(MsgType.ARM, 5)
    first, second = device.receive(arm), device.receive(arm)
    assert first == second and Nak.unpack(FrameDecoder().feed(first)[0].payload).code == NakCode.BAD_STATE
    assert device.frames_executed == 1
    device.link_lost()  # the session's window and cache survive a link loss: still not executed again
    assert device.receive(arm) == first and device.frames_executed == 1


def test_link_loss_resets_the_decoder_so_a_half_frame_does_not_spoil_the_next_session():
    device = Device()
    device.receive(encode_frame(MsgType.STATUS, 1)[:5])  # the cable goes mid-frame
    device.link_lost()
    (reply,) = FrameDecoder().feed(device.receive(encode_frame(MsgType.STATUS, 2)))
    assert reply.type == MsgType.STATUS | 0x80 and device.frame_errors == 0
    # without the reset the two pieces would have made one damaged frame
    other = Device()
    other.receive(encode_frame(MsgType.STATUS, 1)[:5])
    assert FrameDecoder().feed(other.receive(encode_frame(MsgType.STATUS, 2)))[0].type == MsgType.NAK


def test_requests_longer_than_the_device_max_payload_are_refused():
    table = build_table(pursuit_timeline(), policy="fifo")
    device = Device(DeviceConfig(max_payload=68))
    host = Raw(device)
    host.ok(MsgType.BEGIN, table.header_bytes())
    nak = Nak.unpack(host.chunk(table, 0, 9).payload)  # 4 + 72 bytes
    assert nak.code == NakCode.BAD_LENGTH and "max_payload 68" in nak.message
    assert host.chunk(table, 0, 8).type == MsgType.CHUNK | 0x80
    assert Identity.unpack(host.ok(MsgType.IDENTIFY)).max_payload == 68
    for bad in (11, 12, 23):  # BEGIN's 24-byte header must fit
        with pytest.raises(ValueError, match=rf"max_payload={bad} must be an integer in \[24, 244\]"):
            DeviceConfig(max_payload=bad)


def test_write_resources_arrive_in_order_and_bad_content_is_refused():
    got = []

    def writer(data: bytes) -> None:
        if data == b"bad":
            raise ValueError("not a plant")
        got.append(data)

    device = Device(writers={2: writer})
    host = Raw(device)
    head = struct.Struct("<BII")
    assert host.nak(MsgType.WRITE, head.pack(5, 0, 3) + b"abc").code == NakCode.BAD_RESOURCE
    host.ok(MsgType.WRITE, head.pack(2, 0, 6) + b"abc")
    assert host.nak(MsgType.WRITE, head.pack(2, 4, 6) + b"ef").code == NakCode.OUT_OF_ORDER
    assert struct.unpack("<BI", host.ok(MsgType.WRITE, head.pack(2, 3, 6) + b"def")) == (2, 6)
    assert got == [b"abcdef"]
    nak = host.nak(MsgType.WRITE, head.pack(2, 0, 3) + b"bad")
    assert nak.code == NakCode.BAD_DATA and "not a plant" in nak.message
    assert host.nak(MsgType.WRITE, b"\x02").code == NakCode.BAD_LENGTH


# ---------------------------------------------------------------- review 4b
def test_every_request_of_an_upload_fits_the_smallest_max_payload():
    table = build_table(pursuit_timeline(), policy="fifo")
    device = Device(DeviceConfig(max_payload=24))
    host = Raw(device)
    host.ok(MsgType.BEGIN, table.header_bytes())  # the largest fixed request: exactly 24 bytes
    for start in range(0, table.n_rows, 2):
        assert host.chunk(table, start, min(start + 2, table.n_rows)).type == MsgType.CHUNK | 0x80
    host.ok(MsgType.VERIFY, struct.pack("<I", table.checksum()))
    host.ok(MsgType.ARM)
    host.ok(MsgType.START, b"\x00")
    device.run_to_end()
    reply = host.ok(MsgType.READ, struct.pack("<BIH", 0, 0, 244))  # the device cuts it to one whole row
    assert len(reply) == 13 + ROW_STRUCT.size
    assert Identity.unpack(host.ok(MsgType.IDENTIFY)).max_payload == 24


def test_begin_and_open_start_a_fresh_log_and_count():
    table = build_table(saccade_timeline())
    device = Device()
    host = Raw(device)
    host.run(table)
    assert device.status().executed == table.n_rows
    host.upload(table)  # BEGIN: the last run's record goes with the table it ran
    assert device.status().executed == 0 and device.log == []
    assert host.ok(MsgType.READ, struct.pack("<BIH", 0, 0, 240))[5:9] == bytes(4)  # total 0
    # a run that holds units, then a new session: only its own OFF rows are in the log
    device = Device()
    host = Raw(device)
    host.run(table)
    Raw(device).ok(MsgType.OPEN)
    assert [(r.unit, r.state, r.level, r.safety) for r in device.log] == \
        [(1, 0, 3, True), (2, 0, 2, True), (3, 0, 1, True), (4, 0, 0, True)]
    assert device.status().executed == 4
    Raw(device).ok(MsgType.OPEN)  # nothing ON any more: an empty log
    assert device.log == [] and device.status().executed == 0


def test_an_open_is_executed_once_whatever_happened_since():
    """Protocol 2: OPEN carries a nonce; the current session's OPEN is answered from the cache
    however late it comes, an ended session's is refused STALE (protocol 1 executed a late OPEN
    again once anything had happened since, resetting the device mid-upload or mid-run)."""
    table = build_table(saccade_timeline())
    device = Device()
    Raw(device).run(table)
    opener = Raw(device)
    open_frame = opener.frame(MsgType.OPEN)
    first = device.receive(open_frame)
    info = SessionInfo.unpack(FrameDecoder().feed(first)[0].payload)
    opener.token = info.token
    assert info.found_state == DeviceState.DONE and info.session == 1
    opener.upload(table)
    device.link_lost()
    opener.upload(table)
    executed = device.frames_executed
    assert device.receive(open_frame) == first  # a late copy: the same answer, nothing executed
    assert device.frames_executed == executed and device.session == 1 and device.state == DeviceState.VERIFIED
    other = SessionInfo.unpack(Raw(device).ok(MsgType.OPEN))
    assert other.session == 2  # another nonce is another OPEN
    stale = Nak.unpack(FrameDecoder().feed(device.receive(open_frame))[0].payload)
    assert stale.code == NakCode.STALE and "ended session 1" in stale.message and device.session == 2


def test_units_switched_off_are_logged_in_any_state():
    table = build_table(saccade_timeline())
    device = Device()
    host = Raw(device)
    host.run(table)
    follow = build_table(qc.Timeline(times=[0.0], deltas=[-1], initial_level=4),
                         initial_units=table.final_units())
    host.ok(MsgType.BEGIN, follow.header_bytes())  # the next table's upload begins: the log is empty ...
    assert device.state == DeviceState.RECEIVING and device.log == []
    host.ok(MsgType.STOP)  # ... and a STOP now still records the four units it switched OFF
    assert [(r.unit, r.level, r.safety) for r in device.log] == [(1, 3, True), (2, 2, True), (3, 1, True),
                                                                 (4, 0, True)]
    assert device.status().executed == 4 and device.level == 0


# ---------------------------------------------------------------- issue 10: protocol 2
def test_a_burst_of_damage_gets_one_bad_frame_nak():
    device = Device()
    replies = FrameDecoder().feed(device.receive(b"\x01\x00" * 500 + encode_frame(MsgType.STATUS, 1)))
    naks = [r for r in replies if r.type == MsgType.NAK]
    assert len(naks) == 1 and Nak.unpack(naks[0].payload).detail == 500 and device.frame_errors == 500
    assert replies[-1].type == MsgType.STATUS | 0x80  # the valid frame after the burst is answered


def test_the_window_applies_before_the_first_open_and_anonymous_requests_only_read_or_stop():
    device = Device()
    first = Raw(device).ok(MsgType.STATUS)  # power-up: token 0 is the session (seq 1)
    assert Raw(device).ok(MsgType.STATUS) == first  # the same frame again: its cached reply
    late = Nak.unpack(Raw(device)(MsgType.IDENTIFY).payload)  # another request at seq 1: not newer
    assert late.code == NakCode.STALE and device.frames_executed == 1
    host = Raw(device)
    host.seq = 10
    host.ok(MsgType.OPEN)
    anonymous = Raw(device)  # token 0 once a session exists
    assert anonymous.ok(MsgType.STATUS) and anonymous.ok(MsgType.STATUS)  # executed every time
    assert anonymous.ok(MsgType.IDENTIFY) and anonymous(MsgType.STOP).type == MsgType.STOP | 0x80
    refused = Nak.unpack(anonymous(MsgType.ARM).payload)
    assert refused.code == NakCode.BAD_SESSION and "OPEN first" in refused.message
    other = Raw(device)
    other.token = device.token ^ 1
    wrong = Nak.unpack(other(MsgType.STATUS).payload)
    assert wrong.code == NakCode.BAD_SESSION and "not the current session" in wrong.message
    assert device.last_error == 0  # refusals that execute nothing leave the last error alone
