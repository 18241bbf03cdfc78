"""CSV, JSON and C-header views of one :class:`~qcontrol.export.SwitchingTable`.

All three carry the same metadata (format version, tick period, levels, initial units,
minimum interval, policy, plant, source timeline hash, exposures, timeline metadata and
the table's CRC-32) and the same rows ``tick,time_s,actuator,unit,state,level``:

* **CSV**: metadata as leading ``# key: <JSON value>`` comment lines, then the header
  row and one line per transition;
* **JSON**: ``{"format": "qcontrol.switching_table/1", <metadata>, "columns": [...],
  "rows": [[tick, time_s, actuator, unit, state, level], ...]}``;
* **C header**: the metadata in the leading comment block, ``#define <NAME>_...``
  constants, the include guard ``<NAME>_H``, a ``<name>_row_t`` struct type and a
  ``static const <name>_row_t <name>[]`` array of ``{tick, actuator, unit, state,
  level}`` for firmware (``time_s`` as a trailing comment).  ``name`` defaults to the
  output file's stem (:func:`c_identifier`), so two headers can be included together.

``time_s`` is written as the exact decimal ``tick × tick_s`` in its shortest form
(:func:`~qcontrol.export.quantize.tick_times`): ``0.02089``, never ``0.020890000000000002``;
readers rebuild the table from the integer ticks, so the round trip is exact.

Readers rebuild (and so re-validate) the table; they refuse another major version of the
format, unknown metadata keys (unless the file's minor version is newer than this
reader's), rows inconsistent with ``tick_s``, and a CRC mismatch.
"""

from __future__ import annotations

import csv
import io
import json
import math
import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from qcontrol.export.table import COLUMNS, TABLE_FORMAT, SwitchingTable
from qcontrol.files import write_whole
from qcontrol.plant import Plant
from qcontrol.timeline import Exposure

__all__ = [
    "FORMATS",
    "c_identifier",
    "dumps",
    "from_c_header",
    "from_csv",
    "from_json",
    "loads",
    "read_table",
    "to_c_header",
    "to_csv",
    "to_json",
    "write_table",
]

FORMATS = ("csv", "json", "c")
_SUFFIX = {".csv": "csv", ".json": "json", ".h": "c", ".hpp": "c"}
_FORMAT_RE = re.compile(r"^qcontrol\.switching_table/(\d+)(?:\.(\d+))?$")
_READER_MINOR = 0
_META_KEYS = ("tick_s", "initial_level", "min_level", "max_level", "units_per_actuator",
              "initial_units", "min_interval_s", "policy", "plant", "source_sha256", "exposures",
              "timeline_meta", "n_rows", "crc32")


# ---------------------------------------------------------------------- metadata
def _metadata(table: SwitchingTable) -> dict[str, Any]:
    data: dict[str, Any] = {
        "format": TABLE_FORMAT,
        "tick_s": table.tick_s,
        "initial_level": table.initial_level,
        "min_level": table.min_level,
        "max_level": table.max_level,
        "units_per_actuator": table.units_per_actuator,
        "initial_units": [list(p) for p in table.initial_units],
        "min_interval_s": table.min_interval_s,
        "policy": table.policy,
        "plant": None if table.plant is None else table.plant.to_dict(),
        "source_sha256": table.source_sha256,
        "exposures": [e.to_dict() for e in table.exposures],
        "timeline_meta": json.loads(json.dumps(dict(table.timeline_meta), default=_plain)),
        "n_rows": table.n_rows,
    }
    try:
        data["crc32"] = table.checksum()
    except ValueError:  # a tick that is not a whole number of ns has no binary form
        data["crc32"] = None
    return data


def _plain(value: Any) -> Any:
    if isinstance(value, Mapping):
        return dict(value)
    if isinstance(value, tuple):
        return list(value)
    raise TypeError(f"{value!r} is not JSON data")


