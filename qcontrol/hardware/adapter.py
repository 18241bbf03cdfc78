"""Host side of the protocol: send a switching table to a PZT driver and run it, safely.

:class:`Adapter` speaks :mod:`~qcontrol.hardware.protocol` over any port
(:func:`~qcontrol.hardware.ports.open_port` for serial devices and pyserial URLs).  It is
stop-and-wait: one request in flight, a fresh sequence number per request, the reply
awaited for ``timeout`` seconds and the *same* frame resent up to ``retries`` times
(the device replays its cached reply to the exact frame it executed last, so a retry
never executes twice, and refuses any older seq as a late duplicate).  A ``NAK
BAD_FRAME`` (the device saw damaged bytes) or a damaged reply triggers a resend after a
back-off (10 ms, doubling), and a final failure says how many frames were damaged.

**Sessions.** Before its first request an adapter opens a session: it sends a lone
``0x00`` (the device drops any half frame it holds), clears its own input, and sends
``OPEN`` with a fresh nonce and its name (``host_name``), which switches every unit OFF,
discards whatever the device had staged or was running, and hands out the session token
every later frame carries.  If another host opens a session, the next request fails
with :class:`~qcontrol.hardware.errors.SessionTakenOver` naming it.  So a new host never
inherits a running table, not
even after an unplug/replug so quick that the device did not notice the link loss;
:attr:`Adapter.session` tells what the device had been doing.

Safety on the host side, before a single byte of a table is sent:
:func:`~qcontrol.hardware.safety.check_table_for_device` (plant bounds, units, tick,
capacity, 32-bit clock, the device's minimum switching interval); after upload, the
device's CRC-32 of what it received must equal the table's.  :meth:`Adapter.run` (from
:class:`~qcontrol.hardware.target.TableTarget`) sends STOP if anything fails after the
upload began.

Errors are :class:`~qcontrol.hardware.errors.HardwareError` subclasses (``OSError``);
a table that must not be sent raises ``ValueError``.
"""

from __future__ import annotations

import json
import os
import socket
import struct
import time
import warnings
from typing import Any

from qcontrol.export.table import SwitchingTable
from qcontrol.export.wire import HEADER_STRUCT, ROW_STRUCT
from qcontrol.hardware.device import MIN_PAYLOAD, ExecutedRow
from qcontrol.hardware.errors import (
    DeviceRefused,
    HardwareError,
    LinkLost,
    LinkTimeout,
    ResourceChanged,
    RunAborted,
    RunTimeout,
    SessionTakenOver,
    WrongDevice,
)
from qcontrol.hardware.ports import Port, open_port
from qcontrol.hardware.protocol import (
    MAX_PAYLOAD,
    PROTOCOL_VERSION,
    RESOURCE_LOG,
    RESOURCE_PLANT,
    RESOURCE_SIMULATION,
    SEQ_UNKNOWN,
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
    open_payload,
    seq_newer,
)
from qcontrol.hardware.safety import check_start_units, check_table_for_device
from qcontrol.hardware.target import RunReport, TableTarget, UploadResult, check_wait_seconds
from qcontrol.plant import Plant

__all__ = [
    "Adapter",
    "DeviceRefused",
    "HardwareError",
    "LinkLost",
    "LinkTimeout",
    "ResourceChanged",
    "RunAborted",
    "RunReport",
    "RunTimeout",
    "SessionTakenOver",
    "UploadResult",
    "WrongDevice",
    "check_table_for_device",
]


