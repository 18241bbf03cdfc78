"""Optional NI-FPGA backend: the switching table through a host-to-target DMA FIFO.

The thesis ran its commands on a cRIO FPGA at 100 kHz and moved data with DMA FIFOs
(§4.1.2).  :class:`NiFpgaTarget` offers the same interface as the serial
:class:`~qcontrol.hardware.Adapter` (``identify``, ``upload``, ``arm``, ``start``,
``trigger``, ``stop``, ``status``, ``executed_rows``, ``wait``, ``run``) on top of an
``nifpga.Session`` (extra ``nifpga``: ``pip install qcontrol[nifpga]``).

.. warning::
   **Tested against a fake session only.**  No NI hardware or bitfile was available; the
   register and FIFO names below are the contract a LabVIEW FPGA VI must implement
   (docs/protocol.md, "NI-FPGA backend"), checked in the tests with a fake
   ``Session`` whose FPGA side is the same :class:`~qcontrol.hardware.device.Device`
   rules.  Validate on your target before relying on it.

Contract (names configurable through :class:`FpgaNames`):

* FIFO ``TableFIFO`` (host to target, U64): one word per row,
  ``tick << 32 | actuator << 24 | unit << 16 | state << 8 | (level & 0xFF)``;
* FIFO ``LogFIFO`` (target to host, U64): the executed transitions of the last run in the
  same packing (bit 7 of ``state`` set for the all-OFF rows of a stop or link loss);
* controls ``NRows`` (U32), ``TickNs`` (U32), ``InitialLevel``/``MinLevel``/``MaxLevel``
  (I8), ``InitialMask0``/``InitialMask1`` (U32), ``MinIntervalTicks`` (U32),
  ``ExpectedCRC`` (U32, the table's CRC-32), ``Command`` (U8: 1 verify, 2 arm, 3 start
  now, 4 start on trigger, 5 stop, 6 software trigger — the FPGA clears it to 0 when done);
* indicators ``DeviceID``, ``DeviceTickNs``, ``Capacity``, ``DeviceUnits``,
  ``DeviceMinIntervalTicks`` (U32: identity and limits), ``State`` (U8, the protocol's
  :class:`~qcontrol.hardware.protocol.DeviceState`), ``RowsReceived``, ``RowsExecuted``
  (U32), ``Level`` (I8), ``Mask0``/``Mask1`` (U32), ``Error`` (U8, a
  :class:`~qcontrol.hardware.protocol.NakCode` or 0).

:class:`NiFpgaTarget` derives from :class:`~qcontrol.hardware.target.TableTarget`, so
``run`` / ``wait`` behave as on the serial adapter (STOP after an error, fail fast on an
aborted run).  The run clock, frame counters and session are not part of this contract
(``status().clock_ticks`` etc. read 0).
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass
from typing import Any

from qcontrol.export.table import SwitchingTable
from qcontrol.export.wire import HEADER_STRUCT, ROW_STRUCT
from qcontrol.hardware.device import ExecutedRow
from qcontrol.hardware.errors import DeviceRefused, LinkTimeout
from qcontrol.hardware.protocol import DeviceState, Identity, Nak, Status, nak_code_name
from qcontrol.hardware.safety import check_start_units, check_table_for_device
from qcontrol.hardware.target import TableTarget, UploadResult
from qcontrol.plant import Plant

__all__ = ["FpgaNames", "NiFpgaTarget", "pack_rows_u64", "unpack_row_u64"]

#: values of the ``Command`` control (the FPGA clears it to 0 when the command is done)
COMMAND_VERIFY, COMMAND_ARM, COMMAND_START, COMMAND_START_TRIGGER = 1, 2, 3, 4
COMMAND_STOP, COMMAND_TRIGGER = 5, 6


@dataclass(frozen=True)
class FpgaNames:
    """Names of the FIFO, controls and indicators of the FPGA VI (see the module docstring).

    Examples
    --------
    >>> from qcontrol.hardware.nifpga import FpgaNames
    >>> names = FpgaNames(fifo="RowsDMA")        # a VI with its own FIFO name
    >>> names.fifo, names.command, names.state
    ('RowsDMA', 'Command', 'State')
    """

    fifo: str = "TableFIFO"
    log_fifo: str = "LogFIFO"
    n_rows: str = "NRows"
    tick_ns: str = "TickNs"
    initial_level: str = "InitialLevel"
    min_level: str = "MinLevel"
    max_level: str = "MaxLevel"
    initial_mask0: str = "InitialMask0"
    initial_mask1: str = "InitialMask1"
    min_interval_ticks: str = "MinIntervalTicks"
    expected_crc: str = "ExpectedCRC"
    command: str = "Command"
    device_id: str = "DeviceID"
    device_tick_ns: str = "DeviceTickNs"
    capacity: str = "Capacity"
    device_units: str = "DeviceUnits"
    device_min_interval_ticks: str = "DeviceMinIntervalTicks"
    state: str = "State"
    rows_received: str = "RowsReceived"
    rows_executed: str = "RowsExecuted"
    level: str = "Level"
    mask0: str = "Mask0"
    mask1: str = "Mask1"
    error: str = "Error"


def pack_rows_u64(table: SwitchingTable) -> list[int]:
    """FIFO words of the table: ``tick << 32 | actuator << 24 | unit << 16 | state << 8 | level``.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.export import build_table
    >>> from qcontrol.hardware.nifpga import pack_rows_u64
    >>> [hex(w) for w in pack_rows_u64(build_table(qc.Timeline(times=[0.01], deltas=[1])))]
    ['0x3e800010101']
    """
    return [tick << 32 | actuator << 24 | unit << 16 | state << 8 | (level & 0xFF)
            for tick, _, actuator, unit, state, level in table.rows()]


def unpack_row_u64(word: int) -> ExecutedRow:
    """An executed row from a ``LogFIFO`` word (inverse of :func:`pack_rows_u64`'s packing).

    Examples
    --------
    >>> from qcontrol.hardware.nifpga import unpack_row_u64
    >>> unpack_row_u64(0x3e8_0001_80fe)
    ExecutedRow(tick=1000, actuator=0, unit=1, state=0, level=-2, safety=True)
    """
    tick, actuator, unit, state, level = ROW_STRUCT.unpack(
        ROW_STRUCT.pack(word >> 32, word >> 24 & 0xFF, word >> 16 & 0xFF, word >> 8 & 0xFF,
                        (word & 0xFF) - 256 * (word & 0x80 > 0)))
    return ExecutedRow(tick, actuator, unit, state & 1, level, bool(state & 0x80))


def _import_nifpga() -> Any:
    try:
        import nifpga
    except ImportError as error:
        raise ImportError("the NI-FPGA backend needs the 'nifpga' package: pip install 'qcontrol[nifpga]'") \
            from error
    return nifpga


class NiFpgaTarget(TableTarget):
    """Run switching tables on an NI FPGA target through a DMA FIFO (untested on hardware).

    Parameters
    ----------
    session : nifpga.Session-like
        Object with ``registers[name].read()/.write(value)``,
        ``fifos[name].write(data, timeout_ms)`` and ``fifos[name].read(n, timeout_ms)``
        (an ``nifpga.Session``, or a fake).
    names : FpgaNames
        Register and FIFO names of the VI.
    timeout : float
        Seconds to wait for the FPGA to acknowledge a command.

    ``NiFpgaTarget.open(bitfile, resource)`` opens a real session (extra ``nifpga``);
    tests/test_hardware_nifpga.py drives it with a fake one.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.export import build_table
    >>> from qcontrol.hardware.nifpga import FpgaNames, NiFpgaTarget
    >>> class Register:
    ...     def __init__(self, fpga, name): self.fpga, self.name = fpga, name
    ...     def read(self): return self.fpga.values.get(self.name, 0)
    ...     def write(self, value):          # this fake FPGA acknowledges a command at once
    ...         self.fpga.values[self.name] = 0 if self.name == "Command" else value
    ...         self.fpga.log.append((self.name, value))
    >>> class Fifo:
    ...     def write(self, data, timeout_ms): self.words = list(data)
    >>> class Session:                       # nifpga.Session look-alike
    ...     def __init__(self):
    ...         self.values = {"DeviceID": 3, "DeviceTickNs": 10_000, "Capacity": 4096,
    ...                        "DeviceUnits": 16, "DeviceMinIntervalTicks": 90}
    ...         self.log, self.fifos = [], {"TableFIFO": Fifo()}
    ...         self.registers = {n: Register(self, n) for n in vars(FpgaNames()).values()}
    ...     def close(self): self.log.append("closed")
    >>> session = Session()
    >>> target = NiFpgaTarget(session)
    >>> target.identify().min_interval_ticks
    90
    >>> result = target.upload(build_table(qc.Timeline(times=[0.0, 0.01], deltas=[1, 1])))
    >>> result.rows, [hex(w) for w in session.fifos["TableFIFO"].words]
    (2, ['0x10101', '0x3e800020102'])
    >>> target.arm(); target.start(on_trigger=True); target.trigger(); target.stop()
    >>> [v for name, v in session.log if name == "Command"]  # STOP VERIFY ARM START-on-trigger TRIGGER STOP
    [5, 1, 2, 4, 6, 5]
    >>> target.status().state.name, target.executed_rows()   # this fake executes nothing
    ('IDLE', [])
    >>> target.close(); session.log[-1]
    'closed'
    """

    def __init__(self, session: Any, *, names: FpgaNames | None = None, timeout_s: float = 1.0,
                 timeout: float | None = None) -> None:
        if timeout is not None:  # the old name, kept for one release
            warnings.warn("NiFpgaTarget(timeout=...) is deprecated; use timeout_s=... (seconds)",
                          DeprecationWarning, stacklevel=2)
            timeout_s = timeout
        self.session = session
        self.names = names or FpgaNames()
        self.timeout_s = timeout_s

    @classmethod
    def open(cls, bitfile: str, resource: str, **options: Any) -> NiFpgaTarget:
        """Open an ``nifpga.Session`` on ``bitfile`` / ``resource`` (needs the extra)."""
        nifpga = _import_nifpga()
        return cls(nifpga.Session(bitfile=bitfile, resource=resource), **options)

    def _read(self, name: str) -> int:
        return int(self.session.registers[name].read())

    def _write(self, name: str, value: int) -> None:
        self.session.registers[name].write(value)

    def identify(self) -> Identity:
        """Device id, tick, capacity, units and minimum interval from the VI's indicators."""
        n = self.names
        return Identity(self._read(n.device_id), 2, self._read(n.device_units), self._read(n.device_tick_ns),
                        self._read(n.capacity), self._read(n.device_min_interval_ticks), "NI FPGA target")

    def status(self) -> Status:
        """State, rows received / executed, level and unit masks from the indicators."""
        n = self.names
        return Status(DeviceState(self._read(n.state)), self._read(n.n_rows), self._read(n.rows_received), 0,
                      self._read(n.level), (self._read(n.mask0), self._read(n.mask1)),
                      self._read(n.rows_executed), 0, 0, self._read(n.error))

    def _command(self, code: int, what: str) -> None:
        n = self.names
        self._write(n.command, code)
        deadline = time.monotonic() + self.timeout_s
        while self._read(n.command) != 0:
            if time.monotonic() > deadline:
                raise LinkTimeout(f"the FPGA did not acknowledge {what} within {self.timeout_s:g} s")
            time.sleep(0.001)
        error = self._read(n.error)
        if error:
            # nak_code_name: "UNKNOWN(n)" for a code this host does not know, never a ValueError
            raise DeviceRefused(what, Nak(code, error, 0, f"FPGA error {nak_code_name(error)}"))

    def start_units(self) -> tuple[int, int]:
        """``(0, 0)``: :meth:`upload` sends STOP first, so every table starts from all units OFF.

        Examples
        --------
        >>> from qcontrol.hardware.nifpga import NiFpgaTarget
        >>> NiFpgaTarget(session=None).start_units()
        (0, 0)
        """
        return (0, 0)

    def upload(self, table: SwitchingTable, *, plant: Plant | None = None,
               start_units: tuple[int, int] | None = None) -> UploadResult:
        """Check the table, write the header controls and the FIFO, verify (CRC-32 on the FPGA).

        STOP goes first (all units OFF), so the table must start at level 0 with every unit
        OFF (else ``ValueError``, nothing written); ``start_units`` is therefore not used.
        """
        check_table_for_device(table, self.identify(), plant)
        check_start_units(table, self.start_units())  # always all OFF here (STOP below)
        started = time.perf_counter()
        n = self.names
        self._command(COMMAND_STOP, "STOP before upload")
        header = {n.n_rows: table.n_rows, n.tick_ns: table.tick_ns, n.initial_level: table.initial_level,
                  n.min_level: table.min_level, n.max_level: table.max_level,
                  n.initial_mask0: table.initial_mask(0), n.initial_mask1: table.initial_mask(1),
                  n.min_interval_ticks: table.min_interval_ticks, n.expected_crc: table.checksum()}
        for name, value in header.items():
            self._write(name, value)
        self.session.fifos[n.fifo].write(pack_rows_u64(table), timeout_ms=int(self.timeout_s * 1000))
        self._command(COMMAND_VERIFY, "VERIFY")
        return UploadResult(table.n_rows, 1, HEADER_STRUCT.size + 8 * table.n_rows, 0,
                            time.perf_counter() - started, table.checksum())

    def arm(self) -> None:
        """Arm the verified table."""
        self._command(COMMAND_ARM, "ARM")

    def start(self, *, on_trigger: bool = False) -> None:
        """Start now or on the trigger input."""
        self._command(COMMAND_START_TRIGGER if on_trigger else COMMAND_START, "START")

    def trigger(self) -> None:
        """Software trigger of a table started on trigger."""
        self._command(COMMAND_TRIGGER, "TRIGGER")

    def stop(self) -> None:
        """All units OFF."""
        self._command(COMMAND_STOP, "STOP")

    def executed_rows(self) -> list[ExecutedRow]:
        """The executed transitions of the last run, from ``LogFIFO`` (``RowsExecuted`` words)."""
        count = self._read(self.names.rows_executed)
        if not count:
            return []
        result = self.session.fifos[self.names.log_fifo].read(count, timeout_ms=int(self.timeout_s * 1000))
        words = getattr(result, "data", result)
        return [unpack_row_u64(int(w)) for w in words]

    def close(self) -> None:
        """Close the session."""
        self.session.close()
