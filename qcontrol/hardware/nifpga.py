"""Optional NI-FPGA backend: the switching table through a host-to-target DMA FIFO.

The thesis ran its commands on a cRIO FPGA at 100 kHz and moved data with DMA FIFOs
(§4.1.2).  :class:`NiFpgaTarget` offers the same interface as the serial
:class:`~qcontrol.hardware.Adapter` (``identify``, ``upload``, ``arm``, ``start``,
``stop``, ``status``) on top of an ``nifpga.Session`` (extra ``nifpga``:
``pip install qcontrol[nifpga]``).

.. warning::
   **Tested against a fake session only.**  No NI hardware or bitfile was available; the
   register and FIFO names below are the contract a LabVIEW FPGA VI must implement
   (docs/protocol.md, "NI-FPGA backend"), checked in the tests with a fake
   ``Session`` whose FPGA side is the same :class:`~qcontrol.hardware.device.Device`
   rules.  Validate on your target before relying on it.

Contract (names configurable through :class:`FpgaNames`):

* FIFO ``TableFIFO`` (host to target, U64): one word per row,
  ``tick << 32 | actuator << 24 | unit << 16 | state << 8 | (level & 0xFF)``;
* controls ``NRows`` (U32), ``TickNs`` (U32), ``InitialLevel``/``MinLevel``/``MaxLevel``
  (I8), ``InitialMask0``/``InitialMask1`` (U32), ``MinIntervalTicks`` (U32),
  ``ExpectedCRC`` (U32, the table's CRC-32), ``Command`` (U8: 1 verify, 2 arm, 3 start
  now, 4 start on trigger, 5 stop — the FPGA clears it to 0 when done);
* indicators ``DeviceID``, ``DeviceTickNs``, ``Capacity`` (U32), ``State`` (U8, the
  protocol's :class:`~qcontrol.hardware.protocol.DeviceState`), ``RowsReceived``
  (U32), ``Level`` (I8), ``Mask0``/``Mask1`` (U32), ``Error`` (U8, a
  :class:`~qcontrol.hardware.protocol.NakCode` or 0).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

from qcontrol.export.table import SwitchingTable
from qcontrol.hardware.adapter import DeviceRefused, LinkTimeout, check_table_for_device
from qcontrol.hardware.protocol import DeviceState, Identity, Nak, NakCode, Status
from qcontrol.plant import Plant

__all__ = ["FpgaNames", "NiFpgaTarget", "pack_rows_u64"]

COMMAND_VERIFY, COMMAND_ARM, COMMAND_START, COMMAND_START_TRIGGER, COMMAND_STOP = 1, 2, 3, 4, 5


@dataclass(frozen=True)
class FpgaNames:
    """Names of the FIFO, controls and indicators of the FPGA VI (see the module docstring)."""

    fifo: str = "TableFIFO"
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
    state: str = "State"
    rows_received: str = "RowsReceived"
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


def _import_nifpga() -> Any:
    try:
        import nifpga
    except ImportError as error:
        raise ImportError("the NI-FPGA backend needs the 'nifpga' package: pip install 'qcontrol[nifpga]'") \
            from error
    return nifpga


class NiFpgaTarget:
    """Run switching tables on an NI FPGA target through a DMA FIFO (untested on hardware).

    Parameters
    ----------
    session : nifpga.Session-like
        Object with ``registers[name].read()/.write(value)`` and
        ``fifos[name].write(data, timeout_ms)`` (an ``nifpga.Session``, or a fake).
    names : FpgaNames
        Register and FIFO names of the VI.
    timeout : float
        Seconds to wait for the FPGA to acknowledge a command.

    ``NiFpgaTarget.open(bitfile, resource)`` opens a real session (extra ``nifpga``);
    tests/test_hardware_nifpga.py drives it with a fake one.
    """

    def __init__(self, session: Any, *, names: FpgaNames | None = None, timeout: float = 1.0) -> None:
        self.session = session
        self.names = names or FpgaNames()
        self.timeout = timeout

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
        """Device id, tick and capacity from the VI's indicators."""
        n = self.names
        return Identity(self._read(n.device_id), 2, 16, self._read(n.device_tick_ns), self._read(n.capacity),
                        0, "NI FPGA target")

    def status(self) -> Status:
        """State, rows received, level and unit masks from the indicators."""
        n = self.names
        return Status(DeviceState(self._read(n.state)), self._read(n.n_rows), self._read(n.rows_received), 0,
                      self._read(n.level), (self._read(n.mask0), self._read(n.mask1)), 0, 0, 0,
                      self._read(n.error))

    def _command(self, code: int, what: str) -> None:
        n = self.names
        self._write(n.command, code)
        deadline = time.monotonic() + self.timeout
        while self._read(n.command) != 0:
            if time.monotonic() > deadline:
                raise LinkTimeout(f"the FPGA did not acknowledge {what} within {self.timeout:g} s")
            time.sleep(0.001)
        error = self._read(n.error)
        if error:
            raise DeviceRefused(what, Nak(code, error, 0, f"FPGA error {NakCode(error).name}"))

    def upload(self, table: SwitchingTable, *, plant: Plant | None = None) -> int:
        """Check the table, write the header controls and the FIFO, verify; returns the CRC."""
        check_table_for_device(table, self.identify(), plant)
        n = self.names
        self._command(COMMAND_STOP, "STOP before upload")
        header = {n.n_rows: table.n_rows, n.tick_ns: table.tick_ns, n.initial_level: table.initial_level,
                  n.min_level: table.min_level, n.max_level: table.max_level,
                  n.initial_mask0: table._mask(0), n.initial_mask1: table._mask(1),
                  n.min_interval_ticks: table.min_interval_ticks, n.expected_crc: table.checksum()}
        for name, value in header.items():
            self._write(name, value)
        self.session.fifos[n.fifo].write(pack_rows_u64(table), timeout_ms=int(self.timeout * 1000))
        self._command(COMMAND_VERIFY, "VERIFY")
        return table.checksum()

    def arm(self) -> None:
        """Arm the verified table."""
        self._command(COMMAND_ARM, "ARM")

    def start(self, *, on_trigger: bool = False) -> None:
        """Start now or on the trigger input."""
        self._command(COMMAND_START_TRIGGER if on_trigger else COMMAND_START, "START")

    def stop(self) -> None:
        """All units OFF."""
        self._command(COMMAND_STOP, "STOP")

    def close(self) -> None:
        """Close the session."""
        self.session.close()