class Adapter(TableTarget):
    """Host end of the link to one PZT driver.

    Parameters
    ----------
    port : Port
        An open port (pyserial ``Serial``, :class:`~qcontrol.hardware.ports.FdPort`, ...).
    timeout_s : float
        Seconds to wait for each reply before resending (the device must answer within
        it; 0.5 s by default).  ``timeout`` is its deprecated alias.
    retries : int
        Resends of a request before :class:`LinkTimeout`.
    expected_device_id : int, optional
        Refuse (:class:`WrongDevice`) any other device.
    session : bool
        Open a session (``OPEN``: all units OFF, device reset) before the first request
        (default).  ``False`` only to look at a device as it is (diagnostics, tests):
        such an adapter sends no token, and the device answers only IDENTIFY, STATUS,
        READ and STOP from it.
    host_name : str, optional
        How this host names itself in OPEN (default ``"qcontrol pid N on HOST"``); a host
        whose session is taken over is told this name.
    backoff_s : float
        First back-off before resending after a damaged frame (doubles each time).
    window : int
        CHUNKs in flight during an upload (1: stop-and-wait, the default).  With more,
        the host sends up to ``window`` CHUNKs before it waits, takes the device's
        cumulative "rows received" as the acknowledgement, and goes back to the first row
        the device lacks after a loss (``NAK OUT_OF_ORDER`` names it); the device checks
        and stages rows exactly as before, so the atomic commit is unchanged.  The device
        must buffer ``window`` frames (257 bytes each) or keep up with the line.

    Examples
    --------
    >>> from qcontrol.hardware import Adapter, Emulator, LoopbackPort
    >>> with Adapter(LoopbackPort(Emulator())) as host:
    ...     host.identify().units_per_actuator, host.status().state.name, host.session.session
    (16, 'IDLE', 1)
    """

    def __init__(self, port: Port, *, timeout_s: float = 0.5, retries: int = 3,
                 expected_device_id: int | None = None, poll_s: float = 0.005, session: bool = True,
                 host_name: str | None = None, backoff_s: float = 0.01, window: int = 1,
                 timeout: float | None = None) -> None:
        if timeout is not None:  # the old name, kept for one release
            warnings.warn("Adapter(timeout=...) is deprecated; use timeout_s=... (seconds)",
                          DeprecationWarning, stacklevel=2)
            timeout_s = timeout
        check_wait_seconds("timeout_s", timeout_s)
        if isinstance(window, bool) or not isinstance(window, int) or not 1 <= window <= 16:
            raise ValueError(f"{window=} must be an integer in [1, 16] (CHUNKs in flight)")
        self.window = window
        check_wait_seconds("backoff_s", backoff_s)
        if isinstance(retries, bool) or not isinstance(retries, int) or retries < 0:
            raise ValueError(f"{retries=} must be an integer >= 0")
        self.port = port
        self.timeout_s = float(timeout_s)
        self.retries = retries
        self.expected_device_id = expected_device_id
        self.port.timeout = poll_s
        self._decoder = FrameDecoder()
        self._seq = int.from_bytes(os.urandom(2), "little") % SEQ_UNKNOWN
        self._open_session = session
        self.session: SessionInfo | None = None
        self.frames_sent = 0
        self.bytes_sent = 0
        self.retransmissions = 0
        self.damaged_replies = 0  # frames from the device that failed COBS / CRC
        self.bad_frame_naks = 0  # NAK BAD_FRAME: the device saw damaged bytes from us
        self.round_trips: list[float] = []  # seconds from the last send to the reply, per request
        self.backoff_s = float(backoff_s)
        self.host_name = host_name or f"qcontrol pid {os.getpid()} on {socket.gethostname()}"[:48]
        self.token = 0
        self._backlog: list[Frame | FrameError] = []  # decoded replies not looked at yet (windowed upload)
        self.last_status: Status | None = None
        self._identity: Identity | None = None

    @classmethod
    def open(cls, url: str, *, baudrate: int = 115200, **options: Any) -> Adapter:
        """Open a serial device path or pyserial URL (115200 8N1, raw) and wrap it.

        Examples
        --------
        >>> from qcontrol.hardware import Adapter, LinkTimeout
        >>> host = Adapter.open("loop://", timeout_s=0.05, retries=0)  # a loopback hears itself
        >>> try:
        ...     host.identify()
        ... except LinkTimeout as error:
        ...     print(str(error).split(" (seq")[0])
        no reply to OPEN
        >>> host.close()
        """
        if isinstance(baudrate, bool) or not isinstance(baudrate, int) or baudrate <= 0:
            raise ValueError(f"{baudrate=} must be a positive integer (bits per second)")
        return cls(open_port(url, baudrate=baudrate), **options)

    def close(self) -> None:
        """Close the port (the session ends; the device's link-loss rule switches all units OFF).

        Examples
        --------
        >>> from qcontrol.hardware import Adapter, Emulator, LinkLost, LoopbackPort
        >>> host = Adapter(LoopbackPort(Emulator()))
        >>> host.identify().device_id
        1
        >>> host.close()
        >>> try:
        ...     host.status()
        ... except LinkLost as error:
        ...     print(error)
        link lost while sending: [Errno 5] port is closed
        """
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

    def open_session(self) -> SessionInfo:
        """Start a session: flush the link, then OPEN (all units OFF, device state reset).

        Called automatically before the first request (unless ``session=False``); call
        it again to reset the device explicitly.

        Examples
        --------
        >>> from qcontrol.hardware import Adapter, Emulator, LoopbackPort
        >>> emulator = Emulator()
        >>> with Adapter(LoopbackPort(emulator)) as host:
        ...     host.open_session().describe()
        'session 1; the device was IDLE with all units OFF'
        """
        try:
            self.port.write(b"\x00")  # a lone delimiter: the device drops any half frame it holds
        except OSError as error:
            raise LinkLost(f"link lost while opening the session: {error}") from None
        reset = getattr(self.port, "reset_input_buffer", None)
        if reset is not None:
            reset()
        self._decoder = FrameDecoder()
        self._backlog = []
        nonce = int.from_bytes(os.urandom(4), "little") or 1
        try:
            reply = self.request(MsgType.OPEN, open_payload(nonce, self.host_name))
        except DeviceRefused as error:
            if error.nak.code in (NakCode.BAD_VERSION, NakCode.UNKNOWN_TYPE):
                raise WrongDevice(f"the device does not speak protocol {PROTOCOL_VERSION}: {error}") from None
            raise
        try:
            self.session = SessionInfo.unpack(reply.payload)
        except ValueError as error:
            raise WrongDevice(f"the device's reply to OPEN is not a session ({error}): not a qcontrol PZT "
                              f"driver (protocol {PROTOCOL_VERSION})") from None
        self.token = self.session.token
        return self.session

    def request(self, msg_type: MsgType, payload: bytes = b"", *, what: str | None = None) -> Frame:
        """Send one request and return the device's reply (a NAK raises :class:`DeviceRefused`).

        Resends the same frame after ``timeout`` (up to ``retries`` times) or at once after
        a ``NAK BAD_FRAME``; opens the session first if none is open.

        Examples
        --------
        >>> from qcontrol.hardware import Adapter, DeviceRefused, Emulator, LoopbackPort
        >>> from qcontrol.hardware.protocol import MsgType
        >>> with Adapter(LoopbackPort(Emulator())) as host:
        ...     host.request(MsgType.STATUS).type == MsgType.STATUS | 0x80
        ...     try:
        ...         host.request(MsgType.ARM)
        ...     except DeviceRefused as error:
        ...         print(error.nak.code_name)
        True
        BAD_STATE
        """
        if self.session is None and self._open_session and msg_type != MsgType.OPEN:
            self.open_session()
        name = what or MsgType(msg_type).name
        seq = self._next_seq()
        token = self.token
        wire = encode_frame(msg_type, seq, payload, token=token)
        damaged = naks = timeouts = 0
        backoff = self.backoff_s
        for attempt in range(self.retries + 1):
            if attempt:
                self.retransmissions += 1
            self._send(wire)
            sent = time.monotonic()
            reply, why = self._await(seq, token)
            if reply is None:
                damaged += why == "damaged reply"
                naks += why == "BAD_FRAME"
                timeouts += why == "timeout"
                if why != "timeout" and attempt < self.retries:
                    self._drain(min(backoff, self.timeout_s))  # a noise burst ends before the resend
                    backoff *= 2
                continue
            self.round_trips.append(time.monotonic() - sent)
            if reply.version != PROTOCOL_VERSION:
                raise WrongDevice(f"the device answered {name} in protocol {reply.version}, this host speaks "
                                  f"{PROTOCOL_VERSION}")
            if reply.type == MsgType.NAK:
                raise self._refusal(name, Nak.unpack(reply.payload))
            if reply.type != (int(msg_type) | 0x80):
                raise HardwareError(f"device answered {name} with message type 0x{reply.type:02x}")
            return reply
        attempts = f"{self.retries + 1} attempt(s) of {self.timeout_s:g} s"
        if damaged or naks:
            raise LinkTimeout(f"no valid reply to {name} (seq {seq}) after {attempts}: the link damaged frames "
                              f"({naks} request(s) reported damaged by the device (NAK BAD_FRAME), {damaged} "
                              f"damaged reply(ies), {timeouts} timeout(s)): check the cable, baud rate and "
                              "noise")
        raise LinkTimeout(f"no reply to {name} (seq {seq}) after {attempts}: is the device connected and "
                          "powered?")

    def _refusal(self, name: str, nak: Nak) -> HardwareError:
        """The exception for a NAK to request ``name`` (one mapping for every request path):
        ``BAD_SESSION`` is :class:`SessionTakenOver` (the device is another host's now, so no
        safety STOP goes into its session), anything else :class:`DeviceRefused`."""
        if nak.code == NakCode.BAD_SESSION:
            mine = f"session {self.session.session}" if self.session else "this host's session"
            return SessionTakenOver(f"{name} refused: {mine} ({self.host_name!r}) is over: {nak.message}")
        return DeviceRefused(name, nak)

    def _drain(self, seconds: float) -> None:
        """Read and drop input for ``seconds`` (the back-off before a resend)."""
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            try:
                data = self.port.read(self.port.in_waiting or 1)
            except OSError as error:
                raise LinkLost(f"link lost: {error}") from None
            self._decoder.feed(data)

    def _await(self, seq: int, token: int) -> tuple[Frame | None, str]:
        """Reply to ``seq`` / ``token``, or ``None`` and why (timeout, BAD_FRAME, damaged reply)."""
        deadline = time.monotonic() + self.timeout_s
        while time.monotonic() < deadline:
            try:
                data = self.port.read(self.port.in_waiting or 1)
            except OSError as error:
                raise LinkLost(f"link lost: {error}") from None
            why = ""
            for item in self._decoder.feed(data):
                if isinstance(item, FrameError):
                    self.damaged_replies += 1
                    why = why or "damaged reply"
                    continue
                if not item.type & 0x80:
                    continue  # an echo of a request
                if item.seq == seq and item.token == token:
                    return item, ""  # even if a BAD_FRAME came first in this batch
                if item.seq == SEQ_UNKNOWN and item.type == MsgType.NAK and \
                        Nak.unpack(item.payload).code == NakCode.BAD_FRAME:
                    self.bad_frame_naks += 1
                    why = "BAD_FRAME"
            if why:
                return None, why
        return None, "timeout"

    # ------------------------------------------------------------------ commands
    def identify(self) -> Identity:
        """Who is there; refuses another id, another protocol, another actuator count, and a
        ``max_payload`` below :data:`~qcontrol.hardware.device.MIN_PAYLOAD` (no table would fit).

        Examples
        --------
        >>> from qcontrol.hardware import Adapter, DeviceConfig, Emulator, LoopbackPort
        >>> with Adapter(LoopbackPort(Emulator(DeviceConfig(device_id=7, max_payload=68)))) as host:
        ...     i = host.identify()
        >>> i.device_id, i.rows_per_chunk
        (7, 8)
        """
        try:
            identity = Identity.unpack(self.request(MsgType.IDENTIFY).payload)
        except ValueError as error:
            raise WrongDevice(str(error)) from None
        if identity.protocol != PROTOCOL_VERSION:
            raise WrongDevice(f"the device ({identity.name}) speaks protocol {identity.protocol}, this host "
                              f"speaks {PROTOCOL_VERSION}")
        if identity.actuators != 2:
            raise WrongDevice(f"the device ({identity.name}) drives {identity.actuators} actuator(s); "
                              "a qcontrol table needs the antagonistic pair (2)")
        if identity.max_payload < MIN_PAYLOAD:
            raise WrongDevice(f"the device ({identity.name}) announces max_payload={identity.max_payload} "
                              f"bytes; an upload needs >= {MIN_PAYLOAD} (BEGIN carries the "
                              f"{HEADER_STRUCT.size}-byte table header): no table can be sent to it")
        if self.expected_device_id is not None and identity.device_id != self.expected_device_id:
            raise WrongDevice(f"wrong device: expected id {self.expected_device_id}, found id "
                              f"{identity.device_id} ({identity.name})")
        self._identity = identity
        return identity

    def status(self) -> Status:
        """The device's state, upload progress, clock, live units and counters.

        Examples
        --------
        >>> from qcontrol.hardware import Adapter, Emulator, LoopbackPort
        >>> with Adapter(LoopbackPort(Emulator())) as host:
        ...     s = host.status()
        >>> s.state.name, s.level, s.masks, s.runs
        ('IDLE', 0, (0, 0), 0)
        """
        self.last_status = Status.unpack(self.request(MsgType.STATUS).payload)
        return self.last_status

    def stop(self) -> None:
        """Stop whatever runs and switch every unit OFF (always answered).

        Examples
        --------
        >>> import qcontrol as qc
        >>> from qcontrol.export import build_table
        >>> from qcontrol.hardware import Adapter, Emulator, LoopbackPort
        >>> frozen = Emulator(speed=1.0, clock=lambda: 0.0)   # simulated time stands still
        >>> with Adapter(LoopbackPort(frozen)) as host:
        ...     _ = host.upload(build_table(qc.Timeline(times=[0.0, 0.5], deltas=[3, 1])))
        ...     host.arm(); host.start()
        ...     running = host.status()
        ...     host.stop()
        ...     stopped = host.status()
        >>> (running.state.name, running.level), (stopped.state.name, stopped.level, stopped.masks)
        (('RUNNING', 3), ('IDLE', 0, (0, 0)))
        """
        self.request(MsgType.STOP)

    def arm(self) -> None:
        """Arm the verified table.

        Examples
        --------
        >>> import qcontrol as qc
        >>> from qcontrol.export import build_table
        >>> from qcontrol.hardware import Adapter, Emulator, LoopbackPort
        >>> with Adapter(LoopbackPort(Emulator())) as host:
        ...     _ = host.upload(build_table(qc.Timeline(times=[0.0], deltas=[1])))
        ...     host.arm()
        ...     host.status().state.name
        'ARMED'
        """
        self.request(MsgType.ARM)

    def start(self, *, on_trigger: bool = False) -> None:
        """Start the armed table now, or when the trigger input fires.

        Examples
        --------
        >>> import qcontrol as qc
        >>> from qcontrol.export import build_table
        >>> from qcontrol.hardware import Adapter, Emulator, LoopbackPort
        >>> table = build_table(qc.Timeline(times=[0.0, 0.01], deltas=[1, 1]))
        >>> with Adapter(LoopbackPort(Emulator())) as host:   # the emulator runs a table at once
        ...     _ = host.upload(table); host.arm()
        ...     host.start()
        ...     s = host.status()
        >>> s.state.name, s.level
        ('DONE', 2)
        """
        self.request(MsgType.START, bytes([1 if on_trigger else 0]))

    def trigger(self) -> None:
        """Software trigger (stands in for the trigger input of a table started on trigger).

        Examples
        --------
        >>> import qcontrol as qc
        >>> from qcontrol.export import build_table
        >>> from qcontrol.hardware import Adapter, Emulator, LoopbackPort
        >>> with Adapter(LoopbackPort(Emulator())) as host:
        ...     _ = host.upload(build_table(qc.Timeline(times=[0.0], deltas=[2]))); host.arm()
        ...     host.start(on_trigger=True)
        ...     waiting = host.status().state.name
        ...     host.trigger()
        ...     done = host.status()
        >>> waiting, done.state.name, done.level
        ('WAIT_TRIGGER', 'DONE', 2)
        """
        self.request(MsgType.TRIGGER)

    def upload(self, table: SwitchingTable, *, plant: Plant | None = None,
               start_units: tuple[int, int] | None = None) -> UploadResult:
        """Check, upload (BEGIN, CHUNKs sized by the device's ``max_payload``, VERIFY); nothing runs.

        Refused before a byte of it is sent (``ValueError``): a table the device must not
        run (:func:`~qcontrol.hardware.safety.check_table_for_device`) and one that does not
        start from the units the device holds (:func:`~qcontrol.hardware.safety.check_start_units`:
        in a new session every unit is OFF, so the table must start at level 0).

        Examples
        --------
        >>> import qcontrol as qc
        >>> from qcontrol.export import build_table
        >>> from qcontrol.hardware import Adapter, DeviceConfig, Emulator, LoopbackPort
        >>> table = build_table(qc.Timeline(times=[0.0], deltas=[16]))
        >>> with Adapter(LoopbackPort(Emulator(DeviceConfig(max_payload=68)))) as host:
        ...     result = host.upload(table)
        ...     state = host.status().state.name
        >>> result.rows, result.frames, state   # BEGIN + 2 chunks of 8 rows + VERIFY
        (16, 4, 'VERIFIED')
        """
        identity = self._identity or self.identify()
        check_table_for_device(table, identity, plant)
        # else START could only fail: nothing sent (``start_units``: the caller just asked the device)
        check_start_units(table, self.start_units() if start_units is None else start_units)
        frames, sent, resends = self.frames_sent, self.bytes_sent, self.retransmissions
        started = time.perf_counter()
        self.request(MsgType.BEGIN, table.header_bytes())
        per_chunk = identity.rows_per_chunk
        if self.window > 1:
            self._send_chunks_windowed(table, per_chunk)
        for offset in range(0, table.n_rows if self.window == 1 else 0, per_chunk):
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

    def _send_chunks_windowed(self, table: SwitchingTable, per_chunk: int) -> None:
        """Up to ``window`` CHUNKs in flight, cumulative acknowledgements, go-back on a loss."""
        starts = list(range(0, table.n_rows, per_chunk))
        acked = 0  # rows the device holds (its highest "rows received")
        following = 0  # index into starts of the next CHUNK to send
        flight: dict[int, int] = {}  # seq -> row offset of the CHUNK sent with it
        stalls = damaged = 0
        while acked < table.n_rows:
            while len(flight) < self.window and following < len(starts):
                offset = starts[following]
                stop = min(offset + per_chunk, table.n_rows)
                seq = self._next_seq()
                payload = struct.pack("<I", offset) + table.row_bytes(offset, stop)
                self._send(encode_frame(MsgType.CHUNK, seq, payload, token=self.token))
                flight[seq] = offset
                following += 1
            reply, why = self._await_any(flight)
            go_back = None
            if reply is None:
                damaged += why != "timeout"
                go_back = acked
            elif reply.type == MsgType.NAK:
                nak = Nak.unpack(reply.payload)
                if nak.code != NakCode.OUT_OF_ORDER:
                    raise self._refusal(f"CHUNK of rows {flight[reply.seq]}..", nak)
                go_back = max(acked, nak.detail)  # the device names the row it expects
            else:
                (received,) = struct.unpack("<I", reply.payload)
                for seq in [s for s in flight if s == reply.seq or seq_newer(reply.seq, s)]:
                    del flight[seq]  # acknowledged cumulatively
                if received > acked:
                    acked, stalls = received, 0
            if go_back is not None:
                progress = go_back > acked
                acked = go_back
                stalls = 0 if progress else stalls + 1
                if stalls > self.retries:
                    raise LinkTimeout(f"no progress uploading CHUNKs after row {acked} ({stalls} go-backs, "
                                      f"{damaged} damaged frame report(s) or reply(ies)): check the cable, "
                                      "baud rate and noise")
                if why and why != "timeout":
                    self._drain(self.backoff_s)
                resent = [s for s, o in flight.items() if o >= acked]
                self.retransmissions += max(1, len(resent))
                flight.clear()  # replies to what was in flight are ignored from now on
                following = acked // per_chunk
        self._backlog = []  # replies to CHUNKs of a go-back: nothing left to learn from them

    def _await_any(self, flight: dict[int, int]) -> tuple[Frame | None, str]:
        """The next reply to any seq in ``flight`` (``None`` and why after a timeout or damage)."""
        deadline = time.monotonic() + self.timeout_s
        while True:
            why = ""
            while self._backlog:  # replies decoded together are taken one by one, none lost
                item = self._backlog.pop(0)
                if isinstance(item, FrameError):
                    self.damaged_replies += 1
                    why = "damaged reply"
                elif item.type & 0x80 and item.seq in flight and item.token == self.token:
                    return item, ""
                elif item.type == MsgType.NAK and item.seq == SEQ_UNKNOWN:
                    self.bad_frame_naks += 1
                    why = "BAD_FRAME"
            if why:
                return None, why
            if time.monotonic() >= deadline:
                return None, "timeout"
            try:
                data = self.port.read(self.port.in_waiting or 1)
            except OSError as error:
                raise LinkLost(f"link lost: {error}") from None
            self._backlog += self._decoder.feed(data)

    def read_resource(self, resource: int) -> bytes:
        """Whole READ resource (0: executed log, 1: emulator simulation report).

        Examples
        --------
        >>> import qcontrol as qc
        >>> from qcontrol.export import build_table
        >>> from qcontrol.export.wire import ROW_STRUCT
        >>> from qcontrol.hardware import Adapter, Emulator, LoopbackPort
        >>> from qcontrol.hardware.protocol import RESOURCE_LOG
        >>> with Adapter(LoopbackPort(Emulator())) as host:
        ...     _ = host.run(build_table(qc.Timeline(times=[0.0, 0.01], deltas=[2, -1])))
        ...     log = host.read_resource(RESOURCE_LOG)
        >>> len(log) // ROW_STRUCT.size, ROW_STRUCT.unpack_from(log, 0)   # tick, actuator, unit, state, level
        (3, (0, 0, 1, 1, 1))
        """
        limit = min((self._identity or self.identify()).max_payload, MAX_PAYLOAD)
        changes = []
        for _ in range(3):
            out = bytearray()
            total = checksum = None
            while total is None or len(out) < total:
                reply = self.request(MsgType.READ, struct.pack("<BIH", resource, len(out), limit))
                _, offset, size, crc = struct.unpack("<BIII", reply.payload[:13])
                piece = reply.payload[13:]
                if total is not None and (size, crc) != (total, checksum):
                    changes.append(f"{total} -> {size} bytes at offset {len(out)}")
                    break  # the resource changed between pieces: read it again from the start
                total, checksum = size, crc
                if offset != len(out) or (not piece and len(out) < total):
                    raise HardwareError(f"READ of resource {resource} returned offset {offset}, "
                                        f"expected {len(out)}")
                out += piece
            else:
                if crc32(bytes(out)) == checksum:
                    return bytes(out)
                changes.append("the assembled bytes do not match the device's CRC-32")
        raise ResourceChanged(f"resource {resource} changed during read (3 attempts: {'; '.join(changes)}); "
                              "nothing is concluded from it")

    def write_resource(self, resource: int, data: bytes) -> None:
        """Write a whole resource with WRITE messages (the emulator's plant is resource 2).

        Examples
        --------
        >>> import json, qcontrol as qc
        >>> from qcontrol.hardware import Adapter, Emulator, LoopbackPort
        >>> from qcontrol.hardware.protocol import RESOURCE_PLANT
        >>> emulator = Emulator()
        >>> plant = qc.Plant.thesis(order=3)
        >>> with Adapter(LoopbackPort(emulator)) as host:
        ...     host.write_resource(RESOURCE_PLANT, json.dumps(plant.to_dict()).encode())
        >>> emulator.session_plant == plant
        True
        """
        limit = min((self._identity or self.identify()).max_payload, MAX_PAYLOAD) - 9
        offset = 0
        while True:
            piece = data[offset : offset + limit]
            self.request(MsgType.WRITE, struct.pack("<BII", resource, offset, len(data)) + piece,
                         what=f"WRITE of resource {resource}")
            offset += len(piece)
            if offset >= len(data):
                return

    def send_plant(self, plant: Plant) -> bool:
        """Send the plant the emulator simulates the next run on; ``False`` if the device has
        no use for one (real firmware answers ``BAD_RESOURCE`` or ``UNKNOWN_TYPE``).

        Examples
        --------
        >>> import qcontrol as qc
        >>> from qcontrol.hardware import Adapter, Emulator, LoopbackPort
        >>> emulator = Emulator()
        >>> with Adapter(LoopbackPort(emulator)) as host:
        ...     host.send_plant(qc.Plant.thesis(order=3))
        True
        >>> emulator.session_plant.order
        3
        """
        try:
            self.write_resource(RESOURCE_PLANT, json.dumps(plant.to_dict(), allow_nan=False).encode("utf-8"))
        except DeviceRefused as error:
            if error.nak.code in (NakCode.BAD_RESOURCE, NakCode.UNKNOWN_TYPE):
                return False
            raise
        return True

    def executed_rows(self) -> list[ExecutedRow]:
        """Transitions the device executed in its current / last run (device ticks).

        Examples
        --------
        >>> import qcontrol as qc
        >>> from qcontrol.export import build_table
        >>> from qcontrol.hardware import Adapter, Emulator, LoopbackPort
        >>> with Adapter(LoopbackPort(Emulator())) as host:
        ...     _ = host.run(build_table(qc.Timeline(times=[0.0, 0.02], deltas=[1, 1])))
        ...     rows = host.executed_rows()
        >>> [(r.tick, r.unit, r.state, r.level) for r in rows]
        [(0, 1, 1, 1), (2000, 2, 1, 2)]
        """
        blob = self.read_resource(RESOURCE_LOG)
        rows = []
        for i in range(0, len(blob), ROW_STRUCT.size):
            tick, actuator, unit, state, level = ROW_STRUCT.unpack_from(blob, i)
            rows.append(ExecutedRow(tick, actuator, unit, state & 1, level, bool(state & 0x80)))
        return rows

    def simulation_report(self, wait_s: float = 30.0) -> dict[str, Any] | None:
        """The emulator's simulated response to the last run (``None`` if the device has none).

        The emulator simulates beside the protocol (never while a request waits); while
        a run's simulation is pending this polls, at most ``wait_s`` seconds (then ``None``).

        Examples
        --------
        >>> import qcontrol as qc
        >>> from qcontrol.export import build_table
        >>> from qcontrol.hardware import Adapter, Emulator, LoopbackPort
        >>> with Adapter(LoopbackPort(Emulator())) as host:
        ...     before = host.simulation_report()
        ...     _ = host.run(build_table(qc.Timeline(times=[0.0], deltas=[2], plant=qc.Plant.thesis())))
        ...     after = host.simulation_report()
        >>> before, after["final_level"], round(after["final_angle_deg"], 4), after["plant_source"]
        (None, 2, 1.2814, 'host')
        """
        deadline = time.monotonic() + wait_s
        while True:
            try:
                blob = self.read_resource(RESOURCE_SIMULATION)
            except DeviceRefused as error:
                if error.nak.code == NakCode.BAD_RESOURCE:
                    return None
                raise
            report = json.loads(blob.decode("utf-8")) if blob else None
            if not (report and report.get("pending")):
                return report
            if time.monotonic() > deadline:  # the emulator is still simulating: no report, no wait
                return None
            time.sleep(self.poll_period_s)
