"""The ``qcontrol`` command: a thin layer over the library (``main(argv) -> exit code``).

Subcommands
-----------
``simulate TIMELINE.json``        metrics of a timeline (optionally CSV samples, PNG plot)
``design SCENARIO.yaml -o OUT/``  timelines, metrics JSON, markdown table and plots
``compare SCENARIO.yaml``         table of methods x metrics on stdout
``demo``                          every scenario and experiment into ./qcontrol-demo/ + report.md/.html
``methods``                       registered synthesis methods and their options
``sensitivity TIMELINE.json``     residual vibration vs frequency/damping error (Fig 12)
``identify DATA.csv``             fn, zeta, deg/level (tau) from a measured response (§3.2.1)

Bad input gives exit status 2 and one line ``qcontrol: error: ...`` on stderr.
"""

from __future__ import annotations

import argparse
import importlib
import json
import math
import sys
from collections.abc import Sequence
from pathlib import Path

from qcontrol.cli import COMMANDS, DESCRIPTION, add_version
from qcontrol.cli.support import (
    figure_path,
    load_timeline,
    output_path,
    plant_for_timeline,
    run_command,
    timeline_label,
)

__all__ = ["main"]

# The library is imported inside each command, not here: building the parser (``qcontrol
# SUBCOMMAND --help``) then loads neither numpy nor scipy, matplotlib or the synthesis
# registry (issue 9, item 15; tests/test_startup.py).

#: most rows ``simulate --csv`` writes (about 0.5 GB of text), checked before any work
MAX_CSV_ROWS = 10_000_000


