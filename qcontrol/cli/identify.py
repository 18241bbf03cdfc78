"""``qcontrol identify DATA.csv``: the plant's parameters from a measured response (§3.2.1).

The CSV holds ``time`` (s) and ``angle`` (deg) columns: with a header naming them
(``time``/``t``…, ``angle``/``theta``…, any order, other columns ignored, units such as
``time [ms]`` converted), or without a header as the first two columns; separated by commas,
semicolons, tabs or blanks.  Lines starting with ``#`` and blank lines are skipped.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from typing import TYPE_CHECKING

from qcontrol.cli import COMMANDS
from qcontrol.cli.support import figure_path, load_timeline, read_text

if TYPE_CHECKING:  # numpy is imported when a CSV is read, not to build the parser
    import numpy as np

__all__ = ["add_identify_command", "read_response_csv"]


#: unit written in a header cell (``time_ms``, ``time [ms]``, ``angle (rad)``) -> factor to s, deg
TIME_UNITS = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "µs": 1e-6}
ANGLE_UNITS = {"deg": 1.0, "rad": 180.0 / math.pi, "mrad": 0.18 / math.pi}


def _split(line: str, delimiter: str | None) -> list[str]:
    """Cells of one line; with ``;``, tab or blanks as the separator, ``,`` is a decimal comma."""
    cells = line.split(delimiter) if delimiter else line.split()
    return [cell.strip() if delimiter == "," else cell.strip().replace(",", ".") for cell in cells]


def _delimiter(line: str) -> str | None:
    """The separator of a CSV line: ``;``, tab, ``,`` or (``None``) blanks."""
    return next((d for d in (";", "\t", ",") if d in line), None)


def _unit(cell: str) -> tuple[str, str | None]:
    """``(name, unit)`` of a header cell: ``time [ms]``, ``time (ms)`` or ``time_ms``."""
    bracket = re.fullmatch(r"(.*?)\s*[\[(]\s*([^\])]*?)\s*[\])]", cell)
    if bracket:
        return bracket.group(1), bracket.group(2)
    name, _, suffix = cell.rpartition("_")
    return (name, suffix) if name and (suffix in TIME_UNITS or suffix in ANGLE_UNITS) else (cell, None)


def _factor(path: str, cell: str, unit: str | None, units: dict[str, float], what: str) -> float:
    """Factor converting the ``what`` column's ``unit`` to s or deg (an unknown one: error)."""
    if unit is None:
        return 1.0
    if unit not in units:
        raise ValueError(f"{path}: the {what} column {cell!r} is in {unit!r}; "
                         f"use one of {', '.join(units)}")
    return units[unit]


def _column(header: list[str], names: tuple[str, ...], prefixes: tuple[str, ...]) -> int | None:
    """Index of the first header cell equal to one of ``names`` or starting with a prefix."""
    for k, name in enumerate(header):
        if name in names or name.startswith(prefixes):
            return k
    return None


def read_response_csv(path: str) -> tuple[np.ndarray, np.ndarray]:
    """``(times, angles)`` in s and deg of a measurement CSV; every error is one line naming
    the file.

    Separated by ``,``, ``;``, tabs or blanks (with ``;``, tabs or blanks a ``,`` is a decimal
    comma).  A header names the columns (``time``/``t``…, ``angle``/``theta``…, any order,
    other columns ignored; two unrecognised names are taken as time, angle) and may give
    their units (``time_ms``, ``time [ms]``, ``angle (rad)``: s, ms, us; deg, rad, mrad);
    without a header the first two columns are time [s], angle [deg].

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from qcontrol.cli.identify import read_response_csv
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "step.csv"
    >>> _ = path.write_text("angle_deg,time_s\\n0.0,0.000\\n0.1,0.001\\n")
    >>> read_response_csv(str(path))[0].tolist()
    [0.0, 0.001]
    >>> _ = path.write_text("t [ms];angle\\n0;0,0\\n1;0,1\\n")        # semicolons, decimal commas
    >>> read_response_csv(str(path))[0].tolist()
    [0.0, 0.001]
    >>> _ = path.write_text("time,angle\\n0.0,0.0\\n0.0,0.1\\n")
    >>> try:
    ...     read_response_csv(str(path))
    ... except ValueError as error:
    ...     print(str(error).split(": ", 1)[1])
    line 3: time 0 s is not after the previous sample's 0 s (times must increase strictly)
    """
    import numpy as np

    text = read_text(path, "CSV")
    lines = [(number, line) for number, line in enumerate(text.splitlines(), 1)
             if line.strip() and not line.lstrip().startswith("#")]
    if not lines:
        raise ValueError(f"{path}: no data (expected columns time, angle)")
    delimiter = next((d for _, line in lines if (d := _delimiter(line))), None)
    rows = [(number, _split(line, delimiter)) for number, line in lines]
    first = rows[0][1]
    scale = (1.0, 1.0)
    try:
        [float(cell) for cell in first]
        columns = (0, 1)
    except ValueError:  # a header
        header = [_unit(cell.lower()) for cell in first]
        names = [name for name, _ in header]
        found = (_column(names, ("t",), ("time",)), _column(names, ("y", "deg"), ("angle", "theta")))
        if found == (None, None) and len(first) == 2:
            found = (0, 1)                               # two unrecognised names: time, angle
        for name, index in zip(("time", "angle"), found, strict=True):
            if index is None:
                raise ValueError(f"{path}: no {name!r} column in the header "
                                 f"(columns: {', '.join(first)})") from None
        columns = found
        scale = tuple(_factor(path, first[k], header[k][1], units, what) for k, units, what in
                      zip(columns, (TIME_UNITS, ANGLE_UNITS), ("time", "angle"), strict=True))
        rows = rows[1:]
    if len(rows) == 0:
        raise ValueError(f"{path}: no data rows after the header")
    times, angles = [], []
    for number, cells in rows:
        if len(cells) <= max(columns):
            raise ValueError(f"{path}: line {number}: {len(cells)} column(s), need at least "
                             f"{max(columns) + 1} (time, angle)")
        try:
            t, y = (float(cells[k]) * factor for k, factor in zip(columns, scale, strict=True))
        except ValueError:
            raise ValueError(f"{path}: line {number}: {','.join(cells)!r} is not two numbers "
                             "(time, angle)") from None
        if not (math.isfinite(t) and math.isfinite(y)):
            raise ValueError(f"{path}: line {number}: time {t!r}, angle {y!r} must be finite "
                             "(NaN or inf in the data)")
        if times and not t > times[-1]:
            raise ValueError(f"{path}: line {number}: time {t:g} s is not after the previous "
                             f"sample's {times[-1]:g} s (times must increase strictly)")
        times.append(t)
        angles.append(y)
    return np.array(times), np.array(angles)


