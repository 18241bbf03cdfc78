"""The binary protocol between the host and the PZT driver (documented in docs/protocol.md).

Framing
-------
``packet = version u8 | type u8 | seq u16 | token u32 | payload | crc u16`` (all
little-endian), ``crc`` = CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF, as
:func:`binascii.crc_hqx`) over everything before it; ``token`` is the session token the
device handed out at ``OPEN`` (0 before any session).  The packet is COBS-encoded (so it holds no zero byte) and
terminated by a single ``0x00``; a receiver resynchronises at the next zero after any
damage.  Packets are at most :data:`MAX_PACKET` bytes, so a frame on the wire is at most
:data:`MAX_FRAME` bytes (COBS adds one code byte per started 254-byte block: 254 + 2,
plus the delimiter).

Every request carries its session's token and a sequence number newer than the last one
the device executed in that session (serial-number arithmetic modulo 2^16); the reply
echoes both.  The device executes a request at most once: the exact frame it executed
last is answered from its reply cache (a retransmission after a lost reply), anything at
or below the last executed seq is refused ``NAK STALE`` (a late duplicate), a frame with
another session's token ``NAK BAD_SESSION`` (naming the host that took over).  ``OPEN``
carries a host nonce, so a late copy of it is never executed twice either.  A frame that
fails its CRC is answered with ``NAK BAD_FRAME`` on seq :data:`SEQ_UNKNOWN` (one NAK per
burst), after which the host resends with a back-off.  See docs/protocol.md.

Everything here is pure: encoders return bytes, :class:`FrameDecoder` is fed bytes and
returns frames; it never raises on input, whatever the bytes.
"""

from __future__ import annotations

import binascii
import struct
import zlib
from dataclasses import dataclass
from enum import IntEnum

__all__ = [
    "IDEMPOTENT",
    "MAX_FRAME",
    "MAX_PACKET",
    "MAX_PAYLOAD",
    "PROTOCOL_VERSION",
    "RESOURCE_LOG",
    "RESOURCE_PLANT",
    "RESOURCE_SIMULATION",
    "ROWS_PER_CHUNK",
    "SEQ_UNKNOWN",
    "ANONYMOUS",
    "HEADER_SIZE",
    "MAX_HOST_NAME",
    "seq_newer",
    "DeviceState",
    "Frame",
    "FrameDecoder",
    "FrameError",
    "Identity",
    "MsgType",
    "Nak",
    "NakCode",
    "SessionInfo",
    "Status",
    "cobs_decode",
    "cobs_encode",
    "crc16",
    "crc32",
    "encode_frame",
    "nak_code_name",
    "open_payload",
]

#: version 2 (this): session token in every frame, per-session sequence window, OPEN nonce,
#: STATUS session number, READ checksum.  Version 1 had no token (late duplicates could run twice).
PROTOCOL_VERSION = 2
MAX_PACKET = 254  # version + type + seq + token + payload + crc
MAX_FRAME = MAX_PACKET + 2 + 1  # COBS: 254 bytes -> 256 (two code bytes), + the 0x00 delimiter
HEADER_SIZE = 8  # version u8, type u8, seq u16, token u32
MAX_PAYLOAD = MAX_PACKET - HEADER_SIZE - 2
#: longest host name an OPEN may carry (ASCII bytes after the nonce)
MAX_HOST_NAME = 48
ROWS_PER_CHUNK = (MAX_PAYLOAD - 4) // 8  # CHUNK = offset u32 + 8-byte rows -> 30 rows
SEQ_UNKNOWN = 0xFFFF
MAGIC = b"QCPZ"
#: READ resource: the executed-transition log of the current / last run (every device)
RESOURCE_LOG = 0
#: READ resource of the emulator: JSON report of the simulated response to the last run
RESOURCE_SIMULATION = 1
#: WRITE resource of the emulator: JSON plant (``Plant.to_dict``) to simulate this session's runs on
RESOURCE_PLANT = 2


class MsgType(IntEnum):
    """Message types; a reply's type is the request's ``| 0x80``, ``NAK`` is 0xFF."""

    IDENTIFY = 0x01
    BEGIN = 0x02
    CHUNK = 0x03
    VERIFY = 0x04
    ARM = 0x05
    START = 0x06
    STOP = 0x07
    STATUS = 0x08
    READ = 0x09
    TRIGGER = 0x0A
    OPEN = 0x0B
    WRITE = 0x0C
    NAK = 0xFF