def _check_version(fmt: Any, where: str) -> int:
    match = _FORMAT_RE.match(str(fmt)) if fmt is not None else None
    if not match:
        raise ValueError(f"{where}: format {fmt!r} is not a switching table (expected {TABLE_FORMAT!r})")
    if match.group(1) != "1":
        raise ValueError(f"{where}: format {fmt!r}: major version {match.group(1)} is not supported; "
                         f"this reader understands {TABLE_FORMAT}")
    return int(match.group(2) or 0)


def _from_metadata(meta: Mapping[str, Any], rows: list[list[Any]], where: str) -> SwitchingTable:
    minor = _check_version(meta.get("format"), where)
    unknown = sorted(set(meta) - set(_META_KEYS) - {"format"})
    if unknown and minor <= _READER_MINOR:
        raise ValueError(f"{where}: unknown metadata key(s) {', '.join(unknown)}; allowed: "
                         f"format, {', '.join(_META_KEYS)}")
    if "tick_s" not in meta:
        raise ValueError(f"{where}: missing metadata 'tick_s' (the tick period in seconds)")
    tick_s = meta["tick_s"]
    if isinstance(tick_s, bool) or not isinstance(tick_s, (int, float)) or not tick_s > 0:
        raise ValueError(f"{where}: tick_s={tick_s!r} must be a positive number of seconds")
    columns: list[list[Any]] = [[] for _ in COLUMNS]
    for i, row in enumerate(rows):
        if len(row) != len(COLUMNS):
            raise ValueError(f"{where}: row {i} has {len(row)} fields; expected {', '.join(COLUMNS)}")
        for column, value in zip(columns, row, strict=True):
            column.append(value)
    ticks = columns[0]
    for i, (tick, time_s) in enumerate(zip(ticks, columns[1], strict=True)):
        if isinstance(tick, bool) or not isinstance(tick, int):
            raise ValueError(f"{where}: row {i}: tick={tick!r} must be an integer")
        if time_s is not None and (not isinstance(time_s, (int, float)) or
                                   abs(time_s - tick * tick_s) > 1e-9 * max(1.0, abs(time_s)) + 1e-6 * tick_s):
            raise ValueError(f"{where}: row {i}: time_s={time_s!r} disagrees with tick {tick} x "
                             f"tick_s {tick_s!r} = {tick * tick_s!r}")
    if meta.get("n_rows") is not None and meta["n_rows"] != len(rows):
        raise ValueError(f"{where}: metadata says n_rows={meta['n_rows']!r} but the file has {len(rows)} rows")
    plant = meta.get("plant")
    try:
        table = SwitchingTable(
            tick=np.asarray(ticks, dtype=np.int64),
            actuator=columns[2],
            unit=columns[3],
            state=columns[4],
            level=columns[5],
            tick_s=float(tick_s),
            initial_level=meta.get("initial_level", 0),
            min_level=meta.get("min_level", 0),
            max_level=meta.get("max_level", 16),
            units_per_actuator=meta.get("units_per_actuator", 16),
            initial_units=tuple(tuple(p) for p in meta["initial_units"]) if meta.get("initial_units")
            is not None else None,
            min_interval_s=meta.get("min_interval_s", 0.0),
            policy=meta.get("policy", "fixed"),
            plant=None if plant is None else Plant.from_dict(plant, where=f"{where}: plant"),
            source_sha256=meta.get("source_sha256", ""),
            exposures=tuple(Exposure(e["start"], e["end"], e.get("label", ""))
                            for e in meta.get("exposures", [])),
            timeline_meta=meta.get("timeline_meta") or {},
        )
    except (ValueError, TypeError, KeyError) as error:
        raise ValueError(f"{where}: {error}") from None
    crc = meta.get("crc32")
    if crc is not None and crc != table.checksum():
        raise ValueError(f"{where}: CRC-32 mismatch: metadata says {crc:#010x}, rows give "
                         f"{table.checksum():#010x} (the file was edited or corrupted)")
    return table