def _interval(fit, name: str, scale: float = 1.0, digits: int = 5) -> str:
    lo, hi = fit.intervals[name]
    return f"[{lo * scale:.{digits}g}, {hi * scale:.{digits}g}]"


def _cmd_identify(args: argparse.Namespace) -> int:
    from qcontrol.identification import identify

    plot = figure_path(args.plot, "--plot") if args.plot else None
    times, angles = read_response_csv(args.data)
    timeline = load_timeline(args.timeline) if args.timeline else None
    try:
        fit = identify(times, angles, timeline, order=args.order, step_levels=args.step_levels,
                       move_gap_s=args.move_gap)
    except ValueError as error:
        raise ValueError(f"{args.data}: {error}") from None
    if args.json:
        print(json.dumps(fit.to_dict(), indent=2))
    else:
        share = f"{fit.confidence:.0%}"
        print(f"identified from {fit.times.size} samples ({args.data}), order {fit.order}, "
              f"{share} intervals:")
        print(f"natural frequency: {fit.natural_frequency_hz:.5g} Hz "
              f"{_interval(fit, 'natural_frequency_hz')}")
        if fit.large_stroke_frequency_hz is not None:
            print(f"large-stroke frequency (§3.2.2): {fit.large_stroke_frequency_hz:.5g} Hz "
                  f"{_interval(fit, 'large_stroke_frequency_hz')}")
        print(f"damping ratio: {fit.damping_ratio:.5g} {_interval(fit, 'damping_ratio')}")
        print(f"gain: {fit.gain_deg_per_level:.5g} deg/level {_interval(fit, 'gain_deg_per_level')}")
        fitted = [name for name in fit.intervals if name.startswith("level_angle_deg[")]
        if fitted:  # several moves: the rest levels' angles (the level table, Fig 71)
            print("level table (rest levels fitted, the others interpolated): " + ", ".join(
                f"{name[16:-1]}: {fit.plant.angle_of_level(int(name[16:-1])):.5g} deg "
                f"{_interval(fit, name)}" for name in fitted))
        if fit.time_constant_s is not None:
            print(f"time constant: {fit.time_constant_s * 1e3:.4g} ms "
                  f"{_interval(fit, 'time_constant_s', 1e3, 4)}")
        if fit.start_time_s is not None:
            print(f"step start: {fit.start_time_s * 1e3:.4g} ms, size {fit.timeline.deltas[0]:+d} "
                  f"level(s) (--step-levels)")
        print(f"angle of level 0: {fit.offset_deg:.5g} deg")
        print(f"residual RMS: {fit.residual_rms_deg:.3g} deg")
        print(f"plant: {fit.plant.describe()}")
    if plot is not None:
        from qcontrol.plots import identification_figure

        identification_figure(fit, title=args.data).savefig(plot, dpi=110)
        print(f"wrote {plot}", file=sys.stderr if args.json else sys.stdout)
    return 0


def add_identify_command(sub: argparse._SubParsersAction) -> None:
    """Register ``qcontrol identify`` on the CLI's subparsers.

    Examples
    --------
    >>> import argparse
    >>> from qcontrol.cli.identify import add_identify_command
    >>> parser = argparse.ArgumentParser()
    >>> add_identify_command(parser.add_subparsers(dest="command"))
    >>> parser.parse_args(["identify", "step.csv", "--order", "3"]).order
    3
    """
    p = sub.add_parser("identify", help=COMMANDS["identify"])
    p.add_argument("data", help="CSV of time [s], angle [deg] (header optional; units in it "
                   "such as 'time [ms]' are converted; separated by , ; tab or blanks)")
    p.add_argument("--timeline", help="the command that produced it (qcontrol.timeline/1 JSON); "
                   "default: one step, start and size found from the data")
    p.add_argument("--order", type=int, choices=(2, 3), default=2,
                   help="model: 2 (eq 5) or 3 (eq 40, with the lag tau)")
    p.add_argument("--step-levels", type=int,
                   help="size in levels of the step without --timeline, negative for a step "
                   "down (default: 1 level, up or down as the data goes)")
    p.add_argument("--move-gap", type=float, default=0.1,
                   help="rest (s) separating the timeline's moves (each its own plant, §3.2.2)")
    p.add_argument("--json", action="store_true", help="print the result as JSON for scripts")
    p.add_argument("--plot", help="write data, model and residual (PNG)")
    p.set_defaults(run=_cmd_identify)