#: requests that change nothing but the units (STOP: all OFF) or nothing at all; kept for
#: callers of protocol 1 (in protocol 2 every request of a session goes through the window)
IDEMPOTENT = frozenset({MsgType.OPEN, MsgType.IDENTIFY, MsgType.STATUS, MsgType.STOP, MsgType.READ})
#: requests a device also accepts without a session token once a session exists (token 0):
#: a probe or a panic button outside the session; they are executed every time
ANONYMOUS = frozenset({MsgType.IDENTIFY, MsgType.STATUS, MsgType.STOP, MsgType.READ})


class NakCode(IntEnum):
    """Why a device refused a request (``NAK`` payload)."""

    BAD_FRAME = 1
    BAD_VERSION = 2
    UNKNOWN_TYPE = 3
    BAD_LENGTH = 4
    BAD_STATE = 5
    TOO_LARGE = 6
    BAD_TICK = 7
    OUT_OF_ORDER = 8
    BAD_ROW = 9
    INCOMPLETE = 10
    BAD_CHECKSUM = 11
    STATE_MISMATCH = 12
    BAD_RESOURCE = 13
    BAD_BOUNDS = 14
    LINK_LOST = 15
    BAD_DATA = 16
    BAD_SESSION = 17
    STALE = 18


class DeviceState(IntEnum):
    """Device states (see the state diagram in docs/protocol.md)."""

    IDLE = 0
    RECEIVING = 1
    RECEIVED = 2
    VERIFIED = 3
    ARMED = 4
    WAIT_TRIGGER = 5
    RUNNING = 6
    DONE = 7


def crc16(data: bytes) -> int:
    """CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF, no reflection, no final xor).

    Examples
    --------
    >>> from qcontrol.hardware.protocol import crc16
    >>> hex(crc16(b"123456789"))  # the catalogue check value of CRC-16/CCITT-FALSE
    '0x29b1'
    """
    return binascii.crc_hqx(data, 0xFFFF)


def crc32(data: bytes, value: int = 0) -> int:
    """CRC-32/ISO-HDLC (``zlib.crc32``): the table checksum VERIFY compares.

    Parameters: width 32, poly 0x04C11DB7 (reflected 0xEDB88320), init 0xFFFFFFFF,
    reflected in and out, final XOR 0xFFFFFFFF; ``value`` continues a running CRC.

    Examples
    --------
    >>> from qcontrol.hardware.protocol import crc32
    >>> hex(crc32(b"123456789"))  # the catalogue check value of CRC-32/ISO-HDLC
    '0xcbf43926'
    >>> crc32(b"6789", crc32(b"12345")) == crc32(b"123456789")
    True
    """
    return zlib.crc32(data, value) & 0xFFFFFFFF


def seq_newer(seq: int, last: int | None) -> bool:
    """Whether ``seq`` is newer than ``last`` in serial-number arithmetic modulo 2^16.

    ``1 <= (seq - last) mod 65536 <= 32767`` (RFC 1982); ``last=None`` (nothing executed
    yet in the session) accepts any seq.  A device refuses ``NAK STALE`` whatever is not
    newer than the last request it executed.

    Examples
    --------
    >>> from qcontrol.hardware.protocol import seq_newer
    >>> seq_newer(6, 5), seq_newer(5, 5), seq_newer(4, 5), seq_newer(1, 0xFFFE), seq_newer(9, None)
    (True, False, False, True, True)
    """
    if last is None:
        return True
    return 1 <= (seq - last) % 0x10000 <= 0x7FFF


def cobs_encode(data: bytes) -> bytes:
    """Consistent Overhead Byte Stuffing (Cheshire & Baker 1999): no zero bytes out.

    Examples
    --------
    >>> from qcontrol.hardware.protocol import cobs_encode
    >>> cobs_encode(b"\\x11\\x22\\x00\\x33").hex()
    '0311220233'
    """
    out = bytearray()
    block = bytearray()
    for byte in data:
        if byte == 0:
            out.append(len(block) + 1)
            out += block
            block.clear()
        else:
            block.append(byte)
            if len(block) == 254:
                out.append(255)
                out += block
                block.clear()
    out.append(len(block) + 1)
    out += block
    return bytes(out)