def _number(text: str, where: str) -> int | float:
    try:
        return int(text)
    except ValueError:
        pass
    try:
        value = float(text)
    except ValueError:
        raise ValueError(f"{where}: {text!r} is not a number") from None
    if not math.isfinite(value):
        raise ValueError(f"{where}: {text!r} is not finite")
    return value


# ---------------------------------------------------------------------- CSV
def to_csv(table: SwitchingTable) -> str:
    """CSV text: ``# key: value`` metadata lines, the header row, one row per transition.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.export import build_table, to_csv
    >>> text = to_csv(build_table(qc.Timeline(times=[0.0, 0.012], deltas=[2, -1])))
    >>> text.splitlines()[0], text.splitlines()[-1]
    ('# format: qcontrol.switching_table/1', '1200,0.012,0,2,0,1')
    """
    out = io.StringIO()
    for key, value in _metadata(table).items():
        shown = value if key == "format" else json.dumps(value, sort_keys=True)
        out.write(f"# {key}: {shown}\n")
    out.write(",".join(COLUMNS) + "\n")
    for tick, time_s, actuator, unit, state, level in table.rows():
        out.write(f"{tick},{time_s!r},{actuator},{unit},{state},{level}\n")
    return out.getvalue()


def from_csv(text: str, *, where: str = "CSV") -> SwitchingTable:
    """Read :func:`to_csv` text back into a (validated) table.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.export import build_table, from_csv, to_csv
    >>> table = build_table(qc.Timeline(times=[0.0, 0.01], deltas=[2, -1]))
    >>> from_csv(to_csv(table)) == table
    True
    """
    meta: dict[str, Any] = {}
    body = []
    for number, line in enumerate(text.splitlines(), 1):
        if line.startswith("#"):
            key, sep, value = line[1:].partition(":")
            key, value = key.strip(), value.strip()
            if not sep or not key:
                raise ValueError(f"{where}: line {number}: metadata must be '# key: value'")
            if key in meta:
                raise ValueError(f"{where}: line {number}: metadata key {key!r} appears twice")
            if key == "format":
                meta[key] = value
                continue
            try:
                meta[key] = json.loads(value)
            except json.JSONDecodeError:
                raise ValueError(f"{where}: line {number}: value of {key!r} is not JSON: {value!r}") from None
        elif line.strip():
            body.append((number, line))
    if not body:
        raise ValueError(f"{where}: missing the header row {','.join(COLUMNS)}")
    header = [h.strip() for h in next(csv.reader([body[0][1]]))]
    if tuple(header) != COLUMNS:
        raise ValueError(f"{where}: line {body[0][0]}: header {','.join(header)!r} must be {','.join(COLUMNS)}")
    rows = []
    for number, line in body[1:]:
        fields = next(csv.reader([line]))
        rows.append([_number(f.strip(), f"{where}: line {number}") for f in fields])
    return _from_metadata(meta, rows, where)


# ---------------------------------------------------------------------- JSON
def to_json(table: SwitchingTable, *, indent: int | None = 1) -> str:
    """JSON text: the metadata, ``columns`` and ``rows`` (one list per transition).

    Examples
    --------
    >>> import json, qcontrol as qc
    >>> from qcontrol.export import build_table, to_json
    >>> data = json.loads(to_json(build_table(qc.Timeline(times=[0.0], deltas=[1]))))
    >>> data["format"], data["rows"]
    ('qcontrol.switching_table/1', [[0, 0.0, 0, 1, 1, 1]])
    """
    data = _metadata(table)
    data["columns"] = list(COLUMNS)
    rows = [list(row) for row in table.rows()]
    if indent is None:
        return json.dumps({**data, "rows": rows}, allow_nan=False)
    pad = " " * indent
    # one metadata key per line, one row per line: diff-friendly and still plain JSON
    members = [f"{pad}{json.dumps(key)}: {json.dumps(value, sort_keys=True, allow_nan=False)}"
               for key, value in data.items()]
    body = ",\n".join(f"{pad}{pad}{json.dumps(row)}" for row in rows)
    members.append(f'{pad}"rows": [\n{body}\n{pad}]' if rows else f'{pad}"rows": []')
    return "{\n" + ",\n".join(members) + "\n}\n"


