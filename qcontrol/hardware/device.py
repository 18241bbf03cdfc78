"""The device side of the protocol as firmware implements it: a pure state machine.

:class:`Device` is fed bytes (:meth:`Device.receive` returns the reply bytes), simulated
time (:meth:`Device.advance`, in controller ticks), the trigger input
(:meth:`Device.trigger`) and link loss (:meth:`Device.link_lost`).  It does no I/O, so
the emulator's serial loop, the tests and a fuzzer drive the very same logic.

Safety rules (docs/protocol.md, which also has the per-state acceptance table):

* **Sessions.** ``OPEN`` (payload: the host's nonce and name) starts a host session:
  every unit OFF, any staged or running table discarded, the last error reset, the
  executed log restarted (it then holds only this OPEN's OFF rows), a fresh random
  session token handed out; the reply says what the device found (a quick unplug/replug
  that the I/O loop never noticed shows up there).  An OPEN with the current session's
  nonce is answered from the cache, one with an ended session's nonce ``NAK STALE``.
* **Executed at most once.** Every later frame carries the token; the device executes
  a request only if its seq is newer than the last one executed in the session, answers
  the exact last frame from its reply cache, refuses an older seq ``NAK STALE`` and
  another token ``NAK BAD_SESSION`` (naming the host that took over).
* **The log** (READ resource 0, STATUS "rows executed") restarts at OPEN, BEGIN and
  START/trigger: it never reports rows of an earlier session or run.
* **Atomic commit.** Rows go to a staging buffer and are checked one by one as they
  arrive (tick order, tick × scale < 2³², unit range, ON/OFF alternation, level column,
  bounds, no co-activation, one direction per tick, the per-unit minimum interval).
  Only a table that is completely received *and* whose CRC-32 matches VERIFY can be
  armed; only an armed table can start.  Any bad row, overflow or checksum failure
  discards the staging buffer: a broken upload never runs half a command.
* **Stop is always answered**, in every state, and switches every unit OFF.
* **Link loss** (:meth:`link_lost`, called by the I/O loop on hang-up or watchdog)
  switches every unit OFF, discards the staged table, and resets the frame decoder (a
  half-received frame never leaks into the next session); the session's token and
  sequence window stay, so a late duplicate is refused after a link loss too.
* A table starts only if the live unit state equals the table's initial units (so, in a
  new session, only from level 0; the host refuses anything else before uploading).
* The run clock (device ticks, u32) restarts at 0 on START and on the trigger; a row
  executes as soon as ``clock >= tick × scale``; the clock saturates at 2³² − 1.
"""

from __future__ import annotations

import secrets
import struct
from collections import deque
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

from qcontrol.export.wire import HEADER_STRUCT, ROW_STRUCT
from qcontrol.hardware.protocol import (
    ANONYMOUS,
    MAX_HOST_NAME,
    MAX_PAYLOAD,
    PROTOCOL_VERSION,
    RESOURCE_LOG,
    SEQ_UNKNOWN,
    DeviceState,
    Frame,
    FrameDecoder,
    FrameError,
    Identity,
    MsgType,
    Nak,
    NakCode,
    SessionInfo,
    Status,
    crc32,
    encode_frame,
    seq_newer,
)

__all__ = ["CLOCK_MAX", "MIN_PAYLOAD", "RESOURCE_LOG", "Device", "DeviceConfig", "ExecutedRow"]

CLOCK_MAX = 2**32 - 1
_READ = struct.Struct("<BIH")
_DATA = struct.Struct("<BIII")  # resource, offset, total, CRC-32 of the whole resource
_WRITE = struct.Struct("<BII")
_WRITTEN = struct.Struct("<BI")
_NONCE = struct.Struct("<I")
#: the smallest max_payload a device may announce: every request of an upload must fit.
#: BEGIN's table header (24 bytes) is the largest fixed one; a CHUNK of one row needs
#: 4 + 8 = 12, a READ that returns one log row 13 + 8 = 21, a WRITE 9 + 1 = 10.
MIN_PAYLOAD = max(HEADER_STRUCT.size, 4 + ROW_STRUCT.size, _DATA.size + ROW_STRUCT.size, _WRITE.size + 1)