def cobs_decode(data: bytes) -> bytes | None:
    """Inverse of :func:`cobs_encode`; ``None`` if ``data`` is not valid COBS.

    Examples
    --------
    >>> from qcontrol.hardware.protocol import cobs_decode, cobs_encode
    >>> cobs_decode(cobs_encode(b"\\x00\\x01\\x00")) == b"\\x00\\x01\\x00", cobs_decode(b"\\x05\\x01")
    (True, None)
    """
    out = bytearray()
    i, n = 0, len(data)
    while i < n:
        code = data[i]
        if code == 0 or i + code > n:
            return None
        block = data[i + 1 : i + code]
        if 0 in block:
            return None
        out += block
        i += code
        if code != 255 and i < n:
            out.append(0)
    return bytes(out)


@dataclass(frozen=True)
class Frame:
    """A decoded, CRC-checked packet.

    Examples
    --------
    >>> from qcontrol.hardware.protocol import FrameDecoder, MsgType, encode_frame
    >>> FrameDecoder().feed(encode_frame(MsgType.STATUS, 7, b"hi", token=0x1234))
    [Frame(version=2, type=8, seq=7, payload=b'hi', token=4660)]
    """

    version: int
    type: int
    seq: int
    payload: bytes
    token: int = 0


@dataclass(frozen=True)
class FrameError:
    """A damaged frame the decoder dropped (bad COBS, bad CRC, too short or too long).

    Examples
    --------
    >>> from qcontrol.hardware.protocol import FrameDecoder
    >>> FrameDecoder().feed(bytes([5, 1, 0]))   # a COBS code pointing past the delimiter
    [FrameError(reason='invalid COBS encoding')]
    """

    reason: str


def encode_frame(msg_type: int, seq: int, payload: bytes = b"", *, version: int = PROTOCOL_VERSION,
                 token: int = 0) -> bytes:
    """COBS-encoded, CRC-protected, zero-terminated frame (``token``: the session token).

    ``version=1`` encodes the old header without a token (only to test that a device
    refuses it).

    Examples
    --------
    >>> from qcontrol.hardware.protocol import FrameDecoder, MsgType, encode_frame
    >>> wire = encode_frame(MsgType.STATUS, 7)
    >>> wire.endswith(b"\\x00") and b"\\x00" not in wire[:-1]
    True
    >>> FrameDecoder().feed(wire)[0].seq
    7
    """
    if not 0 <= seq <= 0xFFFF:
        raise ValueError(f"{seq=} must fit 16 bits")
    if not 0 <= token <= 0xFFFFFFFF:
        raise ValueError(f"{token=} must fit 32 bits")
    if len(payload) > MAX_PAYLOAD:
        raise ValueError(f"payload of {len(payload)} bytes exceeds MAX_PAYLOAD={MAX_PAYLOAD}")
    head = struct.pack("<BBH", version, int(msg_type), seq) if version == 1 else \
        struct.pack("<BBHI", version, int(msg_type), seq, token)
    body = head + bytes(payload)
    return cobs_encode(body + struct.pack("<H", crc16(body))) + b"\x00"


class FrameDecoder:
    """Incremental frame parser: ``feed(bytes) -> [Frame | FrameError, ...]``; never raises.

    Bytes accumulate until a zero delimiter; an over-long run without a delimiter is
    dropped (reported once) and the decoder resynchronises at the next zero.

    Examples
    --------
    >>> from qcontrol.hardware.protocol import FrameDecoder, encode_frame
    >>> d = FrameDecoder()
    >>> wire = encode_frame(0x08, 1) + b"\\x13\\x37\\x00" + encode_frame(0x08, 2)
    >>> [type(x).__name__ for x in d.feed(wire[:5]) + d.feed(wire[5:])]
    ['Frame', 'FrameError', 'Frame']
    """

    def __init__(self, max_packet: int = MAX_PACKET) -> None:
        self._buffer = bytearray()
        self._overflow = False
        self._limit = max_packet + max_packet // 254 + 2

    def feed(self, data: bytes) -> list[Frame | FrameError]:
        """Decode ``data`` (any split of the stream); complete frames and errors, in order.

        Examples
        --------
        >>> from qcontrol.hardware.protocol import FrameDecoder, encode_frame
        >>> wire = encode_frame(0x08, 3)
        >>> d = FrameDecoder(); d.feed(wire[:2]), d.feed(wire[2:])[0].seq
        ([], 3)
        """
        out: list[Frame | FrameError] = []
        start = 0
        data = bytes(data)
        while True:
            zero = data.find(b"\x00", start)
            if zero < 0:
                self._append(data[start:], out)
                return out
            self._append(data[start:zero], out)
            if self._overflow:
                self._overflow = False
            elif self._buffer:
                out.append(self._parse(bytes(self._buffer)))
            self._buffer.clear()
            start = zero + 1

    def _append(self, piece: bytes, out: list[Frame | FrameError]) -> None:
        if self._overflow or not piece:
            return
        self._buffer += piece
        if len(self._buffer) > self._limit:
            self._buffer.clear()
            self._overflow = True
            out.append(FrameError("frame too long (no delimiter)"))

    @staticmethod
    def _parse(encoded: bytes) -> Frame | FrameError:
        packet = cobs_decode(encoded)
        if packet is None:
            return FrameError("invalid COBS encoding")
        if len(packet) < 6:
            return FrameError(f"packet of {len(packet)} bytes is too short")
        if len(packet) > MAX_PACKET:
            return FrameError(f"packet of {len(packet)} bytes is too long")
        (crc,) = struct.unpack("<H", packet[-2:])
        if crc != crc16(packet[:-2]):
            return FrameError("CRC mismatch")
        version, msg_type, seq = struct.unpack("<BBH", packet[:4])
        if version == 1:  # the old header (no token): decoded so a device can refuse BAD_VERSION
            return Frame(version, msg_type, seq, packet[4:-2])
        if len(packet) < HEADER_SIZE + 2:
            return FrameError(f"packet of {len(packet)} bytes is too short")
        (token,) = struct.unpack_from("<I", packet, 4)
        return Frame(version, msg_type, seq, packet[HEADER_SIZE:-2], token)


