"""The binary form of a switching table: what the protocol's BEGIN / CHUNK carry, what the
device's CRC covers, what the FPGA FIFO holds, and the CRC every exported file records.

One idea, one module: the table value object (:class:`qcontrol.export.SwitchingTable`)
only delegates to it, and :mod:`qcontrol.hardware` (device, adapter, NI backend) imports
it from here.  It stays in ``export`` because the exported files carry its CRC, and
hardware is downstream of export, never the reverse.

Little-endian records:

* header (:data:`HEADER_STRUCT`, 24 bytes): tick_ns u32, n_rows u32, initial / min / max
  level i8, units per actuator u8, initial ON masks u32 (actuator 0, actuator 1; bit k-1 =
  unit k), minimum interval in ticks u32;
* row (:data:`ROW_STRUCT`, 8 bytes): tick u32, actuator u8, unit u8, state u8, level i8.
"""

from __future__ import annotations

import struct
import zlib
from typing import Any

__all__ = ["HEADER_STRUCT", "ROW_STRUCT", "pack_header", "pack_rows", "table_crc"]

#: binary row (protocol uploads, FPGA FIFO, checksum): tick u32, actuator u8, unit u8, state u8, level i8
ROW_STRUCT = struct.Struct("<IBBBb")
#: binary table header: tick_ns u32, n_rows u32, initial/min/max level i8, units u8,
#: initial ON masks u32 (actuator 0, actuator 1; bit k-1 = unit k), min interval ticks u32
HEADER_STRUCT = struct.Struct("<IIbbbBIII")


def pack_header(table: Any) -> bytes:
    """Packed :data:`HEADER_STRUCT` of a table (refused when a level does not fit int8).

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.export import build_table
    >>> from qcontrol.export.wire import HEADER_STRUCT, pack_header
    >>> header = pack_header(build_table(qc.Timeline(times=[0.0, 0.01], deltas=[2, 1])))
    >>> HEADER_STRUCT.unpack(header)  # tick_ns, n_rows, initial/min/max level, units, masks, min ticks
    (10000, 3, 0, 0, 16, 16, 0, 0, 90)
    """
    for name in ("initial_level", "min_level", "max_level"):
        if not -128 <= getattr(table, name) <= 127:
            raise ValueError(f"{name}={getattr(table, name)} does not fit the binary form (int8)")
    if table.units_per_actuator > 32:
        raise ValueError(f"units_per_actuator={table.units_per_actuator} exceeds the binary form's 32")
    return HEADER_STRUCT.pack(table.tick_ns, table.n_rows, table.initial_level, table.min_level,
                              table.max_level, table.units_per_actuator, table.initial_mask(0),
                              table.initial_mask(1), table.min_interval_ticks)


def pack_rows(table: Any, start: int = 0, stop: int | None = None) -> bytes:
    """Rows ``start:stop`` of a table packed as :data:`ROW_STRUCT` records (8 bytes each).

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.export import build_table
    >>> from qcontrol.export.wire import pack_rows
    >>> pack_rows(build_table(qc.Timeline(times=[0.01], deltas=[-1], min_level=-16))).hex()
    'e8030000010101ff'
    """
    stop = table.n_rows if stop is None else stop
    out = bytearray()
    for t, a, u, s, lv in zip(table.tick[start:stop].tolist(), table.actuator[start:stop].tolist(),
                              table.unit[start:stop].tolist(), table.state[start:stop].tolist(),
                              table.level[start:stop].tolist(), strict=True):
        out += ROW_STRUCT.pack(t, a, u, s, lv)
    return bytes(out)


def table_crc(table: Any) -> int:
    """CRC-32 (ISO-HDLC, as ``zlib.crc32``) of ``pack_header(table) + pack_rows(table)``.

    Examples
    --------
    >>> import zlib, qcontrol as qc
    >>> from qcontrol.export import build_table
    >>> from qcontrol.export.wire import pack_header, pack_rows, table_crc
    >>> t = build_table(qc.Timeline(times=[0.0], deltas=[2]))
    >>> table_crc(t) == zlib.crc32(pack_header(t) + pack_rows(t))
    True
    """
    return zlib.crc32(pack_rows(table), zlib.crc32(pack_header(table))) & 0xFFFFFFFF
