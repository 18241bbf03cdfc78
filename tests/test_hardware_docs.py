"""docs/protocol.md is checked against the reference device: the worked frame, every cell
of the per-state acceptance table, the CRC parameters and the frame size bound."""

from __future__ import annotations

import itertools
import re
import struct
from pathlib import Path

import pytest
from test_export_timelines import pursuit_timeline

from qcontrol import Timeline
from qcontrol.export import build_table
from qcontrol.export.wire import ROW_STRUCT
from qcontrol.hardware import Device
from qcontrol.hardware.protocol import (
    MAX_FRAME,
    MAX_PACKET,
    MAX_PAYLOAD,
    DeviceState,
    FrameDecoder,
    FrameError,
    MsgType,
    Nak,
    NakCode,
    cobs_encode,
    crc16,
    crc32,
    encode_frame,
    open_payload,
)

DOC = (Path(__file__).resolve().parents[1] / "docs" / "protocol.md").read_text(encoding="utf-8")
TABLE = build_table(pursuit_timeline(), policy="fifo")  # 39 rows from tick 0 to 0.342 s: two chunks or more


def _section(marker: str) -> str:
    start = DOC.index(marker)
    return DOC[start:]


def _hex_line(block: str, label: str) -> bytes:
    line = next(x for x in block.splitlines() if x.startswith(label + " "))
    pairs = re.findall(r"\b[0-9a-f]{2}\b", line[len(label):].split("(")[0])
    return bytes(int(p, 16) for p in pairs)


def test_the_worked_frame_is_what_the_code_sends():
    block = _section("<!-- worked-frame")
    token = 0x0A0B0C0D
    payload = struct.pack("<I", 0) + ROW_STRUCT.pack(1200, 0, 2, 1, 2)
    wire = encode_frame(MsgType.CHUNK, 0x0102, payload, token=token)
    body = struct.pack("<BBHI", 2, MsgType.CHUNK, 0x0102, token) + payload
    packet = body + struct.pack("<H", crc16(body))
    assert _hex_line(block, "packet") == packet
    assert _hex_line(block, "wire") == wire
    assert f"crc16 = 0x{crc16(body):04x}" in block
    # the reply shown is the reference device's answer to that frame in that session, for a table
    # whose first row it is (level 1 -> 2 at 12 ms: unit 2 ON in the fixed order)
    table = build_table(Timeline(times=[0.012], deltas=[1], initial_level=1))
    assert table.row_bytes(0, 1) == ROW_STRUCT.pack(1200, 0, 2, 1, 2)
    device = Device(new_token=lambda: token)
    device.receive(encode_frame(MsgType.OPEN, 0x0100, open_payload(1, "docs")))
    device.receive(encode_frame(MsgType.BEGIN, 0x0101, table.header_bytes(), token=token))
    assert device.receive(wire) == _hex_line(block, "reply")


def test_every_test_named_here_exists():
    """Every promise names its test as [file::test]: each must be a test function of that file."""
    tests = Path(__file__).resolve().parent
    named = re.findall(r"\b([a-z_]+)::(test_[a-z0-9_]+)", DOC)
    assert len(named) > 60
    for module, test in named:
        source = (tests / f"test_hardware_{module}.py").read_text(encoding="utf-8")
        assert re.search(rf"^def {test}\(", source, re.M), f"{module}::{test} is named in docs/protocol.md"


def test_crc_parameters_and_check_values_in_the_document():
    assert crc16(b"123456789") == 0x29B1 and "**0x29B1**" in DOC
    assert crc32(b"123456789") == 0xCBF43926 and "**0xCBF43926**" in DOC
    for text in ("polynomial 0x1021, init 0xFFFF", "polynomial 0x04C11DB7", "init 0xFFFFFFFF",
                 "final XOR 0xFFFFFFFF", "115200 baud", "8N1", "no flow control", "**0.5 s**", "**3 times**"):
        assert text in DOC, text


def test_the_frame_size_bound():
    assert MAX_FRAME == 257 and "at most 257 bytes on the wire" in DOC
    largest = encode_frame(0x03, 0x0101, b"\x01" * MAX_PAYLOAD, token=0x01010101)  # no zero byte: worst case
    assert len(largest) == MAX_FRAME and len(cobs_encode(b"\x01" * MAX_PACKET)) == MAX_FRAME - 1
    assert FrameDecoder().feed(largest)[0].payload == b"\x01" * MAX_PAYLOAD
    errors = FrameDecoder().feed(b"\x01" * MAX_FRAME + b"\x00")
    assert [type(e) for e in errors] == [FrameError]


# ---------------------------------------------------------------------- acceptance table
def _acceptance_table() -> tuple[list[str], dict[str, list[str]]]:
    after = _section("<!-- acceptance-table").splitlines()
    first = next(i for i, x in enumerate(after) if x.startswith("|"))
    lines = list(itertools.takewhile(lambda x: x.startswith("|"), after[first:]))
    header = [c.strip() for c in lines[0].strip("|").split("|")]
    rows = {}
    for line in lines[2:]:
        cells = [c.strip() for c in line.strip("|").split("|")]
        rows[cells[0]] = cells[1:]
    return header[1:], rows


