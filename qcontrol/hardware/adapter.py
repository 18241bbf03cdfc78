"""Host side of the protocol: send a switching table to a PZT driver and run it, safely.

:class:`Adapter` speaks :mod:`~qcontrol.hardware.protocol` over any port
(:func:`~qcontrol.hardware.ports.open_port` for serial devices and pyserial URLs).  It is
stop-and-wait: one request in flight, a fresh sequence number per request, the reply
awaited for ``timeout`` seconds and the *same* frame resent up to ``retries`` times
(the device replays its cached reply to a repeat, so a retry never executes twice).
A ``NAK BAD_FRAME`` (the device saw a damaged frame) triggers an immediate resend.

Safety on the host side, before a single byte of a table is sent:

* every row's level lies in the plant's bounds (the plant given, else the table's) and
  in the device's hardware range; units exist on the device;
* the table's tick is a multiple of the device tick and its size within capacity;
* after upload, the device's CRC-32 of what it received must equal the table's.

Errors are :class:`HardwareError` subclasses (``OSError``): :class:`LinkTimeout`,
:class:`LinkLost`, :class:`DeviceRefused` (a NAK, with its code), :class:`WrongDevice`;
a table that must not be sent raises ``ValueError``.
"""

from __future__ import annotations

import json
import os
import struct
import time
from dataclasses import dataclass
from typing import Any

from qcontrol.export.table import ROW_STRUCT, SwitchingTable
from qcontrol.hardware.device import RESOURCE_LOG, ExecutedRow
from qcontrol.hardware.ports import Port, open_port
from qcontrol.hardware.protocol import (
    MAX_PAYLOAD,
    ROWS_PER_CHUNK,
    SEQ_UNKNOWN,
    DeviceState,
    Frame,
    FrameDecoder,
    Identity,
    MsgType,
    Nak,
    NakCode,
    Status,
    encode_frame,
)
from qcontrol.plant import Plant

__all__ = [
    "Adapter",
    "DeviceRefused",
    "HardwareError",
    "LinkLost",
    "LinkTimeout",
    "RunReport",
    "UploadResult",
    "WrongDevice",
    "check_table_for_device",
]


class HardwareError(OSError):
    """Base of every link / device error (an ``OSError``: the CLI prints one line)."""


class LinkTimeout(HardwareError):
    """No valid reply within the timeout, after every retry."""


class LinkLost(HardwareError):
    """The port failed (device unplugged, pty closed, read/write error)."""


class WrongDevice(HardwareError):
    """The device is not the one expected (id or protocol)."""


class DeviceRefused(HardwareError):
    """The device answered NAK; ``.nak`` holds the code, detail and its message."""

    def __init__(self, request: str, nak: Nak) -> None:
        super().__init__(f"device refused {request}: {nak.code_name} ({nak.message})")
        self.nak = nak


@dataclass(frozen=True)
class UploadResult:
    """What an upload took: rows, frames and bytes on the wire, resends, wall time."""

    rows: int
    frames: int
    bytes_sent: int
    retransmissions: int
    seconds: float
    crc32: int

    @property
    def rows_per_second(self) -> float:
        return self.rows / self.seconds if self.seconds > 0 else float("inf")

    @property
    def bytes_per_second(self) -> float:
        return self.bytes_sent / self.seconds if self.seconds > 0 else float("inf")


@dataclass(frozen=True)
class RunReport:
    """Result of :meth:`Adapter.run`: identity, upload, final status, executed rows.

    ``matches_table`` says whether the executed transitions equal the table's rows
    (tick for tick in device ticks, unit for unit); ``simulation`` is the emulator's
    simulated response (``None`` on real hardware).
    """

    identity: Identity
    upload: UploadResult
    status: Status
    executed: tuple[ExecutedRow, ...]
    matches_table: bool
    mismatch: str
    simulation: dict[str, Any] | None

    def to_text(self) -> str:
        """Human summary (what ``qcontrol send`` prints)."""
        lines = [
            f"device {self.identity.device_id} ({self.identity.name}), protocol {self.identity.protocol}, "
            f"tick {self.identity.tick_ns} ns, capacity {self.identity.max_rows} rows",
            f"upload: {self.upload.rows} rows in {self.upload.frames} frames, {self.upload.bytes_sent} bytes, "
            f"{self.upload.retransmissions} resends, {self.upload.seconds * 1e3:.1f} ms "
            f"({self.upload.rows_per_second:.0f} rows/s), CRC-32 0x{self.upload.crc32:08x} verified",
            f"device state {self.status.state.name}, level {self.status.level}, "
            f"{len(self.executed)} transitions executed, runs {self.status.runs}",
            "executed transitions equal the table" if self.matches_table else f"MISMATCH: {self.mismatch}",
        ]
        sim = self.simulation
        if sim:
            lines.append(
                f"simulated response ({sim['plant']}): final {sim['final_angle_deg']:.4f} deg, peak "
                f"{sim['peak_angle_deg']:.4f} deg, residual vibration {sim['residual_levels']:.3e} levels, "
                f"settling {sim['settling_time_s'] * 1e3:.2f} ms")
        return "\n".join(lines)


