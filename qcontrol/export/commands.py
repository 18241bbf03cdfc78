"""``qcontrol export``: a Timeline JSON -> switching table file (CSV, JSON or C header).

Thin CLI layer: argument parsing and printing only; the work is :func:`build_table`,
:func:`quantization_report` and :func:`write_table`.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from qcontrol.export.allocation import POLICIES
from qcontrol.export.formats import FORMATS, dumps, write_table
from qcontrol.export.quantize import DEFAULT_TICK_S, format_tick, parse_tick, quantization_report
from qcontrol.export.table import DEFAULT_MIN_INTERVAL_S, SwitchingTable, build_table
from qcontrol.plant import Plant
from qcontrol.timeline import Timeline

__all__ = ["add_export_commands", "add_table_options"]


def load_timeline(path: str) -> Timeline:
    """Read a ``qcontrol.timeline/1`` file, naming the file in errors."""
    try:
        return Timeline.from_json(Path(path).read_text(encoding="utf-8"))
    except ValueError as error:
        raise ValueError(f"{path}: {error}") from None


def _plant(args: argparse.Namespace, timeline: Timeline) -> tuple[Plant, str]:
    if getattr(args, "plant", None):
        from qcontrol.cli import _load_plant  # the CLI's plant-file reader (YAML/JSON)

        return _load_plant(args.plant), args.plant
    if timeline.plant is not None:
        return timeline.plant, "carried by the timeline"
    return Plant.thesis(), "thesis 2nd-order default (the timeline carries none)"


def table_from_args(args: argparse.Namespace, timeline: Timeline, plant: Plant) -> SwitchingTable:
    """Build the table the ``--tick/--policy/--min-interval`` options describe."""
    interval = parse_tick(args.min_interval) if args.min_interval not in ("0", "none", "off") else 0.0
    return build_table(timeline, tick_s=args.tick, policy=args.policy, min_interval_s=interval, plant=plant)


def _cmd_export(args: argparse.Namespace) -> int:
    timeline = load_timeline(args.timeline)
    plant, origin = _plant(args, timeline)
    table = table_from_args(args, timeline, plant)
    fmt = args.format
    if fmt is None:
        suffix = Path(args.output).suffix.lower() if args.output else ""
        fmt = {".json": "json", ".h": "c", ".hpp": "c"}.get(suffix, "csv")
    log = sys.stderr if args.output is None else sys.stdout
    if args.output is None:
        sys.stdout.write(dumps(table, fmt))
    else:
        write_table(table, args.output, fmt)
    print(f"table: {table.n_rows} rows, tick {format_tick(table.tick_s)}, policy {table.policy}, "
          f"levels {table.initial_level} -> {table.final_level}, min unit interval checked "
          f"{table.min_interval_s * 1e3:g} ms", file=log)
    if timeline.n_events:
        report = quantization_report(timeline, table.tick_s, plant=plant, band=args.band)
        print(f"quantization: {report.to_text()} [{origin}]", file=log)
    usage = table.usage()
    print(f"unit wear: max {usage.max_switches} switches on one unit, {usage.total_switches} in all, "
          f"max ON time {usage.max_on_time_s * 1e3:.3f} ms", file=log)
    if args.usage:
        print(usage.to_text(), file=log)
    if args.output is not None:
        print(f"wrote {args.output}", file=log)
    return 0


def add_table_options(p: argparse.ArgumentParser) -> None:
    """The options shared by ``export`` and ``send``: tick, policy, interval, plant.

    Examples
    --------
    >>> import argparse
    >>> from qcontrol.export.commands import add_table_options
    >>> p = argparse.ArgumentParser(); add_table_options(p)
    >>> args = p.parse_args(["--tick", "2.5us", "--policy", "fifo"])
    >>> args.tick, args.policy, args.min_interval
    ('2.5us', 'fifo', '0.9ms')
    """
    p.add_argument("--tick", default=format_tick(DEFAULT_TICK_S),
                   help="controller tick, e.g. 10us (default), 2.5us, 1ms, 400kHz")
    p.add_argument("--policy", choices=tuple(POLICIES), default="fixed",
                   help="unit allocation: fixed (thesis order), fifo or least_used (wear levelling)")
    p.add_argument("--min-interval", default=f"{DEFAULT_MIN_INTERVAL_S * 1e3:g}ms",
                   help="minimum interval between two toggles of one unit (default 0.9ms; 0 disables)")
    p.add_argument("--plant", help="plant YAML/JSON (default: the timeline's, else the thesis's)")


def add_export_commands(sub: argparse._SubParsersAction) -> None:
    """Register ``qcontrol export`` on the CLI's subparsers.

    Examples
    --------
    >>> import argparse
    >>> from qcontrol.export.commands import add_export_commands
    >>> parser = argparse.ArgumentParser(); add_export_commands(parser.add_subparsers())
    >>> parser.parse_args(["export", "tl.json", "--format", "c", "-o", "tl.h"]).format
    'c'
    """
    p = sub.add_parser("export", help="write the switching table of a timeline (CSV, JSON or C header)")
    p.add_argument("timeline", help="timeline file (qcontrol.timeline/1 JSON)")
    p.add_argument("--format", choices=FORMATS, help="csv, json or c (default: from -o's suffix, else csv)")
    p.add_argument("-o", "--output", help="output file (default: stdout)")
    add_table_options(p)
    p.add_argument("--band", type=float, default=0.02, help="settling band of the quantization report")
    p.add_argument("--usage", action="store_true", help="print per-unit switch counts and ON time")
    p.set_defaults(run=_cmd_export)