def _progress(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def _check_rows(span: float, dt: float) -> None:
    if dt > span:
        raise ValueError(f"--dt {dt:g} s is longer than the {span:g} s the --csv spans; lower --dt "
                         "or raise --until")
    count = span / dt + 1
    if not count <= MAX_CSV_ROWS:
        raise ValueError(f"--csv would write {count:.3g} samples ({span:g} s at --dt {dt:g} s), "
                         f"over the limit of {MAX_CSV_ROWS:,}; raise --dt or lower --until")


def _cmd_simulate(args: argparse.Namespace) -> int:
    import numpy as np

    from qcontrol import metrics
    from qcontrol.files import write_whole
    from qcontrol.simulate import Response, residual

    timeline = load_timeline(args.timeline)
    if not (math.isfinite(args.dt) and args.dt > 0):
        raise ValueError(f"--dt {args.dt!r} must be a positive sample period in seconds")
    if not 0 < args.band < 1:
        raise ValueError(f"--band {args.band!r} must be a fraction of the move in (0, 1)")
    if args.until is not None and not (math.isfinite(args.until)
                                       and args.until > timeline.start_time):
        raise ValueError(f"--until {args.until!r} must be a time in seconds after the first "
                         f"switch ({timeline.start_time!r} s)")
    plot = figure_path(args.plot, "--plot") if args.plot else None
    if args.csv:
        output_path(args.csv, "--csv")
        if args.until is not None:  # the default span is checked once it is known
            _check_rows(args.until - timeline.start_time, args.dt)
    plant, origin = plant_for_timeline(timeline, args.plant)
    print(f"plant: {plant.describe()} [{origin}]")
    print(f"timeline: {timeline.n_events} events, {timeline.n_switches} unit switches, "
          f"levels {timeline.initial_level} -> {timeline.final_level}, "
          f"last switch {timeline.end_time * 1e3:.3f} ms")
    res = residual(plant, timeline)
    print(f"residual vibration: {res.amplitude:.3e} levels (phase {res.phase:+.3f} rad, "
          f"{res.relative:.3%} of a step)" if timeline.final_level != timeline.initial_level
          else f"residual vibration: {res.amplitude:.3e} levels (phase {res.phase:+.3f} rad)")
    if timeline.final_level != timeline.initial_level:
        settle = metrics.settling_time(plant, timeline, args.band)
        print(f"settling time ({args.band:.0%} band, from first switch): {settle * 1e3:.3f} ms")
        print(f"overshoot: {metrics.overshoot(plant, timeline):.2%}")
    print(f"peak velocity: {metrics.peak_velocity(plant, timeline):.2f} deg/s")
    rates = {policy: metrics.max_unit_switching_rate(timeline, policy)
             for policy in ("fixed", "fifo")}  # the export's default and wear-levelling
    print("max unit switching rate: " + (", ".join(
        f"{rate:.1f} Hz ({policy} allocation)" for policy, rate in rates.items())
        if rates["fixed"] > 0 else "n/a (no unit switches twice)"))
    for exposure in timeline.exposures:
        motion = metrics.exposure_motion(plant, timeline, exposure)
        print(f"exposure {exposure.label or ''} [{exposure.start * 1e3:.2f}, "
              f"{exposure.end * 1e3:.2f}] ms: motion {motion:.4f} deg")
    until = args.until if args.until is not None else metrics.quiet_time(plant, timeline, 0.01) + 0.05
    if args.csv:
        _check_rows(until - timeline.start_time, args.dt)
        t = np.arange(timeline.start_time, until + args.dt / 2, args.dt)
        response = Response(plant, timeline)
        data = np.column_stack((t, timeline.levels_at(t), response.angle(t), response.velocity(t)))
        write_whole(args.csv, lambda partial: np.savetxt(
            partial, data, delimiter=",", header="time_s,level,angle_deg,velocity_deg_s",
            comments="", fmt=["%.9f", "%d", "%.9e", "%.9e"]))
        print(f"wrote {args.csv}")
    if plot is not None:
        from qcontrol.plots import response_figure

        name = Path(args.timeline).name
        figure = response_figure([(timeline_label(args.timeline), plant, timeline)],
                                 horizon=until, exposures=timeline.exposures,
                                 title=f"{name}: levels {timeline.initial_level} -> "
                                       f"{timeline.final_level}\n{plant.describe()}")
        write_whole(plot, lambda partial: figure.savefig(partial, dpi=110))
        print(f"wrote {plot}")
    return 0


def _status(result, strict: bool) -> int:
    """Exit status of a run: 1 if nothing could be designed (or, with ``--strict``, if
    anything failed), else 0; the reason goes to stderr on one line."""
    if result.all_failed:
        print(f"qcontrol: every method failed on every case ({len(result.results)} "
              f"failure(s), listed under the table)", file=sys.stderr)
        return 1
    if strict and not result.success:
        failed = sum(not r.success for r in result.results)
        print(f"qcontrol: {failed} (case, method) pair(s) failed (--strict)", file=sys.stderr)
        return 1
    return 0


def _cmd_design(args: argparse.Namespace) -> int:
    from qcontrol.scenario import load_scenario, run_scenario
    from qcontrol.scenario.outputs import write_outputs

    output_path(args.output, "-o", folder=True)
    scenario = load_scenario(args.scenario)
    result = run_scenario(scenario, progress=None if args.quiet else _progress)
    for path in write_outputs(result, args.output):
        print(path)
    return _status(result, args.strict)


def _cmd_compare(args: argparse.Namespace) -> int:
    from qcontrol.scenario import load_scenario, run_scenario

    scenario = load_scenario(args.scenario)
    result = run_scenario(scenario, progress=None if args.quiet else _progress)
    if args.format == "json":
        print(json.dumps(result.to_dict(), indent=2))
    elif args.format == "markdown":
        print(result.to_markdown())
    else:
        print(f"{scenario.name}: {scenario.plant.describe()}")
        print(result.to_text())
    notes = [f"{r.case} / {r.method}: {n}" for r in result.results for n in r.notes]
    for note in notes:
        print(f"note: {note}", file=sys.stderr)
    return _status(result, args.strict)


def _cmd_methods(args: argparse.Namespace) -> int:
    from qcontrol.synth import METHODS

    for method in METHODS:
        flag = "" if method.implementable else "  [reference only: not implementable]"
        print(f"{method.name}: {method.summary}{flag}")
        print(f"    tasks: {', '.join(sorted(method.tasks))}; designs on {method.model}")
        for option in method.options:
            choices = f" (one of {', '.join(map(str, option.choices))})" if option.choices else ""
            print(f"    {option.name} = {option.default!r}{choices}: {option.description}")
    return 0


#: the subcommands registered by the other CLI modules, and the function that does it
_GROUPS = {
    "qcontrol.cli.demo": ("add_demo_command", ("demo",)),
    "qcontrol.cli.export": ("add_export_commands", ("export",)),
    "qcontrol.cli.hardware": ("add_hardware_commands", ("send", "link-test", "emulate")),
    "qcontrol.cli.sensitivity": ("add_saccade_commands", ("sensitivity",)),
    "qcontrol.cli.identify": ("add_identify_command", ("identify",)),
}


def _parser(command: str | None = None) -> argparse.ArgumentParser:
    """The full parser; with ``command`` given, the subcommands of the other modules are
    only named (their modules, and the libraries behind them, are not imported) unless
    ``command`` is one of theirs."""
    parser = argparse.ArgumentParser(prog="qcontrol", description=DESCRIPTION)
    add_version(parser, "qcontrol")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("simulate", help=COMMANDS["simulate"])
    p.add_argument("timeline", help="timeline file (qcontrol.timeline/1 JSON)")
    p.add_argument("--plant", help="plant YAML/JSON (default: the timeline's, else the thesis's)")
    p.add_argument("--band", type=float, default=0.02, help="settling band, fraction of the move")
    p.add_argument("--until", type=float, help="end time of samples/plot in seconds")
    p.add_argument("--dt", type=float, default=1e-4, help="sample period of --csv (s)")
    p.add_argument("--csv", help="write samples time,level,angle,velocity to this CSV")
    p.add_argument("--plot", help="write a PNG of command and response")
    p.set_defaults(run=_cmd_simulate)

    p = sub.add_parser("design", help=COMMANDS["design"])
    p.add_argument("scenario", help="scenario YAML")
    p.add_argument("-o", "--output", required=True, help="output folder")
    p.add_argument("--strict", action="store_true", help="exit 1 if any method failed a case")
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    p.set_defaults(run=_cmd_design)

    p = sub.add_parser("compare", help=COMMANDS["compare"])
    p.add_argument("scenario", help="scenario YAML")
    p.add_argument("--format", choices=("text", "markdown", "json"), default="text",
                   help="the table as aligned text, markdown, or JSON for scripts (default text)")
    p.add_argument("--quiet", action="store_true",
                   help="no progress lines on stderr (shown by default, also in scripts)")
    p.add_argument("--verbose", action="store_true",
                   help="progress on stderr (the default; kept for older scripts)")
    p.add_argument("--strict", action="store_true", help="exit 1 if any method failed a case")
    p.set_defaults(run=_cmd_compare)

    p = sub.add_parser("methods", help=COMMANDS["methods"])
    p.set_defaults(run=_cmd_methods)

    for module, (register, names) in _GROUPS.items():
        if command is None or command in names:
            getattr(importlib.import_module(module), register)(sub)
        else:
            for name in names:
                sub.add_parser(name, help=COMMANDS[name])
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``qcontrol`` console script; returns the exit status.

    Examples
    --------
    >>> from qcontrol.cli import main
    >>> main(["compare", "no-such-file.yaml"])  # errors are one line on stderr, status 2
    2
    """
    args = list(sys.argv[1:] if argv is None else argv)
    return run_command("qcontrol", _parser(args[0] if args else None), args)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
