"""Switching tables for the real-time controller: unit allocation, tick quantization,
CSV / JSON / C-header formats.

Index
-----
:func:`build_table`
    Timeline -> :class:`SwitchingTable` (snap, allocate, check)
:class:`SwitchingTable`
    rows ``tick,time_s,actuator,unit,state,level`` + metadata
:func:`allocate`
    per-unit transitions under a policy (``fixed``, ``fifo``, ``least_used``)
:class:`UnitUsage`
    per-unit switch counts, ON time, shortest toggle interval
:func:`quantization_report`
    residual vibration / settling of the snapped vs the exact command
:func:`interval_conflict`
    whether *any* allocation meets the minimum switching interval
:func:`from_rest`
    prepend the designed move from rest (level 0) to a timeline's initial level
:func:`parse_tick`
    ``"10us"``, ``"2.5us"``, ``"1ms"``, ``"400kHz"`` -> seconds
:func:`write_table`, :func:`read_table`, :func:`dumps`, :func:`loads`
    the three formats (``csv``, ``json``, ``c``), one table

See ``docs/export.md``.

Examples
--------
>>> import qcontrol as qc
>>> from qcontrol.export import build_table, dumps, loads
>>> tl = qc.Timeline(times=[0.0, 0.0123456], deltas=[3, 1], plant=qc.Plant.thesis())
>>> table = build_table(tl, tick_s="10us")
>>> loads(dumps(table, "csv")).to_timeline().times.tolist()
[0.0, 0.01235]
"""

from qcontrol.lazy import lazy_names

#: the public names and the module each comes from, imported on first use (PEP 562):
#: importing one submodule (as the CLI's argument parsers do) does not load the others
_PUBLIC = {
    **dict.fromkeys(("POLICIES", "Allocation", "AllocationPolicy", "FirstOnFirstOff",
                    "FixedOrder", "LeastUsed", "UnitUsage", "allocate", "get_policy",
                    "unit_usage"), "qcontrol.allocation"),
    **dict.fromkeys(("FORMATS", "c_identifier", "dumps", "from_c_header", "from_csv",
                    "from_json", "loads", "read_table", "to_c_header", "to_csv", "to_json",
                    "write_table"), "qcontrol.export.formats"),
    **dict.fromkeys(("IntervalConflict", "interval_conflict", "policies_meeting_interval"),
                    "qcontrol.export.intervals"),
    **dict.fromkeys(("DEFAULT_TICK_S", "QuantizationReport", "format_tick", "parse_interval",
                    "parse_tick", "quantization_report", "quantize_timeline", "snap_ticks",
                    "tick_times"), "qcontrol.export.quantize"),
    **dict.fromkeys(("COLUMNS", "DEFAULT_MIN_INTERVAL_S", "TABLE_FORMAT", "SwitchingTable",
                    "build_table", "timeline_hash"), "qcontrol.export.table"),
    **dict.fromkeys(("from_rest",), "qcontrol.synth.rest"),
}


__getattr__, __dir__ = lazy_names(__name__, _PUBLIC, globals())

__all__ = [
    "COLUMNS",
    "DEFAULT_MIN_INTERVAL_S",
    "DEFAULT_TICK_S",
    "FORMATS",
    "POLICIES",
    "TABLE_FORMAT",
    "Allocation",
    "AllocationPolicy",
    "FirstOnFirstOff",
    "FixedOrder",
    "IntervalConflict",
    "LeastUsed",
    "QuantizationReport",
    "SwitchingTable",
    "UnitUsage",
    "allocate",
    "build_table",
    "c_identifier",
    "dumps",
    "format_tick",
    "from_c_header",
    "from_csv",
    "from_json",
    "from_rest",
    "get_policy",
    "interval_conflict",
    "loads",
    "parse_interval",
    "parse_tick",
    "policies_meeting_interval",
    "quantization_report",
    "quantize_timeline",
    "read_table",
    "snap_ticks",
    "tick_times",
    "timeline_hash",
    "to_c_header",
    "to_csv",
    "to_json",
    "unit_usage",
    "write_table",
]
