"""Framing (COBS + CRC-16) against independent implementations, and fuzzing the device parser."""

from __future__ import annotations

import struct

from hypothesis import given, settings
from hypothesis import strategies as st

from qcontrol.hardware import Device
from qcontrol.hardware.protocol import (
    IDEMPOTENT,
    MAX_PAYLOAD,
    DeviceState,
    Frame,
    FrameDecoder,
    FrameError,
    Identity,
    MsgType,
    NakCode,
    SessionInfo,
    cobs_decode,
    cobs_encode,
    crc16,
    crc32,
    encode_frame,
)

FAST = settings(max_examples=60, deadline=None)


def reference_cobs(data: bytes) -> bytes:
    """COBS written the pointer-patching way (independent of the library's block loop)."""
    out = bytearray([0])
    code_index, code = 0, 1
    for byte in data:
        if byte:
            out.append(byte)
            code += 1
        if not byte or code == 0xFF:
            out[code_index] = code
            code_index, code = len(out), 1
            out.append(0)
    out[code_index] = code
    return bytes(out)


def reference_crc16(data: bytes) -> int:
    """Bitwise CRC-16/CCITT-FALSE."""
    crc = 0xFFFF
    for byte in data:
        crc ^= byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) if crc & 0x8000 else crc << 1
            crc &= 0xFFFF
    return crc


@FAST
@given(st.binary(max_size=700))
def test_cobs_matches_the_reference_and_round_trips(data):
    encoded = cobs_encode(data)
    assert encoded == reference_cobs(data)
    assert 0 not in encoded
    assert len(encoded) <= len(data) + len(data) // 254 + 1
    assert cobs_decode(encoded) == data


def test_cobs_known_vectors_and_invalid_input():
    vectors = {b"": b"\x01", b"\x00": b"\x01\x01", b"\x00\x00": b"\x01\x01\x01",
               b"\x11\x22\x00\x33": b"\x03\x11\x22\x02\x33",
               bytes(range(1, 255)): b"\xff" + bytes(range(1, 255)) + b"\x01"}
    for raw, encoded in vectors.items():
        assert cobs_encode(raw) == encoded
        assert cobs_decode(encoded) == raw
    assert cobs_decode(b"\x05\x11") is None  # block runs past the end
    assert cobs_decode(b"\x03\x00\x11") is None  # zero inside a block


@FAST
@given(st.binary(max_size=300))
def test_crc16_matches_a_bitwise_implementation(data):
    assert crc16(data) == reference_crc16(data)


def reference_crc32(data: bytes) -> int:
    """Bitwise CRC-32/ISO-HDLC: reflected poly 0xEDB88320, init and final XOR 0xFFFFFFFF."""
    crc = 0xFFFFFFFF
    for byte in data:
        crc ^= byte
        for _ in range(8):
            crc = (crc >> 1) ^ 0xEDB88320 if crc & 1 else crc >> 1
    return crc ^ 0xFFFFFFFF


@FAST
@given(st.binary(max_size=300), st.binary(max_size=50))
def test_crc32_matches_a_bitwise_implementation_and_continues(head, tail):
    assert crc32(head + tail) == reference_crc32(head + tail) == crc32(tail, crc32(head))


def test_session_and_identity_payloads_round_trip():
    info = SessionInfo(2**32 - 1, DeviceState.WAIT_TRIGGER, (0xFFFF, 0), 15, token=2**32 - 1,
                       found_host="h" * 48)
    assert SessionInfo.unpack(info.pack()) == info
    ident = Identity(9, 2, 32, 2500, 2**32 - 1, 360, "x" * 300, max_payload=12)
    back = Identity.unpack(ident.pack())
    assert back.max_payload == 12 and back.rows_per_chunk == 1 and len(back.name) < 248
    assert {MsgType(t).name for t in IDEMPOTENT} == {"OPEN", "IDENTIFY", "STATUS", "STOP", "READ"}