def check_table_for_device(table: SwitchingTable, identity: Identity, plant: Plant | None = None) -> None:
    """Refuse (``ValueError``) a table this device must not receive.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.export import build_table
    >>> from qcontrol.hardware import check_table_for_device
    >>> from qcontrol.hardware.protocol import Identity
    >>> dev = Identity(1, 2, 16, 10_000, 4096, 90, "emulator")
    >>> table = build_table(qc.Timeline(times=[0.0], deltas=[4]))
    >>> check_table_for_device(table, dev, qc.Plant.thesis().replace(max_level=3))
    Traceback (most recent call last):
    ...
    ValueError: row 3 commands level 4, outside the plant's bounds [0, 3]: not sent
    """
    model = plant if plant is not None else table.plant
    lo, hi = (model.min_level, model.max_level) if model is not None else (table.min_level, table.max_level)
    units = identity.units_per_actuator
    levels = [table.initial_level, *table.level.tolist()]
    for i, level in enumerate(levels):
        if not lo <= level <= hi:
            where = "the initial level" if i == 0 else f"row {i - 1}"
            raise ValueError(f"{where} commands level {level}, outside the plant's bounds "
                             f"[{lo}, {hi}]: not sent")
        if abs(level) > units:
            raise ValueError(f"level {level} needs more than the device's {units} units per actuator: not sent")
    if table.units_per_actuator != units:
        raise ValueError(f"the table is for {table.units_per_actuator} units per actuator, "
                         f"the device has {units}")
    if table.tick_ns % identity.tick_ns:
        raise ValueError(f"the table tick {table.tick_ns} ns is not a multiple of the device tick "
                         f"{identity.tick_ns} ns: re-export with --tick {identity.tick_ns / 1000:g}us")
    if table.n_rows > identity.max_rows:
        raise ValueError(f"the table has {table.n_rows} rows, more than the device's capacity of "
                         f"{identity.max_rows}: not sent")