def from_json(text: str, *, where: str = "JSON") -> SwitchingTable:
    """Read :func:`to_json` text back into a (validated) table.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.export import build_table, from_json, to_json
    >>> table = build_table(qc.Timeline(times=[0.0, 0.01], deltas=[-2, 3], min_level=-16))
    >>> from_json(to_json(table)).to_timeline().deltas.tolist()
    [-2, 3]
    """
    try:
        data = json.loads(text)
    except json.JSONDecodeError as error:
        raise ValueError(f"{where}: not valid JSON: {error}") from None
    if not isinstance(data, dict):
        raise ValueError(f"{where}: a switching table document must be a JSON object")
    data = dict(data)
    columns = data.pop("columns", list(COLUMNS))
    if tuple(columns) != COLUMNS:
        raise ValueError(f"{where}: columns {columns!r} must be {list(COLUMNS)!r}")
    rows = data.pop("rows", None)
    if not isinstance(rows, list) or not all(isinstance(r, list) for r in rows):
        raise ValueError(f"{where}: 'rows' must be a list of [tick, time_s, actuator, unit, state, level]")
    return _from_metadata(data, rows, where)


# ---------------------------------------------------------------------- C header
_C_ROW_RE = re.compile(r"\{\s*(\d+)u\s*,\s*(\d+)u\s*,\s*(\d+)u\s*,\s*(\d+)u\s*,\s*(-?\d+)\s*\}")
_C_META_RE = re.compile(r"^ \* ([a-z_0-9]+): (.*)$")


def _identifier(name: str) -> str:
    if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", name):
        raise ValueError(f"{name=} must be a C identifier")
    return name


def c_identifier(text: str) -> str:
    """A C identifier from a file stem: other characters become ``_``; a leading digit
    (or nothing left) gets the prefix ``qc_``.

    Examples
    --------
    >>> from qcontrol.export import c_identifier
    >>> c_identifier("saccade-0to4"), c_identifier("0-4"), c_identifier("pursuit.v2")
    ('saccade_0to4', 'qc_0_4', 'pursuit_v2')
    """
    ident = re.sub(r"[^A-Za-z0-9_]", "_", text)
    return ident if re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", ident) else f"qc_{ident}"