@FAST
@given(st.lists(st.tuples(st.integers(0, 255), st.integers(0, 0xFFFF), st.binary(max_size=MAX_PAYLOAD)),
                min_size=1, max_size=6), st.data())
def test_frames_survive_arbitrary_splitting(frames, data):
    wire = b"".join(encode_frame(t, s, p) for t, s, p in frames)
    cuts = sorted(data.draw(st.lists(st.integers(0, len(wire)), max_size=8)))
    decoder, got = FrameDecoder(), []
    for a, b in zip([0, *cuts], [*cuts, len(wire)], strict=True):
        got += decoder.feed(wire[a:b])
    assert got == [Frame(2, t, s, p) for t, s, p in frames]


@FAST
@given(st.binary(max_size=600), st.integers(0, 0xFFFF))
def test_decoder_resynchronises_after_garbage(garbage, seq):
    decoder = FrameDecoder()
    out = decoder.feed(garbage)
    assert all(isinstance(x, (Frame, FrameError)) for x in out)
    good = decoder.feed(b"\x00" + encode_frame(MsgType.STATUS, seq))
    assert good[-1] == Frame(2, MsgType.STATUS, seq, b"")


def test_single_bit_errors_are_detected():
    wire = encode_frame(MsgType.CHUNK, 42, bytes(range(1, 200)))
    for position in range(len(wire) - 1):
        for bit in (0x01, 0x80):
            damaged = bytearray(wire)
            damaged[position] ^= bit
            result = FrameDecoder().feed(bytes(damaged) + b"\x00")
            assert not any(isinstance(x, Frame) for x in result), (position, bit)


def test_overlong_input_without_delimiter_is_dropped_once():
    decoder = FrameDecoder()
    errors = decoder.feed(b"\x01" * 2000)
    assert [type(e) for e in errors] == [FrameError]
    assert decoder.feed(b"\x00" + encode_frame(MsgType.STATUS, 1))[-1].seq == 1


def _replies(data: bytes) -> list:
    return [x for x in FrameDecoder().feed(data) if isinstance(x, Frame)]


@settings(max_examples=200, deadline=None)
@given(st.binary(max_size=400))
def test_fuzz_random_bytes_never_crash_the_device(data):
    device = Device()
    out = device.receive(data)
    assert all(isinstance(x, Frame) for x in FrameDecoder().feed(out))
    assert device.state.name in ("IDLE", "RECEIVING", "RECEIVED")
    assert not device.log and device.level == 0
    reply = _replies(device.receive(b"\x00" + encode_frame(MsgType.STATUS, 9)))
    assert reply[-1].type == MsgType.STATUS | 0x80


@settings(max_examples=300, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 255), st.binary(max_size=60)), max_size=12))
def test_fuzz_well_framed_random_requests_each_get_one_reply(requests):
    device = Device()
    for seq, (kind, payload) in enumerate(requests):
        replies = _replies(device.receive(encode_frame(kind, seq, payload)))
        assert len(replies) == 1 and replies[0].seq == seq
        assert replies[0].type in (kind | 0x80, MsgType.NAK)
    # whatever happened, STOP is answered and leaves every unit OFF
    replies = _replies(device.receive(encode_frame(MsgType.STOP, 999)))
    assert replies[0].type == MsgType.STOP | 0x80
    assert device.status().masks == (0, 0) and device.level == 0


def test_version_and_unknown_type_are_refused():
    device = Device()
    (nak,) = _replies(device.receive(encode_frame(MsgType.STATUS, 1, version=1)))  # a protocol-1 host
    assert nak.type == MsgType.NAK and struct.unpack("<BBI", nak.payload[:6])[1:] == (NakCode.BAD_VERSION, 1)
    (nak,) = _replies(device.receive(encode_frame(MsgType.STATUS, 1, version=3)))
    assert nak.type == MsgType.NAK and struct.unpack("<BBI", nak.payload[:6])[1:] == (NakCode.BAD_VERSION, 3)
    (nak,) = _replies(device.receive(encode_frame(0x55, 2)))
    assert b"unknown message type 0x55" in nak.payload