# ---------------------------------------------------------------------- payloads
_IDENTITY = struct.Struct("<4sBIBBIIHI")
_STATUS = struct.Struct("<BIIIbIIIIIBI")
_NAK = struct.Struct("<BBI")
_SESSION = struct.Struct("<IIBIIB")
_OPEN = struct.Struct("<I")


@dataclass(frozen=True)
class Identity:
    """Reply to IDENTIFY: who the device is and what it accepts.

    ``max_payload`` is the largest request payload the device takes (the host sizes its
    CHUNKs by it); ``actuators`` must be 2 and ``protocol`` :data:`PROTOCOL_VERSION` for
    this host to talk to it.

    Examples
    --------
    >>> from qcontrol.hardware.protocol import Identity
    >>> i = Identity(7, 2, 16, 10_000, 4096, 90, "emulator", max_payload=68)
    >>> Identity.unpack(i.pack()) == i, i.rows_per_chunk
    (True, 8)
    """

    device_id: int
    actuators: int
    units_per_actuator: int
    tick_ns: int
    max_rows: int
    min_interval_ticks: int
    name: str
    protocol: int = PROTOCOL_VERSION
    max_payload: int = MAX_PAYLOAD

    @property
    def rows_per_chunk(self) -> int:
        """Rows per CHUNK this host sends to the device (``(max_payload - 4) // 8``, ≤ 30)."""
        return max(0, (min(self.max_payload, MAX_PAYLOAD) - 4) // 8)

    def pack(self) -> bytes:
        """The IDENTIFY reply payload.

        Examples
        --------
        >>> from qcontrol.hardware.protocol import Identity
        >>> payload = Identity(7, 2, 16, 10_000, 4096, 90, "emu").pack()
        >>> payload[:4], len(payload)   # magic, then the fixed fields and the name
        (b'QCPZ', 28)
        """
        head = _IDENTITY.pack(MAGIC, self.protocol, self.device_id, self.actuators,
                              self.units_per_actuator, self.tick_ns, self.max_rows, self.max_payload,
                              self.min_interval_ticks)
        return head + self.name.encode("ascii", "replace")[: MAX_PAYLOAD - _IDENTITY.size]

    @classmethod
    def unpack(cls, payload: bytes) -> Identity:
        """Parse an IDENTIFY reply payload (``ValueError`` if it is not one of ours).

        Examples
        --------
        >>> from qcontrol.hardware.protocol import Identity
        >>> Identity.unpack(Identity(7, 2, 16, 10_000, 4096, 90, "emu").pack()).name
        'emu'
        >>> Identity.unpack(b"ELSE" + bytes(30))
        Traceback (most recent call last):
        ...
        ValueError: the device answered with magic b'ELSE', not b'QCPZ': not a qcontrol PZT driver
        """
        if len(payload) < _IDENTITY.size:
            raise ValueError(f"IDENTITY payload of {len(payload)} bytes is too short")
        magic, protocol, device_id, actuators, units, tick_ns, max_rows, max_payload, min_ticks = \
            _IDENTITY.unpack(payload[: _IDENTITY.size])
        if magic != MAGIC:
            raise ValueError(f"the device answered with magic {magic!r}, not {MAGIC!r}: not a qcontrol "
                             "PZT driver")
        name = payload[_IDENTITY.size :].decode("ascii", "replace")
        return cls(device_id, actuators, units, tick_ns, max_rows, min_ticks, name, protocol, max_payload)


def open_payload(nonce: int, host: str = "") -> bytes:
    """The OPEN request payload: the host's nonce u32 (nonzero, fresh per session) and its name.

    The device answers a repeated OPEN with the same nonce from its cache (never opening a
    second session), and refuses ``NAK STALE`` the nonce of an ended session.

    Examples
    --------
    >>> from qcontrol.hardware.protocol import open_payload
    >>> open_payload(0x01020304, "lab pc").hex()
    '040302016c6162207063'
    """
    if not 1 <= nonce <= 0xFFFFFFFF:
        raise ValueError(f"{nonce=} must be a nonzero 32-bit number")
    return _OPEN.pack(nonce) + host.encode("ascii", "replace")[:MAX_HOST_NAME]


@dataclass(frozen=True)
class SessionInfo:
    """Reply to OPEN: the session number and token, and what the device found when it began.

    ``found_state`` / ``found_masks`` / ``found_error`` describe the device *before* OPEN
    switched everything OFF (e.g. ``RUNNING`` and ON units after a host crash or a quick
    unplug/replug the device did not notice; ``LINK_LOST`` if it did); ``found_host`` names
    the host whose session this one ended.  ``token`` goes into every later frame.

    Examples
    --------
    >>> from qcontrol.hardware.protocol import DeviceState, NakCode, SessionInfo
    >>> s = SessionInfo(3, DeviceState.RUNNING, (0b11, 0), NakCode.LINK_LOST, token=77, found_host="pc-1")
    >>> SessionInfo.unpack(s.pack()) == s
    True
    >>> s.describe()
    "session 3; the device was RUNNING with units ON (0x3/0x0), last error LINK_LOST (session of 'pc-1')"
    """

    session: int
    found_state: DeviceState
    found_masks: tuple[int, int]
    found_error: int
    token: int = 0
    found_host: str = ""

    def pack(self) -> bytes:
        """The OPEN reply payload.

        Examples
        --------
        >>> from qcontrol.hardware.protocol import DeviceState, SessionInfo
        >>> SessionInfo(1, DeviceState.IDLE, (0, 0), 0, token=2).pack().hex()
        '010000000200000000000000000000000000'
        """
        return _SESSION.pack(self.session, self.token, int(self.found_state), self.found_masks[0],
                             self.found_masks[1], self.found_error) + \
            self.found_host.encode("ascii", "replace")[:MAX_HOST_NAME]

    @classmethod
    def unpack(cls, payload: bytes) -> SessionInfo:
        """Parse an OPEN reply payload.

        Examples
        --------
        >>> from qcontrol.hardware.protocol import DeviceState, SessionInfo
        >>> SessionInfo.unpack(SessionInfo(2, DeviceState.DONE, (0b1, 0), 0).pack()).found_state.name
        'DONE'
        >>> SessionInfo.unpack(b"short")
        Traceback (most recent call last):
        ...
        ValueError: OPEN reply payload of 5 bytes, expected at least 18
        """
        if len(payload) < _SESSION.size:
            raise ValueError(f"OPEN reply payload of {len(payload)} bytes, expected at least {_SESSION.size}")
        session, token, state, m0, m1, error = _SESSION.unpack_from(payload)
        return cls(session, DeviceState(state), (m0, m1), error, token,
                   payload[_SESSION.size :].decode("ascii", "replace"))

    def describe(self) -> str:
        """One line: what the new session found.

        Examples
        --------
        >>> from qcontrol.hardware.protocol import DeviceState, SessionInfo
        >>> SessionInfo(1, DeviceState.IDLE, (0, 0), 0).describe()
        'session 1; the device was IDLE with all units OFF'
        """
        units = (f"units ON (0x{self.found_masks[0]:x}/0x{self.found_masks[1]:x})" if any(self.found_masks)
                 else "all units OFF")
        error = f", last error {nak_code_name(self.found_error)}" if self.found_error else ""
        host = f" (session of {self.found_host!r})" if self.found_host else ""
        return f"session {self.session}; the device was {self.found_state.name} with {units}{error}{host}"


def nak_code_name(code: int) -> str:
    """Symbolic name of a NAK / last-error code; ``"UNKNOWN(n)"`` for one this host does not know.

    Examples
    --------
    >>> from qcontrol.hardware.protocol import nak_code_name
    >>> nak_code_name(15), nak_code_name(99)
    ('LINK_LOST', 'UNKNOWN(99)')
    """
    try:
        return NakCode(code).name
    except ValueError:
        return f"UNKNOWN({code})"


@dataclass(frozen=True)
class Status:
    """Reply to STATUS: state, upload progress, clock, live unit state and counters.

    ``masks`` are the ON units of actuator 0 and 1 (bit ``k − 1`` = unit ``k``).

    Examples
    --------
    >>> from qcontrol.hardware.protocol import DeviceState, Status
    >>> s = Status(DeviceState.DONE, 8, 8, 2883, 4, (0b1111, 0), 8, 1, 0, 0)
    >>> Status.unpack(s.pack()) == s, s.state.name
    (True, 'DONE')
    """

    state: DeviceState
    rows_expected: int
    rows_received: int
    clock_ticks: int
    level: int
    masks: tuple[int, int]
    executed: int
    runs: int
    frame_errors: int
    last_error: int
    session: int = 0

    def pack(self) -> bytes:
        """The STATUS reply payload.

        Examples
        --------
        >>> from qcontrol.hardware.protocol import DeviceState, Status
        >>> len(Status(DeviceState.IDLE, 0, 0, 0, 0, (0, 0), 0, 0, 0, 0).pack())   # bytes
        39
        """
        return _STATUS.pack(int(self.state), self.rows_expected, self.rows_received, self.clock_ticks,
                            self.level, self.masks[0], self.masks[1], self.executed, self.runs,
                            self.frame_errors, self.last_error, self.session)

    @classmethod
    def unpack(cls, payload: bytes) -> Status:
        """Parse a STATUS reply payload.

        Examples
        --------
        >>> from qcontrol.hardware.protocol import DeviceState, Status
        >>> s = Status.unpack(Status(DeviceState.RUNNING, 4, 4, 120, -2, (0, 0b11), 2, 1, 0, 0).pack())
        >>> s.state.name, s.level, s.masks
        ('RUNNING', -2, (0, 3))
        >>> Status.unpack(bytes(34))
        Traceback (most recent call last):
        ...
        ValueError: STATUS payload of 34 bytes, expected 39
        """
        if len(payload) != _STATUS.size:
            raise ValueError(f"STATUS payload of {len(payload)} bytes, expected {_STATUS.size}")
        state, expected, received, clock, level, m0, m1, executed, runs, errors, last, session = \
            _STATUS.unpack(payload)
        return cls(DeviceState(state), expected, received, clock, level, (m0, m1), executed, runs, errors, last,
                   session)


@dataclass(frozen=True)
class Nak:
    """A refusal: the request type, a :class:`NakCode`, a numeric detail and a message.

    Examples
    --------
    >>> from qcontrol.hardware.protocol import Nak, NakCode
    >>> n = Nak(0x03, NakCode.OUT_OF_ORDER, 60, "expected row offset 60")
    >>> Nak.unpack(n.pack()) == n
    True
    """

    request: int
    code: int
    detail: int
    message: str

    def pack(self) -> bytes:
        """The NAK payload (message truncated to fit).

        Examples
        --------
        >>> from qcontrol.hardware.protocol import Nak, NakCode
        >>> Nak(0x03, NakCode.OUT_OF_ORDER, 60, "expected row offset 60").pack()[:6].hex()
        '03083c000000'
        """
        text = self.message.encode("ascii", "replace")[: MAX_PAYLOAD - _NAK.size]
        return _NAK.pack(self.request, self.code, self.detail) + text

    @classmethod
    def unpack(cls, payload: bytes) -> Nak:
        """Parse a NAK payload.

        Examples
        --------
        >>> from qcontrol.hardware.protocol import Nak
        >>> n = Nak.unpack(bytes([0x07, 0x05, 2, 0, 0, 0]) + b"ARM needs a verified table")
        >>> n.request, n.code_name, n.message
        (7, 'BAD_STATE', 'ARM needs a verified table')
        """
        if len(payload) < _NAK.size:
            raise ValueError(f"NAK payload of {len(payload)} bytes is too short")
        request, code, detail = _NAK.unpack(payload[: _NAK.size])
        return cls(request, code, detail, payload[_NAK.size :].decode("ascii", "replace"))

    @property
    def code_name(self) -> str:
        """Symbolic name of the code (``"UNKNOWN(n)"`` for a code this host does not know)."""
        return nak_code_name(self.code)
