"""The device side of the protocol as firmware implements it: a pure state machine.

:class:`Device` is fed bytes (:meth:`Device.receive` returns the reply bytes), simulated
time (:meth:`Device.advance`, in controller ticks), the trigger input
(:meth:`Device.trigger`) and link loss (:meth:`Device.link_lost`).  It does no I/O, so
the emulator's serial loop, the tests and a fuzzer drive the very same logic.

Safety rules (docs/protocol.md):

* **Atomic commit.** Rows go to a staging buffer and are checked one by one as they
  arrive (tick order, unit range, ON/OFF alternation, level column, bounds, no
  co-activation, one direction per tick, the per-unit minimum interval).  Only a table
  that is completely received *and* whose CRC-32 matches VERIFY can be armed; only an
  armed table can start.  Any bad row, gap or checksum failure discards the staging
  buffer: a broken upload never runs half a command.
* **Stop is always answered**, in every state, and switches every unit OFF.
* **Link loss** (:meth:`link_lost`, called by the I/O loop on hang-up or watchdog)
  switches every unit OFF and discards the staged table.
* A table starts only if the live unit state equals the table's initial units.
"""

from __future__ import annotations

import struct
import zlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

from qcontrol.export.table import HEADER_STRUCT, ROW_STRUCT
from qcontrol.hardware.protocol import (
    MAX_PAYLOAD,
    PROTOCOL_VERSION,
    SEQ_UNKNOWN,
    DeviceState,
    Frame,
    FrameDecoder,
    FrameError,
    Identity,
    MsgType,
    Nak,
    NakCode,
    Status,
    encode_frame,
)

__all__ = ["Device", "DeviceConfig", "ExecutedRow", "RESOURCE_LOG"]

RESOURCE_LOG = 0
_READ = struct.Struct("<BIH")
_DATA = struct.Struct("<BII")