def to_c_header(table: SwitchingTable, *, name: str = "qc_table") -> str:
    """C header: metadata comment, ``#define`` constants and a const row array.

    ``name`` prefixes every symbol (``<name>[]``, ``<NAME>_N_ROWS``, ``<NAME>_TICK_NS``,
    ``<NAME>_CRC32``, ...) and the include guard ``<NAME>_H``; the struct type is
    ``<name>_row_t``.  Give each table its own name to include several in one firmware
    (``qcontrol export -o saccade.h`` uses the file stem).  The tick period is given in
    nanoseconds (``<NAME>_TICK_NS``; absent if not a whole number of ns).

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.export import build_table, to_c_header
    >>> text = to_c_header(build_table(qc.Timeline(times=[0.0], deltas=[1])))
    >>> "#define QC_TABLE_TICK_NS 10000u" in text, "{0u, 0u, 1u, 1u, 1}," in text
    (True, True)
    """
    ident = _identifier(name)
    upper = ident.upper()
    meta = _metadata(table)
    lines = ["/* qcontrol switching table (generated by `qcontrol export`; do not edit).",
             " * Rows run in order; rows of one tick execute at that tick, in order.",
             " * actuator 0 = positive side, 1 = antagonist; unit 1..N; state 1 = ON, 0 = OFF;",
             " * level = net commanded level after the row.",
             " *"]
    for key, value in meta.items():
        shown = str(value) if key == "format" else json.dumps(value, sort_keys=True)
        lines.append(f" * {key}: " + shown.replace("*/", "*\\/"))  # JSON reads "\\/" as "/"
    lines += [" */", f"#ifndef {upper}_H", f"#define {upper}_H", "", "#include <stdint.h>", ""]
    defines = {
        "FORMAT_MAJOR": "1",
        "N_ROWS": f"{table.n_rows}u",
        "INITIAL_LEVEL": str(table.initial_level),
        "FINAL_LEVEL": str(table.final_level),
        "MIN_LEVEL": str(table.min_level),
        "MAX_LEVEL": str(table.max_level),
        "UNITS_PER_ACTUATOR": f"{table.units_per_actuator}u",
    }
    if meta["crc32"] is not None:
        defines["TICK_NS"] = f"{table.tick_ns}u"
        defines["MIN_INTERVAL_TICKS"] = f"{table.min_interval_ticks}u"
        defines["INITIAL_MASK_0"] = f"0x{table.initial_mask(0):08x}u"
        defines["INITIAL_MASK_1"] = f"0x{table.initial_mask(1):08x}u"
        defines["CRC32"] = f"0x{meta['crc32']:08x}u"
    lines += [f"#define {upper}_{key} {value}" for key, value in defines.items()]
    lines += ["", "typedef struct {", "    uint32_t tick;", "    uint8_t actuator;", "    uint8_t unit;",
              "    uint8_t state;", "    int8_t level;", f"}} {ident}_row_t;", "",
              "/* {tick, actuator, unit, state, level}, time_s */",
              f"static const {ident}_row_t {ident}[{max(table.n_rows, 1)}] = {{"]
    for tick, time_s, actuator, unit, state, level in table.rows():
        lines.append(f"    {{{tick}u, {actuator}u, {unit}u, {state}u, {level}}},  /* {time_s!r} */")
    if not table.n_rows:
        lines.append("    {0u, 0u, 0u, 0u, 0},  /* placeholder: the table is empty (N_ROWS is 0) */")
    lines += ["};", "", f"#endif /* {upper}_H */", ""]
    return "\n".join(lines)


def from_c_header(text: str, *, where: str = "C header") -> SwitchingTable:
    """Read :func:`to_c_header` text back into a (validated) table.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.export import build_table, from_c_header, to_c_header
    >>> table = build_table(qc.Timeline(times=[0.0, 0.01], deltas=[2, -1]), tick_s="2.5us")
    >>> from_c_header(to_c_header(table, name="saccade")) == table
    True
    """
    meta: dict[str, Any] = {}
    in_comment = False
    for line in text.splitlines():
        if line.startswith("/*"):
            in_comment = True
            continue
        if in_comment and line.startswith(" */"):
            break
        match = _C_META_RE.match(line) if in_comment else None
        if match:
            key, value = match.groups()
            try:
                meta[key] = value if key == "format" else json.loads(value)
            except json.JSONDecodeError:
                raise ValueError(f"{where}: metadata {key!r} is not JSON: {value!r}") from None
    if "format" not in meta:
        raise ValueError(f"{where}: no 'format' line in the leading comment; not a qcontrol table header")
    array = re.search(r"\[\d+\]\s*=\s*\{(.*?)\n\};", text, re.S)
    if not array:
        raise ValueError(f"{where}: no row array found")
    n_rows = meta.get("n_rows")
    found = _C_ROW_RE.findall(array.group(1))
    rows = [[int(t), None, int(a), int(u), int(s), int(lv)] for t, a, u, s, lv in found]
    if n_rows == 0:
        rows = []
    return _from_metadata(meta, rows, where)


# ---------------------------------------------------------------------- dispatch
_WRITERS = {"csv": to_csv, "json": to_json, "c": to_c_header}
_READERS = {"csv": from_csv, "json": from_json, "c": from_c_header}


