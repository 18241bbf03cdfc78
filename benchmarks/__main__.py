"""``python -m benchmarks [--quick] [--only NAME ...] [--output RESULTS.md]``: every benchmark,
each against its peer in the same process, in ONE table of medians and ratios.

A benchmark module is any ``benchmarks/bench_*.py`` defining ``rows(quick)`` (see
``benchmarks/__init__.py``); modules without it are listed as skipped, so a new
``bench_*.py`` joins by adding that one function.  ``ratio`` is peer / ours: above 1 ours is
faster.  The machine (cores, CPU model, load average) and the library versions are printed
with the table, and written with it by ``--output``.
"""

from __future__ import annotations

import argparse
import datetime
import importlib
import math
import os
import platform
import sys
import time
import traceback
from collections.abc import Callable, Sequence
from importlib import metadata
from pathlib import Path
from typing import NamedTuple

HERE = Path(__file__).resolve().parent
LIBRARIES = ("numpy", "scipy", "control", "opencv-python-headless", "scikit-image", "casadi",
             "cvxpy", "qcontrol")


class Row(NamedTuple):
    """One line of the table: a case of a benchmark, our median and the peer's (seconds)."""

    benchmark: str
    case: str
    ours_s: float
    peer_s: float
    note: str

    @property
    def ratio(self) -> float:
        """peer / ours (> 1: ours is faster)."""
        return self.peer_s / self.ours_s if self.ours_s > 0 else math.nan


def discover() -> dict[str, Callable[[bool], list] | None]:
    """``{name: rows function or None}`` for every ``bench_*.py`` here, sorted by name."""
    if str(HERE.parent) not in sys.path:
        sys.path.insert(0, str(HERE.parent))
    found: dict[str, Callable[[bool], list] | None] = {}
    for path in sorted(HERE.glob("bench_*.py")):
        module = importlib.import_module(f"benchmarks.{path.stem}")
        found[path.stem.removeprefix("bench_")] = getattr(module, "rows", None)
    return found


def machine() -> list[str]:
    """What the timings were measured on: cores, CPU, load, Python, libraries, date."""
    model = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    versions = []
    for name in LIBRARIES:
        try:
            versions.append(f"{name} {metadata.version(name)}")
        except metadata.PackageNotFoundError:
            versions.append(f"{name} (not installed)")
    load = ", ".join(f"{v:.2f}" for v in os.getloadavg())
    return [f"date: {datetime.datetime.now(datetime.UTC):%Y-%m-%d %H:%M UTC}",
            f"machine: {os.cpu_count()} logical CPUs (nproc), {model}, {platform.system()} "
            f"{platform.release()}",
            f"load average (1, 5, 15 min) at the start: {load}",
            f"python {platform.python_version()}; " + ", ".join(versions)]


def collect(selected: Sequence[str] | None, quick: bool,
            progress: Callable[[str], None] = print) -> tuple[list[Row], list[str]]:
    """Run the chosen benchmarks; a benchmark that raises is reported, not fatal."""
    rows: list[Row] = []
    problems: list[str] = []
    for name, function in discover().items():
        if selected and name not in selected:
            continue
        if function is None:
            problems.append(f"{name}: skipped (bench_{name}.py defines no rows(quick))")
            continue
        started = time.perf_counter()
        progress(f"[{name}] running{' (quick)' if quick else ''} ...")
        try:
            for case, ours, peer, note in function(quick):
                rows.append(Row(name, case, float(ours), float(peer), note))
        except Exception as error:  # noqa: BLE001 - one broken benchmark must not hide the rest
            problems.append(f"{name}: FAILED {type(error).__name__}: {error}")
            traceback.print_exc(file=sys.stderr)
        progress(f"[{name}] {time.perf_counter() - started:.1f} s")
    return rows, problems


def _ms(seconds: float) -> str:
    return f"{seconds * 1e3:.3f}" if seconds < 0.1 else f"{seconds * 1e3:.1f}"


def table(rows: Sequence[Row]) -> list[str]:
    """The one table, as markdown (it reads as plain text too)."""
    lines = ["| benchmark | case | ours [ms] | peer [ms] | peer/ours | peer and note |",
             "|---|---|---:|---:|---:|---|"]
    for row in rows:
        lines.append(f"| {row.benchmark} | {row.case} | {_ms(row.ours_s)} | {_ms(row.peer_s)} | "
                     f"{row.ratio:.2f} | {row.note} |")
    return lines


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks",
                                     description=" ".join(__doc__.split("\n\n")[0].split()))
    parser.add_argument("--quick", action="store_true", help="CI smoke: tiny cases, few repeats")
    parser.add_argument("--only", nargs="+", metavar="NAME", help="run only these benchmarks")
    parser.add_argument("--list", action="store_true", help="list the benchmarks and exit")
    parser.add_argument("--output", help="also write the machine and the table to this markdown file")
    args = parser.parse_args(argv)
    found = discover()
    if args.list:
        for name, function in found.items():
            print(f"{name}{'' if function else '  (no rows(quick): skipped)'}")
        return 0
    unknown = sorted(set(args.only or ()) - set(found))
    if unknown:
        parser.error(f"unknown benchmark(s) {', '.join(unknown)}; known: {', '.join(found)}")
    if args.output:  # refused now, not after the whole run
        output = Path(args.output)
        if output.is_dir():
            parser.error(f"--output {args.output}: is a folder; give a file name")
        if not output.resolve().parent.is_dir():
            parser.error(f"--output {args.output}: the folder {output.parent} does not exist")
        if not os.access(output if output.exists() else output.resolve().parent, os.W_OK):
            parser.error(f"--output {args.output}: not writable")
    header = machine()
    started = time.perf_counter()
    rows, problems = collect(args.only, args.quick,
                             progress=lambda m: print(m, file=sys.stderr, flush=True))
    total = time.perf_counter() - started
    lines = [*header, f"suite: {'--quick' if args.quick else 'full'}, {total:.0f} s wall, "
             f"load average at the end {os.getloadavg()[0]:.2f}", "", *table(rows)]
    if problems:
        lines += ["", *problems]
    print("\n".join(lines))
    if args.output:
        body = ["# Benchmark results", "",
                f"`python -m benchmarks{' --quick' if args.quick else ''}` — every benchmark "
                "against its peer in the same process; medians; `peer/ours` > 1 means ours is "
                "faster. The machine is shared (see the load average), so absolute times are "
                "noisy; the ratios are what to compare.", "",
                *[f"- {line}" for line in lines[:len(header) + 1]], "", *lines[len(header) + 2:], ""]
        Path(args.output).write_text("\n".join(body), encoding="utf-8")
    return 1 if any("FAILED" in p for p in problems) else 0


if __name__ == "__main__":
    sys.exit(main())