@dataclass(frozen=True)
class DeviceConfig:
    """What the (emulated) driver is: identity, clock, capacity and hardware limits.

    ``min_interval_ticks`` is the device's own per-unit protection (§4.1.2: 0.9 ms at
    the fastest = 90 ticks of 10 µs); a table whose header asks for more is held to
    that.

    Examples
    --------
    >>> from qcontrol.hardware.device import DeviceConfig
    >>> DeviceConfig().tick_ns, DeviceConfig().min_interval_ticks
    (10000, 90)
    """

    device_id: int = 1
    name: str = "qcontrol PZT driver emulator"
    units_per_actuator: int = 16
    tick_ns: int = 10_000
    max_rows: int = 4096
    min_interval_ticks: int = 90

    def __post_init__(self) -> None:
        for name, low, high in (("device_id", 0, 2**32 - 1), ("units_per_actuator", 1, 32),
                                ("tick_ns", 1, 2**32 - 1), ("max_rows", 0, 2**32 - 1),
                                ("min_interval_ticks", 0, 2**32 - 1)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
                raise ValueError(f"{name}={value!r} must be an integer in [{low}, {high}]")

    def identity(self) -> Identity:
        return Identity(self.device_id, 2, self.units_per_actuator, self.tick_ns, self.max_rows,
                        self.min_interval_ticks, self.name)


@dataclass(frozen=True)
class ExecutedRow:
    """A transition the device really made, at ``tick`` of its run clock.

    ``safety`` marks the all-OFF rows of a STOP or link loss.
    """

    tick: int
    actuator: int
    unit: int
    state: int
    level: int
    safety: bool = False

    def pack(self) -> bytes:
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
    on_run_complete : callable, optional
        Called with the device after a run executes its last row.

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
        on_run_complete: Callable[[Device], None] | None = None,
    ) -> None:
        self.config = config or DeviceConfig()
        self._resources = dict(resources or {})
        self._on_run_complete = on_run_complete
        self._decoder = FrameDecoder()
        self._cache: tuple[int, int, bytes, bytes] | None = None
        self.state = DeviceState.IDLE
        self.on = [[False] * (self.config.units_per_actuator + 1) for _ in range(2)]
        self.level = 0
        self.clock = 0
        self.runs = 0
        self.run_initial_level = 0
        self.frames_handled = 0
        self.frame_errors = 0
        self.last_error = 0
        self.log: list[ExecutedRow] = []
        self._staging: _Staging | None = None
        self._table: _Staging | None = None
        self._next_row = 0

    # ------------------------------------------------------------------ inputs
    def receive(self, data: bytes) -> bytes:
        """Feed received bytes; returns the encoded replies (possibly empty)."""
        out = bytearray()
        for item in self._decoder.feed(data):
            if isinstance(item, FrameError):
                self.frame_errors += 1
                nak = Nak(0, NakCode.BAD_FRAME, 0, item.reason)
                out += encode_frame(MsgType.NAK, SEQ_UNKNOWN, nak.pack())
            else:
                out += self.handle(item)
        return bytes(out)

    def handle(self, frame: Frame) -> bytes:
        """Reply to one decoded frame (cached replay for a repeated request)."""
        self.frames_handled += 1
        key = (frame.seq, frame.type, frame.payload)
        if self._cache is not None and self._cache[:3] == key:
            return self._cache[3]
        try:
            if frame.version != PROTOCOL_VERSION:
                raise _Refusal(NakCode.BAD_VERSION, frame.version,
                               f"protocol version {frame.version} is not {PROTOCOL_VERSION}")
            reply_type, payload = self._dispatch(frame)
            reply = encode_frame(reply_type, frame.seq, payload)
        except _Refusal as refusal:
            self.last_error = int(refusal.code)
            nak = Nak(frame.type, refusal.code, refusal.detail, refusal.message)
            reply = encode_frame(MsgType.NAK, frame.seq, nak.pack())
        self._cache = (*key, reply)
        return reply

    def advance(self, ticks: int) -> None:
        """Let ``ticks`` controller ticks of simulated time pass (executes due rows)."""
        if ticks < 0:
            raise ValueError(f"{ticks=} must be >= 0")
        if self.state != DeviceState.RUNNING:
            return
        self.clock += ticks
        self._execute_due()

    def run_to_end(self) -> None:
        """Advance simulated time to the last row of a running table."""
        if self.state == DeviceState.RUNNING and self._table is not None and self._table.rows:
            last = self._table.rows[-1][0] * self._table.scale
            self.advance(max(0, last - self.clock))
        elif self.state == DeviceState.RUNNING:
            self.advance(0)

    def trigger(self) -> None:
        """The external trigger input (camera sync): starts a table waiting for it."""
        if self.state == DeviceState.WAIT_TRIGGER:
            self._begin_run()

    def link_lost(self) -> None:
        """Host gone (hang-up or watchdog): all units OFF, staged table discarded."""
        if self.state != DeviceState.IDLE or self._staging is not None or self._any_on():
            self.last_error = int(NakCode.LINK_LOST)
        self._all_off()
        self._staging = None
        self._table = None
        self.state = DeviceState.IDLE

    # ------------------------------------------------------------------ queries
    def status(self) -> Status:
        """The STATUS reply's content."""
        staging = self._staging or self._table
        expected = staging.header[1] if staging else 0
        received = len(staging.rows) if staging else 0
        return Status(self.state, expected, received, self.clock, self.level, self._masks(),
                      len(self.log), self.runs, self.frame_errors, self.last_error)

    def executed_rows(self) -> list[ExecutedRow]:
        """Transitions made in the current / last run (including safety OFFs)."""
        return list(self.log)

    # ------------------------------------------------------------------ dispatch
    def _dispatch(self, frame: Frame) -> tuple[int, bytes]:
        kind = frame.type
        reply = kind | 0x80
        p = frame.payload
        if kind == MsgType.IDENTIFY:
            return reply, self.config.identity().pack()
        if kind == MsgType.STOP:
            self._all_off()
            self._staging = None
            self._table = None
            self.state = DeviceState.IDLE
            return reply, b""
        if kind == MsgType.STATUS:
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
        raise _Refusal(NakCode.UNKNOWN_TYPE, kind, f"unknown message type 0x{kind:02x}")

    @staticmethod
    def _expect(payload: bytes, size: int, what: str) -> None:
        if len(payload) != size:
            raise _Refusal(NakCode.BAD_LENGTH, len(payload), f"{what} payload must be {size} bytes")

    def _require(self, state: DeviceState, message: str) -> None:
        if self.state != state:
            raise _Refusal(NakCode.BAD_STATE, int(self.state), f"{message} (state is {self.state.name})")

    # ------------------------------------------------------------------ upload
    def _begin(self, p: bytes) -> bytes:
        self._expect(p, HEADER_STRUCT.size, "BEGIN")
        if self.state in (DeviceState.RUNNING, DeviceState.WAIT_TRIGGER):
            raise _Refusal(NakCode.BAD_STATE, int(self.state), "cannot upload while a table runs; STOP first")
        header = HEADER_STRUCT.unpack(p)
        tick_ns, n_rows, initial, lo, hi, units, mask0, mask1, min_ticks = header
        cfg = self.config
        # a new BEGIN always discards whatever was staged (atomic commit)
        self._staging = None
        self._table = None
        self.state = DeviceState.IDLE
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
        self._staging = _Staging(header=header, scale=scale, crc=zlib.crc32(p), shadow=shadow, level=initial)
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
            problem = self._check_row(staging, row)
            if problem:
                self._discard()
                raise _Refusal(NakCode.BAD_ROW, received + i,
                               f"row {received + i}: {problem}; upload discarded")
            staging.rows.append(row)
        staging.crc = zlib.crc32(p[4:], staging.crc)
        if len(staging.rows) == staging.header[1]:
            self.state = DeviceState.RECEIVED
        return struct.pack("<I", len(staging.rows))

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
            return f"unit {actuator}.{unit} is already {'ON' if state else 'OFF'}"
        if state and any(shadow[1 - actuator][1:]):
            return "switching ON while the other actuator has units ON (co-activation)"
        previous = staging.last_toggle.get((actuator, unit))
        interval = max(min_ticks * staging.scale, self.config.min_interval_ticks)
        if previous is not None and (tick - previous) * staging.scale < max(interval, 1):
            return (f"unit {actuator}.{unit} toggles {tick - previous} ticks after its previous toggle "
                    f"(minimum {interval} device ticks)")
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
        crc = staging.crc & 0xFFFFFFFF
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
        assert table is not None  # guaranteed by the ARMED state
        wanted = (table.header[6], table.header[7])
        if self._masks() != wanted:
            raise _Refusal(NakCode.STATE_MISMATCH, self._masks()[0] | self._masks()[1] << 16,
                           f"units ON are 0x{self._masks()[0]:x}/0x{self._masks()[1]:x}, the table starts "
                           f"from 0x{wanted[0]:x}/0x{wanted[1]:x} (STOP switches all OFF)")

    def _begin_run(self) -> None:
        assert self._table is not None  # only an armed (verified) table starts
        self.state = DeviceState.RUNNING
        self.run_initial_level = self._table.header[2]
        self.clock = 0
        self.log = []
        self._next_row = 0
        self._execute_due()

    def _execute_due(self) -> None:
        table = self._table
        assert table is not None
        rows = table.rows
        while self._next_row < len(rows) and rows[self._next_row][0] * table.scale <= self.clock:
            tick, actuator, unit, state, level = rows[self._next_row]
            self.on[actuator][unit] = bool(state)
            self.level = level
            self.log.append(ExecutedRow(tick * table.scale, actuator, unit, state, level))
            self._next_row += 1
        if self._next_row == len(rows):
            self.state = DeviceState.DONE
            self.runs += 1
            self._staging = None
            self._table = None
            if self._on_run_complete is not None:
                self._on_run_complete(self)

    def _all_off(self) -> None:
        running = self.state in (DeviceState.RUNNING, DeviceState.WAIT_TRIGGER, DeviceState.DONE)
        for side in (0, 1):
            for k in range(1, len(self.on[side])):
                if self.on[side][k]:
                    self.on[side][k] = False
                    self.level += -1 if side == 0 else 1
                    if running:
                        self.log.append(ExecutedRow(self.clock, side, k, 0, self.level, safety=True))
        self.level = 0

    def _read(self, p: bytes) -> bytes:
        self._expect(p, _READ.size, "READ")
        resource, offset, size = _READ.unpack(p)
        if resource == RESOURCE_LOG:
            blob = b"".join(row.pack() for row in self.log)
        elif resource in self._resources:
            blob = self._resources[resource]()
        else:
            raise _Refusal(NakCode.BAD_RESOURCE, resource, f"no resource {resource}")
        size = min(size, MAX_PAYLOAD - _DATA.size)
        if resource == RESOURCE_LOG:
            size -= size % ROW_STRUCT.size
        return _DATA.pack(resource, offset, len(blob)) + blob[offset : offset + size]