@dataclass(frozen=True)
class DeviceConfig:
    """What the (emulated) driver is: identity, clock, capacity and hardware limits.

    ``min_interval_ticks`` is the device's own per-unit protection (§4.1.2: 0.9 ms at
    the fastest = 90 ticks of 10 µs); a table whose header asks for more is held to
    that.  ``max_payload`` is the largest request payload accepted (a small UART buffer
    on a microcontroller may want less than the protocol's 244 bytes), at least
    :data:`MIN_PAYLOAD` = 24 bytes (BEGIN carries the 24-byte table header).

    Examples
    --------
    >>> from qcontrol.hardware.device import DeviceConfig
    >>> DeviceConfig().tick_ns, DeviceConfig().min_interval_ticks, DeviceConfig().max_payload
    (10000, 90, 244)
    >>> DeviceConfig(max_payload=23)
    Traceback (most recent call last):
    ...
    ValueError: max_payload=23 must be an integer in [24, 244]
    """

    device_id: int = 1
    name: str = "qcontrol PZT driver emulator"
    units_per_actuator: int = 16
    tick_ns: int = 10_000
    max_rows: int = 4096
    min_interval_ticks: int = 90
    max_payload: int = MAX_PAYLOAD

    def __post_init__(self) -> None:
        for name, low, high in (("device_id", 0, 2**32 - 1), ("units_per_actuator", 1, 32),
                                ("tick_ns", 1, 2**32 - 1), ("max_rows", 0, 2**32 - 1),
                                ("min_interval_ticks", 0, 2**32 - 1),
                                ("max_payload", MIN_PAYLOAD, MAX_PAYLOAD)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
                raise ValueError(f"{name}={value!r} must be an integer in [{low}, {high}]")

    def identity(self) -> Identity:
        """The IDENTIFY reply of this device.

        Examples
        --------
        >>> from qcontrol.hardware.device import DeviceConfig
        >>> DeviceConfig(device_id=7, max_payload=68).identity().rows_per_chunk
        8
        """
        return Identity(self.device_id, 2, self.units_per_actuator, self.tick_ns, self.max_rows,
                        self.min_interval_ticks, self.name, max_payload=self.max_payload)


@dataclass(frozen=True)
class ExecutedRow:
    """A transition the device really made, at ``tick`` of its run clock (device ticks).

    ``safety`` marks the all-OFF rows of a STOP, an OPEN or a link loss.

    Examples
    --------
    >>> from qcontrol.hardware.device import ExecutedRow
    >>> row = ExecutedRow(tick=2000, actuator=0, unit=3, state=1, level=3)
    >>> row.safety, row.pack().hex()
    (False, 'd007000000030103')
    """

    tick: int
    actuator: int
    unit: int
    state: int
    level: int
    safety: bool = False

    def pack(self) -> bytes:
        """The READ-log form: a table row with bit 7 of ``state`` set for safety rows.

        Examples
        --------
        >>> from qcontrol.hardware.device import ExecutedRow
        >>> ExecutedRow(5, 0, 1, 0, 0, safety=True).pack().hex()
        '0500000000018000'
        """
        return ROW_STRUCT.pack(self.tick, self.actuator, self.unit, self.state | (0x80 if self.safety else 0),
                               self.level)


class _Refusal(Exception):
    """Internal: a request refused with a NAK (never escapes :class:`Device`)."""

    def __init__(self, code: NakCode, detail: int, message: str) -> None:
        super().__init__(message)
        self.code, self.detail, self.message = code, detail, message


@dataclass
class _Staging:
    header: tuple
    scale: int
    rows: list[tuple[int, int, int, int, int]] = field(default_factory=list)
    crc: int = 0
    shadow: list[list[bool]] = field(default_factory=list)
    last_toggle: dict[tuple[int, int], int] = field(default_factory=dict)
    level: int = 0
    tick_direction: tuple[int, int] = (-1, 0)


class Device:
    """Firmware logic of the PZT driver, fed bytes and simulated ticks (no I/O).

    Parameters
    ----------
    config : DeviceConfig
        Identity, clock and limits.
    resources : mapping of int to callable, optional
        Extra READ resources (id -> function returning bytes); resource 0 is the
        executed-transition log.  The emulator adds its simulation report here.
    writers : mapping of int to callable, optional
        WRITE resources (id -> function taking the complete bytes; a ``ValueError`` it
        raises is answered ``NAK BAD_DATA``).  Real firmware has none.
    on_event : callable, optional
        Called as ``on_event(kind, device)`` with ``kind`` one of ``"open"``,
        ``"link_lost"``, ``"stop"``, ``"run_complete"`` and ``"run_cut_short"`` (a run
        ended by STOP, OPEN or link loss; :attr:`cut_short_by` says which).
    new_token : callable, optional
        Returns a fresh 32-bit session token (default: random, never 0).

    Examples
    --------
    >>> from qcontrol.hardware.device import Device
    >>> from qcontrol.hardware.protocol import FrameDecoder, MsgType, encode_frame
    >>> dev = Device()
    >>> reply = FrameDecoder().feed(dev.receive(encode_frame(MsgType.STOP, 1)))[0]
    >>> reply.type == MsgType.STOP | 0x80, dev.state.name
    (True, 'IDLE')
    """

    def __init__(
        self,
        config: DeviceConfig | None = None,
        *,
        resources: Mapping[int, Callable[[], bytes]] | None = None,
        writers: Mapping[int, Callable[[bytes], None]] | None = None,
        on_event: Callable[[str, Device], None] | None = None,
        new_token: Callable[[], int] | None = None,
    ) -> None:
        self.config = config or DeviceConfig()
        self._resources = dict(resources or {})
        self._writers = dict(writers or {})
        self._on_event = on_event
        self._new_token = new_token or (lambda: secrets.randbits(32) or 1)
        self._decoder = FrameDecoder()
        self._cache: tuple[int, int, bytes, bytes] | None = None  # seq, type, payload, reply
        self._writes: dict[int, tuple[int, bytearray]] = {}
        self.token = 0  # the current session's token (0: no session opened since power-up)
        self.host = ""  # the name the current session's host gave in OPEN
        self.last_seq: int | None = None  # the last seq executed in the current session
        self._nonce = 0
        self._open_reply = b""
        self._old_nonces: deque[tuple[int, int, int, str]] = deque(maxlen=16)  # nonce, token, session, host
        # valid, new frames of the current session executed, and OPENs (the watchdog's heartbeat):
        # retransmissions answered from the cache, stale, anonymous and damaged frames do not count
        self.session_frames = 0
        self.cut_short_by = ""
        self.run_rows = 0  # rows of the running / last table
        self.stop_state: tuple[DeviceState, int] = (DeviceState.IDLE, 0)  # state and level the last STOP found
        self.state = DeviceState.IDLE
        self.on = [[False] * (self.config.units_per_actuator + 1) for _ in range(2)]
        self.level = 0
        self.clock = 0
        self.runs = 0
        self.session = 0
        self.opened: SessionInfo | None = None  # what the last OPEN found
        self.run_initial_level = 0
        self.frames_handled = 0
        self.frames_executed = 0
        self.frame_errors = 0
        self.last_error = 0
        self.log: list[ExecutedRow] = []
        self._staging: _Staging | None = None
        self._table: _Staging | None = None
        self._next_row = 0

    # ------------------------------------------------------------------ inputs
    def receive(self, data: bytes) -> bytes:
        """Feed received bytes (any split of the stream); returns the encoded replies.

        Examples
        --------
        >>> from qcontrol.hardware.device import Device
        >>> from qcontrol.hardware.protocol import FrameDecoder, MsgType, encode_frame
        >>> dev = Device()
        >>> wire = encode_frame(MsgType.STATUS, 5)
        >>> dev.receive(wire[:3]), FrameDecoder().feed(dev.receive(wire[3:]))[0].seq
        (b'', 5)
        """
        out = bytearray()
        damaged: list[str] = []
        for item in [*self._decoder.feed(data), None]:
            if isinstance(item, FrameError):
                self.frame_errors += 1
                damaged.append(item.reason)
                continue
            if damaged:  # one NAK per burst of damaged frames (detail: how many), not one each
                nak = Nak(0, NakCode.BAD_FRAME, len(damaged), f"{len(damaged)} damaged frame(s): {damaged[-1]}")
                out += encode_frame(MsgType.NAK, SEQ_UNKNOWN, nak.pack())
                damaged = []
            if item is not None:
                out += self.handle(item)
        return bytes(out)

    def handle(self, frame: Frame) -> bytes:
        """Reply to one decoded frame; every request is executed at most once.

        OPEN goes by its nonce; a frame with the session's token goes through the
        sequence window (the exact last frame: the cached reply; an older seq: ``NAK
        STALE``); a frame without a token once a session exists is executed only if it
        is :data:`~qcontrol.hardware.protocol.ANONYMOUS`; another token: ``NAK BAD_SESSION``.

        Examples
        --------
        >>> from qcontrol.hardware.device import Device
        >>> from qcontrol.hardware.protocol import Frame, FrameDecoder, MsgType, Nak
        >>> dev = Device()
        >>> arm = Frame(2, MsgType.ARM, 9, b"")
        >>> dev.handle(arm) == dev.handle(arm), dev.frames_handled, dev.frames_executed
        (True, 2, 1)
        >>> late = FrameDecoder().feed(dev.handle(Frame(2, MsgType.ARM, 8, b"")))[0]
        >>> Nak.unpack(late.payload).code_name, dev.frames_executed
        ('STALE', 1)
        """
        self.frames_handled += 1
        if frame.version != PROTOCOL_VERSION:
            return self._refuse(frame, NakCode.BAD_VERSION, frame.version,
                                f"protocol version {frame.version} is not {PROTOCOL_VERSION}")
        if frame.type == MsgType.OPEN:
            return self._handle_open(frame)
        if frame.token == 0 and self.token != 0:
            if frame.type not in ANONYMOUS:
                return self._refuse(frame, NakCode.BAD_SESSION, self.session,
                                    f"no session token: OPEN first (session {self.session} of "
                                    f"{self.host!r} is open)")
            return self._execute(frame)  # a probe / panic button outside the session
        if frame.token != self.token:
            return self._refuse(frame, NakCode.BAD_SESSION, self.session, self._not_current(frame.token))
        key = (frame.seq, frame.type, frame.payload)
        if self._cache is not None and self._cache[:3] == key:
            return self._cache[3]  # a retransmission of the last request: its reply, not executed again
        if not seq_newer(frame.seq, self.last_seq):
            return self._refuse(frame, NakCode.STALE, self.last_seq or 0,
                                f"seq {frame.seq} is not newer than the last executed seq {self.last_seq}: "
                                "a late duplicate, not executed")
        self.session_frames += 1  # only a valid, new frame of the session feeds the watchdog (no replay)
        reply = self._execute(frame)
        self.last_seq = frame.seq
        self._cache = (*key, reply)
        return reply

    def _not_current(self, token: int) -> str:
        ended = next((f"session {session} (of {host!r})" for _, old, session, host in self._old_nonces
                      if old == token), "")
        return (f"session token 0x{token:08x} is not the current session's: session {self.session} opened by "
                f"{self.host!r} took over" + (f" from {ended}" if ended else "") if self.token else
                f"session token 0x{token:08x} is unknown: the device has no session (restarted?); OPEN again")

    def _refuse(self, frame: Frame, code: NakCode, detail: int, message: str) -> bytes:
        """A NAK that executes nothing (version, session or window refusal)."""
        nak = Nak(frame.type, code, detail, message)
        return encode_frame(MsgType.NAK, frame.seq, nak.pack(), token=frame.token)

    def _execute(self, frame: Frame) -> bytes:
        self.frames_executed += 1
        try:
            if len(frame.payload) > self.config.max_payload:
                raise _Refusal(NakCode.BAD_LENGTH, len(frame.payload),
                               f"payload of {len(frame.payload)} bytes exceeds the device's max_payload "
                               f"{self.config.max_payload}")
            reply_type, payload = self._dispatch(frame)
            return encode_frame(reply_type, frame.seq, payload, token=frame.token)
        except _Refusal as refusal:
            self.last_error = int(refusal.code)
            nak = Nak(frame.type, refusal.code, refusal.detail, refusal.message)
            return encode_frame(MsgType.NAK, frame.seq, nak.pack(), token=frame.token)

    def _handle_open(self, frame: Frame) -> bytes:
        p = frame.payload
        if not _NONCE.size <= len(p) <= _NONCE.size + MAX_HOST_NAME or p[:4] == bytes(4):
            return self._refuse(frame, NakCode.BAD_LENGTH, len(p),
                                f"OPEN payload must be a nonzero nonce u32 and a host name of at most "
                                f"{MAX_HOST_NAME} bytes")
        (nonce,) = _NONCE.unpack_from(p)
        if self.token and nonce == self._nonce:
            # the OPEN of the current session again (a retry after a lost reply, or a late copy):
            # its reply, never a second session (and, a copy, it does not feed the watchdog)
            return encode_frame(MsgType.OPEN | 0x80, frame.seq, self._open_reply, token=frame.token)
        for old, _, session, host in self._old_nonces:
            if old == nonce:
                return self._refuse(frame, NakCode.STALE, session,
                                    f"a late OPEN of ended session {session} (of {host!r}); not executed")
        self.frames_executed += 1
        self.session_frames += 1
        if self.token:
            self._old_nonces.append((self._nonce, self.token, self.session, self.host))
        info = self._open(p[_NONCE.size :].decode("ascii", "replace"))
        self._nonce = nonce
        self._open_reply = info.pack()
        self.last_seq = frame.seq
        self._cache = None
        return encode_frame(MsgType.OPEN | 0x80, frame.seq, self._open_reply, token=frame.token)

    def advance(self, ticks: int) -> None:
        """Let ``ticks`` device ticks of simulated time pass (executes the rows due).

        The clock saturates at :data:`CLOCK_MAX` (every row is due before that).

        Examples
        --------
        >>> import struct, qcontrol as qc
        >>> from qcontrol.export import build_table
        >>> from qcontrol.hardware.device import Device
        >>> from qcontrol.hardware.protocol import MsgType, encode_frame
        >>> table = build_table(qc.Timeline(times=[0.0, 0.01], deltas=[1, 1]))
        >>> dev = Device()
        >>> for seq, (kind, payload) in enumerate([
        ...         (MsgType.BEGIN, table.header_bytes()),
        ...         (MsgType.CHUNK, struct.pack("<I", 0) + table.row_bytes()),
        ...         (MsgType.VERIFY, struct.pack("<I", table.checksum())),
        ...         (MsgType.ARM, b""), (MsgType.START, b"\\x00")]):
        ...     _ = dev.receive(encode_frame(kind, seq, payload))
        >>> dev.level, dev.state.name          # the tick-0 row ran at START
        (1, 'RUNNING')
        >>> dev.advance(1000); dev.level, dev.state.name
        (2, 'DONE')
        """
        if ticks < 0:
            raise ValueError(f"{ticks=} must be >= 0")
        if self.state != DeviceState.RUNNING:
            return
        self.clock = min(self.clock + ticks, CLOCK_MAX)
        self._execute_due()

    def run_to_end(self) -> None:
        """Advance simulated time to the last row of a running table.

        Examples
        --------
        >>> import qcontrol as qc
        >>> from qcontrol.export import build_table
        >>> from qcontrol.hardware import Adapter, Emulator, LoopbackPort
        >>> frozen = Emulator(speed=1.0, clock=lambda: 0.0)   # simulated time stands still
        >>> with Adapter(LoopbackPort(frozen)) as host:
        ...     _ = host.upload(build_table(qc.Timeline(times=[0.0, 0.3], deltas=[2, 1]))); host.arm()
        ...     host.start()
        ...     before = frozen.device.level, frozen.device.state.name
        ...     frozen.device.run_to_end()
        >>> before, (frozen.device.level, frozen.device.state.name, frozen.device.clock)
        ((2, 'RUNNING'), (3, 'DONE', 30000))
        """
        if self.state == DeviceState.RUNNING and self._table is not None and self._table.rows:
            last = self._table.rows[-1][0] * self._table.scale
            self.advance(max(0, last - self.clock))
        elif self.state == DeviceState.RUNNING:
            self.advance(0)

    def trigger(self) -> None:
        """The external trigger input (camera sync): starts a table waiting for it.

        Examples
        --------
        >>> import qcontrol as qc
        >>> from qcontrol.export import build_table
        >>> from qcontrol.hardware import Adapter, Emulator, LoopbackPort
        >>> emulator = Emulator()
        >>> with Adapter(LoopbackPort(emulator)) as host:
        ...     _ = host.upload(build_table(qc.Timeline(times=[0.0], deltas=[1]))); host.arm()
        ...     host.start(on_trigger=True)
        ...     emulator.device.trigger()        # the camera's sync pulse on the trigger input
        ...     host.status().state.name
        'DONE'
        """
        if self.state == DeviceState.WAIT_TRIGGER:
            self._begin_run()

    def link_lost(self) -> None:
        """Host gone (hang-up or watchdog): all units OFF, staging, decoder and cache reset.

        Examples
        --------
        >>> from qcontrol.hardware.device import Device
        >>> from qcontrol.hardware.protocol import MsgType, encode_frame
        >>> dev = Device()
        >>> _ = dev.receive(encode_frame(MsgType.STATUS, 1)[:4])  # half a frame, then the cable goes
        >>> dev.link_lost()
        >>> len(dev.receive(encode_frame(MsgType.STATUS, 2))) > 0, dev.frame_errors  # no BAD_FRAME
        (True, 0)
        """
        if self._busy():
            self.last_error = int(NakCode.LINK_LOST)
        self._cut_short("link loss")
        self._reset_session_state()
        self._emit("link_lost")

    # ------------------------------------------------------------------ queries
    def busy(self) -> bool:
        """Whether losing the host now matters: a table staged, armed or running, or a unit ON.

        The watchdog of the I/O loop runs while this is true (a finished run holds its
        final level only while the session is alive).

        Examples
        --------
        >>> import qcontrol as qc
        >>> from qcontrol.export import build_table
        >>> from qcontrol.hardware import Adapter, Emulator, LoopbackPort
        >>> emulator = Emulator()
        >>> with Adapter(LoopbackPort(emulator)) as host:
        ...     idle = emulator.device.busy()
        ...     _ = host.run(build_table(qc.Timeline(times=[0.0], deltas=[1])))
        ...     holding = emulator.device.busy()   # the run is done but unit 1 is still ON
        ...     host.stop()
        ...     stopped = emulator.device.busy()
        >>> idle, holding, stopped
        (False, True, False)
        """
        return self._busy()

    def status(self) -> Status:
        """The STATUS reply's content.

        Examples
        --------
        >>> from qcontrol.hardware.device import Device, DeviceConfig
        >>> s = Device(DeviceConfig(device_id=7)).status()
        >>> s.state.name, s.rows_received, s.level, s.masks
        ('IDLE', 0, 0, (0, 0))
        """
        staging = self._staging or self._table
        expected = staging.header[1] if staging else 0
        received = len(staging.rows) if staging else 0
        return Status(self.state, expected, received, self.clock, self.level, self._masks(),
                      len(self.log), self.runs, self.frame_errors, self.last_error, self.session)

    def executed_rows(self) -> list[ExecutedRow]:
        """Transitions made in the current / last run (including safety OFFs).

        Examples
        --------
        >>> import qcontrol as qc
        >>> from qcontrol.export import build_table
        >>> from qcontrol.hardware import Adapter, Emulator, LoopbackPort
        >>> emulator = Emulator()
        >>> with Adapter(LoopbackPort(emulator)) as host:
        ...     _ = host.run(build_table(qc.Timeline(times=[0.0], deltas=[2])))
        ...     host.stop()                       # the OFF rows of a STOP are safety rows
        >>> [(r.unit, r.state, r.level, r.safety) for r in emulator.device.executed_rows()]
        [(1, 1, 1, False), (2, 1, 2, False), (1, 0, 1, True), (2, 0, 0, True)]
        """
        return list(self.log)

    # ------------------------------------------------------------------ dispatch
    def _dispatch(self, frame: Frame) -> tuple[int, bytes]:
        kind = frame.type
        reply = kind | 0x80
        p = frame.payload
        if kind == MsgType.IDENTIFY:
            self._expect(p, 0, "IDENTIFY")
            return reply, self.config.identity().pack()
        if kind == MsgType.STOP:
            self._expect(p, 0, "STOP")
            self.stop_state = self.state, self.level
            self._cut_short("STOP")
            self._all_off()
            self._discard()
            self._emit("stop")
            return reply, b""
        if kind == MsgType.STATUS:
            self._expect(p, 0, "STATUS")
            return reply, self.status().pack()
        if kind == MsgType.BEGIN:
            return reply, self._begin(p)
        if kind == MsgType.CHUNK:
            return reply, self._chunk(p)
        if kind == MsgType.VERIFY:
            return reply, self._verify(p)
        if kind == MsgType.ARM:
            self._expect(p, 0, "ARM")
            self._require(DeviceState.VERIFIED, "ARM needs a verified table")
            self.state = DeviceState.ARMED
            return reply, b""
        if kind == MsgType.START:
            self._expect(p, 1, "START")
            self._require(DeviceState.ARMED, "START needs an armed table")
            if p[0] not in (0, 1):
                raise _Refusal(NakCode.BAD_LENGTH, p[0], f"START mode {p[0]} must be 0 (now) or 1 (trigger)")
            self._check_initial_state()
            self.clock = 0
            if p[0] == 0:
                self._begin_run()
            else:
                self.state = DeviceState.WAIT_TRIGGER
            return reply, b""
        if kind == MsgType.TRIGGER:
            self._expect(p, 0, "TRIGGER")
            self._require(DeviceState.WAIT_TRIGGER, "TRIGGER needs a table started on trigger")
            self.trigger()
            return reply, b""
        if kind == MsgType.READ:
            return reply, self._read(p)
        if kind == MsgType.WRITE:
            return reply, self._write(p)
        raise _Refusal(NakCode.UNKNOWN_TYPE, kind, f"unknown message type 0x{kind:02x}")

    @staticmethod
    def _expect(payload: bytes, size: int, what: str) -> None:
        if len(payload) != size:
            raise _Refusal(NakCode.BAD_LENGTH, len(payload), f"{what} payload must be {size} bytes")

    def _require(self, state: DeviceState, message: str) -> None:
        if self.state != state:
            raise _Refusal(NakCode.BAD_STATE, int(self.state), f"{message} (state is {self.state.name})")

    def _emit(self, kind: str) -> None:
        if self._on_event is not None:
            self._on_event(kind, self)

    # ------------------------------------------------------------------ sessions
    def _open(self, host: str) -> SessionInfo:
        token = self._new_token() & 0xFFFFFFFF or 1
        while token == self.token or any(token == old[1] for old in self._old_nonces):
            token = self._new_token() & 0xFFFFFFFF or 1
        info = SessionInfo(self.session + 1, self.state, self._masks(), self.last_error, token, self.host)
        self.opened = info
        before = len(self.log)
        self._cut_short("OPEN")  # a run it ends is reported with its OFF rows ...
        self.log = self.log[before:]  # ... and the new session's log holds only the OFF rows of this OPEN
        self._reset_session_state()
        self.session += 1
        self.token, self.host = token, host
        self.last_error = 0
        self._emit("open")
        return info

    def _reset_session_state(self) -> None:
        self._all_off()
        self._discard()
        self._decoder = FrameDecoder()
        self._writes.clear()

    def _cut_short(self, why: str) -> None:
        """Tell the observer that a started run ends before its last row (STOP, OPEN, link loss)."""
        if self.state == DeviceState.RUNNING:
            self.cut_short_by = why
            self._all_off()
            self._emit("run_cut_short")

    def _busy(self) -> bool:
        return self.state not in (DeviceState.IDLE, DeviceState.DONE) or self._staging is not None \
            or self._any_on()

    # ------------------------------------------------------------------ upload
    def _begin(self, p: bytes) -> bytes:
        self._expect(p, HEADER_STRUCT.size, "BEGIN")
        if self.state in (DeviceState.RUNNING, DeviceState.WAIT_TRIGGER):
            raise _Refusal(NakCode.BAD_STATE, int(self.state), "cannot upload while a table runs; STOP first")
        header = HEADER_STRUCT.unpack(p)
        tick_ns, n_rows, initial, lo, hi, units, mask0, mask1, min_ticks = header
        cfg = self.config
        # a new BEGIN always discards whatever was staged (atomic commit) and the last run's log
        self._discard()
        self.log = []
        if n_rows > cfg.max_rows:
            raise _Refusal(NakCode.TOO_LARGE, cfg.max_rows,
                           f"table of {n_rows} rows exceeds the device capacity of {cfg.max_rows} rows")
        if tick_ns % cfg.tick_ns or tick_ns == 0:
            raise _Refusal(NakCode.BAD_TICK, cfg.tick_ns,
                           f"table tick {tick_ns} ns is not a multiple of the device tick {cfg.tick_ns} ns")
        if units != cfg.units_per_actuator:
            raise _Refusal(NakCode.BAD_BOUNDS, cfg.units_per_actuator,
                           f"table is for {units} units per actuator, the device has {cfg.units_per_actuator}")
        if not -units <= lo <= initial <= hi <= units:
            raise _Refusal(NakCode.BAD_BOUNDS, 0, f"level bounds [{lo}, {hi}] / initial {initial} are "
                           f"outside the hardware's [-{units}, {units}]")
        shadow = [[False] * (units + 1) for _ in range(2)]
        for side, mask in ((0, mask0), (1, mask1)):
            if mask >> units:
                raise _Refusal(NakCode.BAD_BOUNDS, mask,
                               f"initial mask of actuator {side} names units > {units}")
            for k in range(1, units + 1):
                shadow[side][k] = bool(mask >> (k - 1) & 1)
        if sum(shadow[0]) - sum(shadow[1]) != initial or (any(shadow[0]) and any(shadow[1])):
            raise _Refusal(NakCode.BAD_BOUNDS, 0, f"initial masks do not make initial level {initial}")
        scale = tick_ns // cfg.tick_ns
        self._staging = _Staging(header=header, scale=scale, crc=crc32(p), shadow=shadow, level=initial)
        self.state = DeviceState.RECEIVED if n_rows == 0 else DeviceState.RECEIVING
        return b""

    def _chunk(self, p: bytes) -> bytes:
        staging = self._staging
        if staging is None or self.state not in (DeviceState.RECEIVING, DeviceState.RECEIVED):
            raise _Refusal(NakCode.BAD_STATE, int(self.state),
                           "CHUNK without an upload in progress (BEGIN first)")
        if len(p) < 4 or (len(p) - 4) % ROW_STRUCT.size:
            raise _Refusal(NakCode.BAD_LENGTH, len(p), "CHUNK must be offset u32 + whole 8-byte rows")
        (offset,) = struct.unpack("<I", p[:4])
        received = len(staging.rows)
        if offset != received:
            raise _Refusal(NakCode.OUT_OF_ORDER, received,
                           f"chunk at row offset {offset}, expected row offset {received}")
        count = (len(p) - 4) // ROW_STRUCT.size
        if received + count > staging.header[1]:
            self._discard()
            raise _Refusal(NakCode.TOO_LARGE, staging.header[1],
                           f"chunk brings {received + count} rows, more than the {staging.header[1]} announced")
        for i in range(count):
            row = ROW_STRUCT.unpack_from(p, 4 + i * ROW_STRUCT.size)
            if row[0] * staging.scale > CLOCK_MAX:
                self._discard()
                raise _Refusal(NakCode.BAD_TICK, received + i,
                               f"row {received + i}: tick {row[0]} x {staging.scale} device ticks per table "
                               "tick overflows the 32-bit run clock; upload discarded")
            problem = self._check_row(staging, row)
            if problem:
                self._discard()
                raise _Refusal(NakCode.BAD_ROW, received + i,
                               f"row {received + i}: {problem}; upload discarded")
            staging.rows.append(row)
        staging.crc = crc32(p[4:], staging.crc)
        if len(staging.rows) == staging.header[1]:
            self.state = DeviceState.RECEIVED
        return struct.pack("<I", len(staging.rows))

    def _seconds(self, device_ticks: int, unit: float = 1.0) -> str:
        """``device_ticks`` as a time in ``unit`` seconds (1e-3: milliseconds), 9 digits."""
        return f"{device_ticks * self.config.tick_ns * 1e-9 / unit:.9g}"

    def _check_row(self, staging: _Staging, row: tuple[int, int, int, int, int]) -> str:
        """The firmware's per-row checks (same rules as SwitchingTable); '' if fine."""
        tick, actuator, unit, state, level = row
        _, _, _, lo, hi, units, _, _, min_ticks = staging.header
        if staging.rows and tick < staging.rows[-1][0]:
            return f"tick {tick} is before the previous row's {staging.rows[-1][0]}"
        if actuator > 1 or not 1 <= unit <= units or state > 1:
            return f"actuator {actuator} / unit {unit} / state {state} out of range"
        shadow = staging.shadow
        if shadow[actuator][unit] == bool(state):
            return f"actuator {actuator} unit {unit} is already {'ON' if state else 'OFF'}"
        if state and any(shadow[1 - actuator][1:]):
            return "switching ON while the other actuator has units ON (co-activation)"
        previous = staging.last_toggle.get((actuator, unit))
        interval = max(min_ticks * staging.scale, self.config.min_interval_ticks, 1)
        if previous is not None and (tick - previous) * staging.scale < interval:
            gap = (tick - previous) * staging.scale
            return (f"actuator {actuator} unit {unit} toggles {self._seconds(gap, 1e-3)} ms "
                    f"({gap} device ticks) after its previous toggle at "
                    f"t={self._seconds(previous * staging.scale)} s; the minimum interval is "
                    f"{self._seconds(interval, 1e-3)} ms ({interval} device ticks)")
        step = 1 if (actuator == 0) == bool(state) else -1
        last_tick, direction = staging.tick_direction
        if tick == last_tick and direction and step != direction:
            return f"rows of tick {tick} move the level both up and down"
        new_level = staging.level + step
        if level != new_level:
            return f"level column says {level} but the units give {new_level}"
        if not lo <= new_level <= hi:
            return f"level {new_level} is outside [{lo}, {hi}]"
        shadow[actuator][unit] = bool(state)
        staging.last_toggle[(actuator, unit)] = tick
        staging.tick_direction = (tick, step)
        staging.level = new_level
        return ""

    def _verify(self, p: bytes) -> bytes:
        self._expect(p, 4, "VERIFY")
        staging = self._staging
        if staging is None or self.state not in (DeviceState.RECEIVING, DeviceState.RECEIVED,
                                                 DeviceState.VERIFIED):
            raise _Refusal(NakCode.BAD_STATE, int(self.state), "VERIFY without an uploaded table")
        if self.state == DeviceState.RECEIVING:
            raise _Refusal(NakCode.INCOMPLETE, len(staging.rows),
                           f"only {len(staging.rows)} of {staging.header[1]} rows received")
        (expected,) = struct.unpack("<I", p)
        crc = staging.crc
        if crc != expected:
            self._discard()
            raise _Refusal(NakCode.BAD_CHECKSUM, crc,
                           f"table CRC-32 0x{crc:08x} differs from the host's 0x{expected:08x}; "
                           "upload discarded")
        self._table = staging
        self.state = DeviceState.VERIFIED
        return struct.pack("<I", crc)

    def _discard(self) -> None:
        self._staging = None
        self._table = None
        self.state = DeviceState.IDLE

    # ------------------------------------------------------------------ execution
    def _masks(self) -> tuple[int, int]:
        return tuple(sum(1 << (k - 1) for k in range(1, len(side)) if side[k]) for side in self.on)  # type: ignore

    def _any_on(self) -> bool:
        return any(any(side[1:]) for side in self.on)

    def _check_initial_state(self) -> None:
        table = self._table
        if table is None:  # unreachable: ARMED implies a verified table
            raise _Refusal(NakCode.BAD_STATE, int(self.state), "no verified table")
        wanted = (table.header[6], table.header[7])
        live = self._masks()
        if live != wanted:
            held = "all units OFF" if live == (0, 0) else f"units ON 0x{live[0]:x}/0x{live[1]:x}"
            raise _Refusal(NakCode.STATE_MISMATCH, live[0] | live[1] << 16,
                           f"the device holds level {self.level} ({held}), the table starts from level "
                           f"{table.header[2]} with units 0x{wanted[0]:x}/0x{wanted[1]:x}: a table must start "
                           "from the units the device holds (all OFF after OPEN, STOP or link loss; else the "
                           "final units of the previous run)")

    def _begin_run(self) -> None:
        self.run_rows = len(self._table.rows) if self._table is not None else 0
        self.state = DeviceState.RUNNING
        self.run_initial_level = self._table.header[2] if self._table is not None else self.level
        self.clock = 0
        self.log = []
        self._next_row = 0
        self._execute_due()

    def _execute_due(self) -> None:
        table = self._table
        rows = table.rows if table is not None else []
        scale = table.scale if table is not None else 1
        while self._next_row < len(rows) and rows[self._next_row][0] * scale <= self.clock:
            tick, actuator, unit, state, level = rows[self._next_row]
            self.on[actuator][unit] = bool(state)
            self.level = level
            self.log.append(ExecutedRow(tick * scale, actuator, unit, state, level))
            self._next_row += 1
        if self._next_row == len(rows):
            self.state = DeviceState.DONE
            self.runs += 1
            self._staging = None
            self._table = None
            self._emit("run_complete")

    def _all_off(self) -> None:
        """Every unit OFF; each unit switched is logged as a safety row (whatever the state:
        a finished run's units may still be ON while the next table is being uploaded)."""
        for side in (0, 1):
            for k in range(1, len(self.on[side])):
                if self.on[side][k]:
                    self.on[side][k] = False
                    self.level += -1 if side == 0 else 1
                    self.log.append(ExecutedRow(self.clock, side, k, 0, self.level, safety=True))
        self.level = 0

    # ------------------------------------------------------------------ resources
    def _read(self, p: bytes) -> bytes:
        self._expect(p, _READ.size, "READ")
        resource, offset, size = _READ.unpack(p)
        if resource == RESOURCE_LOG:
            blob = b"".join(row.pack() for row in self.log)
        elif resource in self._resources:
            blob = self._resources[resource]()
        else:
            raise _Refusal(NakCode.BAD_RESOURCE, resource, f"no resource {resource}")
        size = min(size, self.config.max_payload - _DATA.size)
        if resource == RESOURCE_LOG:
            size -= size % ROW_STRUCT.size
        return _DATA.pack(resource, offset, len(blob), crc32(blob)) + blob[offset : offset + size]

    def _write(self, p: bytes) -> bytes:
        if len(p) < _WRITE.size:
            raise _Refusal(NakCode.BAD_LENGTH, len(p),
                           "WRITE payload must be resource u8, offset u32, total u32, bytes")
        resource, offset, total = _WRITE.unpack_from(p)
        if resource not in self._writers:
            raise _Refusal(NakCode.BAD_RESOURCE, resource, f"no writable resource {resource}")
        if total > 65536:
            raise _Refusal(NakCode.TOO_LARGE, 65536, f"WRITE of {total} bytes exceeds 65536")
        expected_total, buffer = self._writes.get(resource, (total, bytearray()))
        if offset == 0:
            expected_total, buffer = total, bytearray()
        if offset != len(buffer) or total != expected_total:
            raise _Refusal(NakCode.OUT_OF_ORDER, len(buffer),
                           f"WRITE at offset {offset} of {total}, expected offset {len(buffer)} of "
                           f"{expected_total}")
        buffer += p[_WRITE.size :]
        if len(buffer) > total:
            self._writes.pop(resource, None)
            raise _Refusal(NakCode.TOO_LARGE, total, f"WRITE brings {len(buffer)} bytes, more than {total}")
        self._writes[resource] = (total, buffer)
        if len(buffer) == total:
            del self._writes[resource]
            try:
                self._writers[resource](bytes(buffer))
            except ValueError as error:
                raise _Refusal(NakCode.BAD_DATA, resource, f"resource {resource}: {error}") from None
        return _WRITTEN.pack(resource, len(buffer))