def _check_format(fmt: str) -> str:
    if fmt not in FORMATS:
        raise ValueError(f"format={fmt!r} must be one of {', '.join(FORMATS)}")
    return fmt


def dumps(table: SwitchingTable, fmt: str, *, name: str | None = None) -> str:
    """Text of ``table`` in ``fmt`` (``"csv"``, ``"json"`` or ``"c"``).

    ``name`` is the C header's symbol prefix (default ``qc_table``); only for ``"c"``.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.export import build_table, dumps
    >>> dumps(build_table(qc.Timeline(times=[0.0], deltas=[1])), "csv").splitlines()[-1]
    '0,0.0,0,1,1,1'
    >>> "#ifndef SACCADE_H" in dumps(build_table(qc.Timeline(times=[0.0], deltas=[1])), "c", name="saccade")
    True
    """
    kind = _check_format(fmt)
    if name is not None:
        if kind != "c":
            raise ValueError(f"{name=} applies to the C header format only, not {fmt!r}")
        return to_c_header(table, name=name)
    return _WRITERS[kind](table)


def _sniff(text: str) -> str:
    head = text.lstrip()
    if head.startswith("{"):
        return "json"
    if head.startswith("/*") or head.startswith("#ifndef"):
        return "c"
    return "csv"


def loads(text: str, fmt: str | None = None, *, where: str | None = None) -> SwitchingTable:
    """Parse table text; ``fmt`` is sniffed from the content if not given.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.export import build_table, dumps, loads
    >>> table = build_table(qc.Timeline(times=[0.0, 0.01], deltas=[2, -2]))
    >>> all(loads(dumps(table, f)) == table for f in ("csv", "json", "c"))
    True
    """
    kind = _check_format(fmt) if fmt is not None else _sniff(text)
    default = {"csv": "CSV", "json": "JSON", "c": "C header"}[kind]
    return _READERS[kind](text, where=where or default)


def write_table(table: SwitchingTable, path: str | Path, fmt: str | None = None, *,
                name: str | None = None) -> Path:
    """Write ``table`` to ``path`` (format from ``fmt`` or the suffix .csv/.json/.h), whole
    (:func:`qcontrol.files.write_whole`: an interrupted write leaves no partial file).

    A C header's symbols are named ``name``, by default after the file
    (:func:`c_identifier` of its stem: ``move.h`` -> ``move[]``, ``MOVE_H``, ...).

    Examples
    --------
    >>> import tempfile, pathlib, qcontrol as qc
    >>> from qcontrol.export import build_table, read_table, write_table
    >>> table = build_table(qc.Timeline(times=[0.0], deltas=[1]))
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     path = write_table(table, pathlib.Path(folder) / "move.h")
    ...     read_table(path) == table
    True
    """
    target = Path(path)
    kind = fmt or _SUFFIX.get(target.suffix.lower())
    if kind is None:
        raise ValueError(f"cannot tell the format of {str(target)!r} from its suffix; give one of "
                         f"{', '.join(FORMATS)}")
    if kind == "c":
        text = to_c_header(table, name=c_identifier(target.stem) if name is None else name)
    else:
        text = dumps(table, kind, name=name)
    return write_whole(target, lambda partial: partial.write_text(text, encoding="utf-8"))


def read_table(path: str | Path, fmt: str | None = None) -> SwitchingTable:
    """Read a table file written by :func:`write_table` (format sniffed if not given).

    Examples
    --------
    >>> import tempfile, pathlib, qcontrol as qc
    >>> from qcontrol.export import build_table, read_table, write_table
    >>> table = build_table(qc.Timeline(times=[0.0, 0.002], deltas=[2, 1]))
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     read_table(write_table(table, pathlib.Path(folder) / "move.txt", "json")).n_rows
    3
    """
    source = Path(path)
    text = source.read_text(encoding="utf-8")
    return loads(text, fmt or _SUFFIX.get(source.suffix.lower()), where=str(source))