STATES, CELLS = _acceptance_table()


class _Host:
    def __init__(self, device: Device) -> None:
        self.device, self.seq = device, 0

    def __call__(self, kind: int, payload: bytes = b""):
        self.seq += 1
        (reply,) = FrameDecoder().feed(self.device.receive(encode_frame(kind, self.seq, payload,
                                                                        token=self.device.token)))
        return reply

    def ok(self, kind: int, payload: bytes = b"") -> None:
        reply = self(kind, payload)
        assert reply.type == kind | 0x80, Nak.unpack(reply.payload)


def _chunk(start: int, stop: int, *, offset: int | None = None, bad: bool = False) -> bytes:
    rows = bytearray(TABLE.row_bytes(start, stop))
    if bad:
        rows[7] = (rows[7] + 5) % 256  # the first row's level column
    return struct.pack("<I", start if offset is None else offset) + bytes(rows)


def _device_in(state: str) -> tuple[Device, _Host]:
    device = Device()
    host = _Host(device)
    host.ok(MsgType.OPEN, open_payload(0xD0C5, "docs"))  # requests of a session
    steps = ["IDLE", "RECEIVING", "RECEIVED", "VERIFIED", "ARMED"]
    if state in steps[1:] or state in ("WAIT_TRIGGER", "RUNNING", "DONE"):
        host.ok(MsgType.BEGIN, TABLE.header_bytes())
        host.ok(MsgType.CHUNK, _chunk(0, 10))
    if state in steps[2:] or state in ("WAIT_TRIGGER", "RUNNING", "DONE"):
        host.ok(MsgType.CHUNK, _chunk(10, TABLE.n_rows))
    if state in steps[3:] or state in ("WAIT_TRIGGER", "RUNNING", "DONE"):
        host.ok(MsgType.VERIFY, struct.pack("<I", TABLE.checksum()))
    if state in steps[4:] or state in ("WAIT_TRIGGER", "RUNNING", "DONE"):
        host.ok(MsgType.ARM)
    if state == "WAIT_TRIGGER":
        host.ok(MsgType.START, b"\x01")
    if state in ("RUNNING", "DONE"):
        host.ok(MsgType.START, b"\x00")
        device.advance(1000)  # 10 ms: some rows done, most to come
    if state == "DONE":
        device.run_to_end()
    assert device.state.name == state
    return device, host


def _request(name: str, device: Device) -> tuple[int, bytes]:
    received = device.status().rows_received
    nxt = (received, min(received + 5, TABLE.n_rows)) if received < TABLE.n_rows else (0, 1)
    offset = received if received else None
    return {
        "OPEN": (MsgType.OPEN, open_payload(0xC0FFEE, "docs")),
        "IDENTIFY": (MsgType.IDENTIFY, b""),
        "STATUS": (MsgType.STATUS, b""),
        "READ log": (MsgType.READ, struct.pack("<BIH", 0, 0, 64)),
        "STOP": (MsgType.STOP, b""),
        "BEGIN": (MsgType.BEGIN, TABLE.header_bytes()),
        "CHUNK next rows": (MsgType.CHUNK, _chunk(*nxt, offset=offset)),
        "CHUNK wrong offset": (MsgType.CHUNK, _chunk(*nxt, offset=received + 3)),
        "CHUNK bad row": (MsgType.CHUNK, _chunk(*nxt, offset=offset, bad=True)),
        "VERIFY right CRC": (MsgType.VERIFY, struct.pack("<I", TABLE.checksum())),
        "VERIFY wrong CRC": (MsgType.VERIFY, struct.pack("<I", TABLE.checksum() ^ 1)),
        "ARM": (MsgType.ARM, b""),
        "START now": (MsgType.START, b"\x00"),
        "START on trigger": (MsgType.START, b"\x01"),
        "TRIGGER": (MsgType.TRIGGER, b""),
    }[name]


def test_the_acceptance_table_covers_every_request_and_state():
    assert STATES == [s.name for s in DeviceState]
    assert {MsgType(_request(name, Device())[0]).name for name in CELLS} == \
        {t.name for t in MsgType} - {"NAK", "WRITE"}


@pytest.mark.parametrize(("request_name", "state"), [(r, s) for r in CELLS for s in STATES],
                         ids=[f"{r}-{s}" for r in CELLS for s in STATES])
def test_every_cell_of_the_acceptance_table(request_name, state):
    cell = CELLS[request_name][STATES.index(state)]
    device, host = _device_in(state)
    kind, payload = _request(request_name, device)
    reply = host(kind, payload)
    if "→" in cell:
        code, after = (x.strip() for x in cell.split("→"))
    elif cell in NakCode.__members__:
        code, after = cell, state
    else:
        code, after = None, state if cell == "=" else cell
    if code is None:
        assert reply.type == kind | 0x80, Nak.unpack(reply.payload) if reply.type == MsgType.NAK else reply
    else:
        assert reply.type == MsgType.NAK and Nak.unpack(reply.payload).code_name == code
    assert device.state.name == after