class Adapter:
    """Host end of the link to one PZT driver.

    Parameters
    ----------
    port : Port
        An open port (pyserial ``Serial``, :class:`~qcontrol.hardware.ports.FdPort`, ...).
    timeout : float
        Seconds to wait for each reply before resending.
    retries : int
        Resends of a request before :class:`LinkTimeout`.
    expected_device_id : int, optional
        Refuse (:class:`WrongDevice`) any other device.

    Examples
    --------
    >>> from qcontrol.hardware import Adapter, Emulator, LoopbackPort
    >>> with Adapter(LoopbackPort(Emulator())) as host:
    ...     host.identify().units_per_actuator, host.status().state.name
    (16, 'IDLE')
    """

    def __init__(self, port: Port, *, timeout: float = 0.5, retries: int = 3,
                 expected_device_id: int | None = None, poll_s: float = 0.005) -> None:
        if not timeout > 0:
            raise ValueError(f"{timeout=} must be > 0 seconds")
        if isinstance(retries, bool) or not isinstance(retries, int) or retries < 0:
            raise ValueError(f"{retries=} must be an integer >= 0")
        self.port = port
        self.timeout = float(timeout)
        self.retries = retries
        self.expected_device_id = expected_device_id
        self.port.timeout = poll_s
        self._decoder = FrameDecoder()
        self._seq = int.from_bytes(os.urandom(2), "little") % SEQ_UNKNOWN
        self.frames_sent = 0
        self.bytes_sent = 0
        self.retransmissions = 0
        self._identity: Identity | None = None

    @classmethod
    def open(cls, url: str, *, baudrate: int = 115200, **options: Any) -> Adapter:
        """Open a serial device path or pyserial URL and wrap it.

        Examples
        --------
        >>> from qcontrol.hardware import Adapter, LinkTimeout
        >>> host = Adapter.open("loop://", timeout=0.05, retries=0)  # a loopback hears itself
        >>> try:
        ...     host.identify()
        ... except LinkTimeout as error:
        ...     print("timeout")
        timeout
        >>> host.close()
        """
        return cls(open_port(url, baudrate=baudrate), **options)

    def close(self) -> None:
        """Close the port."""
        self.port.close()

    def __enter__(self) -> Adapter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ------------------------------------------------------------------ transport
    def _next_seq(self) -> int:
        self._seq = (self._seq + 1) % SEQ_UNKNOWN
        return self._seq

    def _send(self, wire: bytes) -> None:
        try:
            self.port.write(wire)
        except OSError as error:
            raise LinkLost(f"link lost while sending: {error}") from None
        self.frames_sent += 1
        self.bytes_sent += len(wire)

    def request(self, msg_type: MsgType, payload: bytes = b"", *, what: str | None = None) -> Frame:
        """Send one request and return the device's reply (a NAK raises :class:`DeviceRefused`)."""
        name = what or MsgType(msg_type).name
        seq = self._next_seq()
        wire = encode_frame(msg_type, seq, payload)
        for attempt in range(self.retries + 1):
            if attempt:
                self.retransmissions += 1
            self._send(wire)
            reply = self._await(seq)
            if reply is None:
                continue
            if reply.type == MsgType.NAK:
                raise DeviceRefused(name, Nak.unpack(reply.payload))
            if reply.type != (int(msg_type) | 0x80):
                raise HardwareError(f"device answered {name} with message type 0x{reply.type:02x}")
            return reply
        raise LinkTimeout(f"no reply to {name} (seq {seq}) after {self.retries + 1} attempt(s) of "
                          f"{self.timeout:g} s: is the device connected and powered?")

    def _await(self, seq: int) -> Frame | None:
        """Reply to ``seq``, or ``None`` to resend (timeout or the device saw a bad frame)."""
        deadline = time.monotonic() + self.timeout
        while time.monotonic() < deadline:
            try:
                data = self.port.read(self.port.in_waiting or 1)
            except OSError as error:
                raise LinkLost(f"link lost: {error}") from None
            for item in self._decoder.feed(data):
                if not isinstance(item, Frame) or not item.type & 0x80:
                    continue  # damaged reply (wait, resend) or an echo of a request
                if item.seq == SEQ_UNKNOWN and item.type == MsgType.NAK:
                    nak = Nak.unpack(item.payload)
                    if nak.code == NakCode.BAD_FRAME:
                        return None
                if item.seq == seq:
                    return item
        return None

    # ------------------------------------------------------------------ commands
    def identify(self) -> Identity:
        """Who is there (checks ``expected_device_id``)."""
        try:
            identity = Identity.unpack(self.request(MsgType.IDENTIFY).payload)
        except ValueError as error:
            raise WrongDevice(str(error)) from None
        if self.expected_device_id is not None and identity.device_id != self.expected_device_id:
            raise WrongDevice(f"wrong device: expected id {self.expected_device_id}, found id "
                              f"{identity.device_id} ({identity.name})")
        self._identity = identity
        return identity

    def status(self) -> Status:
        """The device's state, upload progress, clock, live units and counters."""
        return Status.unpack(self.request(MsgType.STATUS).payload)

    def stop(self) -> None:
        """Stop whatever runs and switch every unit OFF (always answered)."""
        self.request(MsgType.STOP)

    def arm(self) -> None:
        """Arm the verified table."""
        self.request(MsgType.ARM)

    def start(self, *, on_trigger: bool = False) -> None:
        """Start the armed table now, or when the trigger input fires."""
        self.request(MsgType.START, bytes([1 if on_trigger else 0]))

    def trigger(self) -> None:
        """Software trigger (stands in for the trigger input of a table started on trigger)."""
        self.request(MsgType.TRIGGER)

    def upload(self, table: SwitchingTable, *, plant: Plant | None = None) -> UploadResult:
        """Check, upload (BEGIN, CHUNKs, VERIFY) and verify ``table``; nothing runs yet."""
        identity = self._identity or self.identify()
        check_table_for_device(table, identity, plant)
        frames, sent, resends = self.frames_sent, self.bytes_sent, self.retransmissions
        started = time.perf_counter()
        self.request(MsgType.BEGIN, table.header_bytes())
        per_chunk = min(ROWS_PER_CHUNK, (MAX_PAYLOAD - 4) // ROW_STRUCT.size)
        for offset in range(0, table.n_rows, per_chunk):
            stop = min(offset + per_chunk, table.n_rows)
            payload = struct.pack("<I", offset) + table.row_bytes(offset, stop)
            reply = self.request(MsgType.CHUNK, payload, what=f"CHUNK of rows {offset}..{stop - 1}")
            (received,) = struct.unpack("<I", reply.payload)
            if received != stop:
                raise HardwareError(f"device holds {received} rows after the chunk ending at row {stop}")
        crc = table.checksum()
        (echo,) = struct.unpack("<I", self.request(MsgType.VERIFY, struct.pack("<I", crc)).payload)
        if echo != crc:
            raise HardwareError(f"device verified CRC-32 0x{echo:08x}, the table's is 0x{crc:08x}")
        return UploadResult(table.n_rows, self.frames_sent - frames, self.bytes_sent - sent,
                            self.retransmissions - resends, time.perf_counter() - started, crc)

    def wait(self, *, until: tuple[DeviceState, ...] = (DeviceState.DONE,), timeout_s: float = 30.0,
             period_s: float = 0.01) -> Status:
        """Poll STATUS until the state is one of ``until`` (also a heartbeat for the watchdog)."""
        deadline = time.monotonic() + timeout_s
        while True:
            status = self.status()
            if status.state in until:
                return status
            if time.monotonic() > deadline:
                raise LinkTimeout(f"device still {status.state.name} after {timeout_s:g} s")
            time.sleep(period_s)

    def read_resource(self, resource: int) -> bytes:
        """Whole READ resource (0: executed log, 1: emulator simulation report)."""
        out = bytearray()
        total = None
        while total is None or len(out) < total:
            reply = self.request(MsgType.READ, struct.pack("<BIH", resource, len(out), MAX_PAYLOAD))
            _, offset, total = struct.unpack("<BII", reply.payload[:9])
            piece = reply.payload[9:]
            if offset != len(out) or (not piece and len(out) < total):
                raise HardwareError(f"READ of resource {resource} returned offset {offset}, "
                                    f"expected {len(out)}")
            out += piece
        return bytes(out)

    def executed_rows(self) -> list[ExecutedRow]:
        """Transitions the device executed in its current / last run."""
        blob = self.read_resource(RESOURCE_LOG)
        rows = []
        for i in range(0, len(blob), ROW_STRUCT.size):
            tick, actuator, unit, state, level = ROW_STRUCT.unpack_from(blob, i)
            rows.append(ExecutedRow(tick, actuator, unit, state & 1, level, bool(state & 0x80)))
        return rows

    def simulation_report(self) -> dict[str, Any] | None:
        """The emulator's simulated response to the last run (``None`` if the device has none)."""
        try:
            blob = self.read_resource(1)
        except DeviceRefused as error:
            if error.nak.code == NakCode.BAD_RESOURCE:
                return None
            raise
        return json.loads(blob.decode("utf-8")) if blob else None

    def run(self, table: SwitchingTable, *, plant: Plant | None = None, on_trigger: bool = False,
            timeout_s: float = 30.0) -> RunReport:
        """Identify, upload, verify, arm, start, wait for the end, read back what ran."""
        identity = self.identify()
        upload = self.upload(table, plant=plant)
        self.arm()
        self.start(on_trigger=on_trigger)
        if on_trigger:
            self.trigger()
        status = self.wait(timeout_s=timeout_s)
        executed = tuple(self.executed_rows())
        scale = table.tick_ns // identity.tick_ns
        expected = [(t * scale, a, u, s, lv) for t, _, a, u, s, lv in table.rows()]
        got = [(r.tick, r.actuator, r.unit, r.state, r.level) for r in executed if not r.safety]
        mismatch = ""
        if got != expected:
            first = next((i for i, (g, e) in enumerate(zip(got, expected, strict=False)) if g != e),
                         min(len(got), len(expected)))
            mismatch = (f"{len(got)} executed vs {len(expected)} table rows; first difference at row {first}: "
                        f"{got[first] if first < len(got) else None} vs "
                        f"{expected[first] if first < len(expected) else None}")
        return RunReport(identity, upload, status, executed, not mismatch, mismatch, self.simulation_report())
