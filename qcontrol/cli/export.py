"""``qcontrol export``: a Timeline JSON -> switching table file (CSV, JSON or C header).

Thin CLI layer: argument parsing and printing only; the work is :func:`build_table`,
:func:`quantization_report` and :func:`write_table`.  Which plant: ``--plant FILE``, else
the timeline's own; only the quantization report falls back to the thesis's 2nd-order
model (and says so) when neither exists — level bounds are never taken from a plant the
user did not give.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from qcontrol.cli import COMMANDS
from qcontrol.cli.support import load_timeline, output_path, plant_for_timeline, plant_source
from qcontrol.durations import (
    DEFAULT_MIN_INTERVAL_S,
    DEFAULT_TICK_S,
    MIN_TICK_S,
    format_tick,
    parse_interval,
    parse_tick,
)

if TYPE_CHECKING:
    from qcontrol.export.table import SwitchingTable
    from qcontrol.plant import Plant
    from qcontrol.timeline import Timeline

# The export library (and numpy) is imported inside the commands: ``export --help`` and
# ``send --help`` build their parsers from the two tables below (issue 9, item 15).
#: the allocation policies ``--policy`` offers: ``qcontrol.allocation.POLICIES``'s names
#: (tests/test_startup.py pins the two equal)
POLICY_NAMES = ("fixed", "fifo", "least_used")
#: the table formats ``--format`` offers: ``qcontrol.export.formats.FORMATS`` (pinned equal too)
TABLE_FORMATS = ("csv", "json", "c")

__all__ = ["POLICY_NAMES", "TABLE_FORMATS", "TABLE_OPTION_DEFAULTS", "add_export_commands",
           "add_table_options", "given_table_options", "load_timeline", "table_from_args",
           "table_plant", "timeline_from_args"]

#: defaults of the table options (``None`` in argparse, so a command can tell what was given)
TABLE_OPTION_DEFAULTS = {"tick": format_tick(DEFAULT_TICK_S), "policy": "fixed",
                         "min_interval": f"{DEFAULT_MIN_INTERVAL_S * 1e3:g}ms"}


def table_plant(args: argparse.Namespace, timeline: Timeline,
                source: tuple[Plant | None, str] | None = None) -> tuple[Plant | None, str]:
    """The plant the user gave (``--plant``) or the timeline carries (``None`` if neither),
    and where it came from (named in bounds errors).

    Examples
    --------
    >>> import argparse, qcontrol as qc
    >>> from qcontrol.cli.export import table_plant
    >>> table_plant(argparse.Namespace(plant=None), qc.Timeline.step(0, 2, plant=qc.Plant.thesis()))[1]
    "the timeline's plant"
    """
    plant, _ = source if source is not None else plant_source(timeline, getattr(args, "plant", None))
    if getattr(args, "plant", None):
        return plant, f"the plant of --plant {args.plant}"
    return plant, "the timeline's plant"


def given_table_options(args: argparse.Namespace) -> list[str]:
    """The table options (``--tick``, ``--policy``, ``--min-interval``) given on the command line.

    Examples
    --------
    >>> import argparse
    >>> from qcontrol.cli.export import add_table_options, given_table_options
    >>> p = argparse.ArgumentParser(); add_table_options(p)
    >>> given_table_options(p.parse_args(["--policy", "fifo"]))
    ['--policy']
    """
    given = [f"--{name.replace('_', '-')}" for name in TABLE_OPTION_DEFAULTS if getattr(args, name) is not None]
    return [*given, "--from-rest"] if getattr(args, "from_rest", False) else given


def table_from_args(args: argparse.Namespace, timeline: Timeline, plant: Plant | None,
                    plant_origin: str | None = None) -> SwitchingTable:
    """Build the table the ``--tick/--policy/--min-interval/--from-rest`` options describe.

    With ``--from-rest`` a timeline that does not start at level 0 is preceded by the
    designed move from rest (:func:`~qcontrol.export.from_rest`, on ``plant``); the table's
    ``timeline_meta["from_rest"]`` says so (:func:`~qcontrol.synth.rest.describe_from_rest`).

    Examples
    --------
    >>> import argparse, qcontrol as qc
    >>> from qcontrol.cli.export import add_table_options, table_from_args
    >>> p = argparse.ArgumentParser(); add_table_options(p)
    >>> args = p.parse_args(["--tick", "1ms", "--min-interval", "0ms"])
    >>> table_from_args(args, qc.Timeline(times=[0.0, 5e-4], deltas=[1, -1]), None)
    Traceback (most recent call last):
    ...
    ValueError: tick collision: events 0 (t=0.0 s) and 1 (t=0.0005 s) both snap to tick 0 at
    tick=0.001 s; use a finer tick or separate the switches
    """
    from qcontrol.export.table import build_table

    options = _table_options(args)
    timeline = timeline_from_args(args, timeline, plant)
    return build_table(timeline, tick_s=options["tick"], policy=options["policy"],
                       min_interval_s=options["min_interval"], plant=plant, plant_origin=plant_origin)


def _table_options(args: argparse.Namespace) -> dict[str, Any]:
    """tick (s), policy, min_interval (s) from the options, defaults filled in, names in errors."""
    options = {name: getattr(args, name) if getattr(args, name) is not None else default
               for name, default in TABLE_OPTION_DEFAULTS.items()}
    options["tick"] = parse_tick(options["tick"], name="--tick")
    if options["tick"] < MIN_TICK_S:
        raise ValueError(f"--tick={args.tick!r} is {options['tick']:g} s, below the "
                         f"finest tick of {MIN_TICK_S:g} s")
    options["min_interval"] = parse_interval(options["min_interval"], name="--min-interval")
    return options


def timeline_from_args(args: argparse.Namespace, timeline: Timeline, plant: Plant | None) -> Timeline:
    """The timeline with ``--from-rest`` applied (the designed move from level 0 prepended
    when it starts elsewhere, :func:`~qcontrol.export.from_rest`); else unchanged.

    Examples
    --------
    >>> import argparse, qcontrol as qc
    >>> from qcontrol.cli.export import add_table_options, timeline_from_args
    >>> p = argparse.ArgumentParser(); add_table_options(p)
    >>> step = qc.Timeline.step(4, 8, plant=qc.Plant.thesis())
    >>> timeline_from_args(p.parse_args([]), step, step.plant).initial_level
    4
    >>> timeline_from_args(p.parse_args(["--from-rest"]), step, step.plant).initial_level
    0
    """
    if not getattr(args, "from_rest", False):
        return timeline
    from qcontrol.synth.rest import from_rest  # the synthesis layer, loaded when used

    options = _table_options(args)
    return from_rest(timeline, plant, tick_s=options["tick"], min_interval_s=options["min_interval"])


_SUFFIX_FORMATS = {"": "csv", ".csv": "csv", ".json": "json", ".h": "c", ".hpp": "c"}


def _format_from_suffix(output: str | None) -> str:
    """The table format ``-o FILE`` asks for by its suffix; an unknown suffix is refused
    (it would silently get CSV)."""
    suffix = Path(output).suffix.lower() if output else ""
    if suffix not in _SUFFIX_FORMATS:
        raise ValueError(f"-o {output}: unknown suffix {suffix!r}; use .csv, .json or .h, or give "
                         f"--format {{{','.join(TABLE_FORMATS)}}}")
    return _SUFFIX_FORMATS[suffix]


def _cmd_export(args: argparse.Namespace) -> int:
    from qcontrol.export.formats import c_identifier, dumps, write_table
    from qcontrol.export.quantize import quantization_report
    from qcontrol.export.table import build_table

    if args.format is None:
        _format_from_suffix(args.output)  # refused before any work
    if args.output is not None:
        output_path(args.output, "-o")
    if not 0 < args.band < 1:  # before anything is written
        raise ValueError(f"--band {args.band!r} must be a fraction of the move in (0, 1)")
    timeline = load_timeline(args.timeline)
    source = plant_source(timeline, args.plant)  # the plant file is read once, here
    plant, origin = table_plant(args, timeline, source)
    timeline = timeline_from_args(args, timeline, plant)  # the exact command the report judges
    options = _table_options(args)
    table = build_table(timeline, tick_s=options["tick"], policy=options["policy"],
                        min_interval_s=options["min_interval"], plant=plant, plant_origin=origin)
    fmt = args.format if args.format is not None else _format_from_suffix(args.output)
    if args.name is not None and fmt != "c":
        raise ValueError(f"--name={args.name!r} applies to the C header format only (--format c or -o FILE.h)")
    log = sys.stderr if args.output is None else sys.stdout
    if args.output is None:
        sys.stdout.write(dumps(table, fmt, name=args.name if fmt == "c" else None))
    else:
        name = args.name if args.name is not None else c_identifier(Path(args.output).stem)
        write_table(table, args.output, fmt, name=name if fmt == "c" else None)
    from qcontrol.synth.rest import describe_from_rest

    if describe_from_rest(timeline.meta):
        print(describe_from_rest(timeline.meta), file=log)
    print(f"table: {table.n_rows} rows, tick {format_tick(table.tick_s)}, policy {table.policy}, "
          f"levels {table.initial_level} -> {table.final_level}, min unit interval checked "
          f"{table.min_interval_s * 1e3:g} ms", file=log)
    if timeline.n_events:
        judged, origin = plant_for_timeline(timeline, source=source)
        report = quantization_report(timeline, table.tick_s, plant=judged, band=args.band)
        print(f"quantization: {report.to_text()} [{origin}]", file=log)
    usage = table.usage()
    print(f"unit wear: max {_count(usage.max_switches, 'switch', 'switches')} on one unit, "
          f"{usage.total_switches} in all, "
          f"max ON time {usage.max_on_time_s * 1e3:.3f} ms", file=log)
    if args.usage:
        print(usage.to_text(), file=log)
    if args.output is not None:
        print(f"wrote {args.output}", file=log)
    return 0


def _count(n: int, one: str, many: str) -> str:
    return f"{n} {one if n == 1 else many}"


def add_table_options(p: argparse.ArgumentParser) -> None:
    """The options shared by ``export`` and ``send``: tick, policy, interval, plant.

    The first three default to ``None`` (see :data:`TABLE_OPTION_DEFAULTS` for the values
    used), so :func:`given_table_options` can tell what the user asked for.

    Examples
    --------
    >>> import argparse
    >>> from qcontrol.cli.export import add_table_options
    >>> p = argparse.ArgumentParser(); add_table_options(p)
    >>> args = p.parse_args(["--tick", "2.5us", "--policy", "fifo"])
    >>> args.tick, args.policy, args.min_interval
    ('2.5us', 'fifo', None)
    """
    p.add_argument("--tick", help="controller tick, e.g. 10us (default), 2.5us, 1ms, 400kHz")
    p.add_argument("--policy", choices=POLICY_NAMES,
                   help="unit allocation: fixed (thesis order, default), fifo or least_used (wear levelling)")
    p.add_argument("--min-interval",
                   help="minimum interval between two toggles of one unit (default 0.9ms; 0 disables)")
    p.add_argument("--plant", help="plant YAML/JSON (default: the timeline's)")
    p.add_argument("--from-rest", action="store_true",
                   help="a timeline that does not start at level 0: prepend the move from rest (a qc.saccade "
                        "0 -> its initial level on the plant), since a driver starts every session all OFF")


def add_export_commands(sub: argparse._SubParsersAction) -> None:
    """Register ``qcontrol export`` on the CLI's subparsers.

    Examples
    --------
    >>> import argparse
    >>> from qcontrol.cli.export import add_export_commands
    >>> parser = argparse.ArgumentParser(); add_export_commands(parser.add_subparsers())
    >>> parser.parse_args(["export", "tl.json", "--format", "c", "-o", "tl.h"]).format
    'c'
    """
    p = sub.add_parser("export", help=COMMANDS["export"])
    p.add_argument("timeline", help="timeline file (qcontrol.timeline/1 JSON)")
    p.add_argument("--format", choices=TABLE_FORMATS,
                   help="csv, json or c (default: from -o's suffix, else csv)")
    p.add_argument("-o", "--output", help="output file (default: stdout)")
    p.add_argument("--name", help="C header: symbol prefix and include guard (default: the output file's stem, "
                                  "else qc_table)")
    add_table_options(p)
    p.add_argument("--band", type=float, default=0.02, help="settling band of the quantization report")
    p.add_argument("--usage", action="store_true", help="print per-unit switch counts and ON time")
    p.set_defaults(run=_cmd_export)
