"""``qcontrol sensitivity TIMELINE.json``: robustness of a command to model errors.

Prints the largest residual vibration (percent of the move, the issue's measure; and of
an unshaped step's) over ``±band`` relative error of the natural frequency and of the
damping ratio, and the widest error interval keeping it below ``--limit`` (a fraction of
the move); ``-o`` writes the Fig 12-style curves, ``--vectors`` the Fig 83-style
switch-vector diagram.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from qcontrol.cli import COMMANDS
from qcontrol.cli.support import figure_path, load_timeline, plant_for_timeline, timeline_label

__all__ = ["add_saccade_commands"]


def _cmd_sensitivity(args: argparse.Namespace) -> int:
    from qcontrol.files import write_whole
    from qcontrol.simulate import residual
    from qcontrol.synth.saccade.sensitivity import max_residual, sensitivity

    timeline = load_timeline(args.timeline)
    plant, origin = plant_for_timeline(timeline, args.plant)
    if timeline.final_level == timeline.initial_level:
        raise ValueError("the timeline's net move is zero: the residual relative to a step is "
                         "undefined")
    if not 0 < args.band < 1:
        raise ValueError(f"--band {args.band!r} must be a relative error in (0, 1)")
    if not 0 < args.limit <= 1:
        raise ValueError(f"--limit {args.limit!r} must be a fraction of the move in (0, 1] "
                         "(e.g. 0.05 for 5 %)")
    output = figure_path(args.output, "-o") if args.output else None
    vectors = figure_path(args.vectors, "--vectors") if args.vectors else None
    move = abs(timeline.final_level - timeline.initial_level)
    nominal = residual(plant, timeline)
    print(f"plant: {plant.describe()} [{origin}]")
    print(f"timeline: {timeline.n_switches} switches, levels {timeline.initial_level} -> "
          f"{timeline.final_level}, last switch {timeline.end_time * 1e3:.3f} ms, nominal "
          f"residual {nominal.amplitude / move:.3%} of the move "
          f"({nominal.relative:.3%} of a step's)")
    for parameter in ("frequency", "damping"):
        worst = max_residual(plant, timeline, band=args.band, parameter=parameter)
        step = max_residual(plant, timeline, band=args.band, parameter=parameter,
                            reference="step")
        curve = sensitivity(plant, timeline, parameter=parameter)
        span = curve.within(args.limit)
        where = ("never" if span is None else f"{100 * span[0]:+.1f} % .. {100 * span[1]:+.1f} %"
                 " (sampled)")
        print(f"{parameter}: max residual over +-{args.band:.0%} = {worst:.3%} of the move "
              f"({step:.3%} of a step's); <= {args.limit:.0%} of the move for errors {where}")
    if output is not None:
        from qcontrol.plots.saccade import sensitivity_figure

        name = Path(args.timeline).name
        figure = sensitivity_figure(plant, [(timeline_label(args.timeline), timeline)],
                                    band=args.band, limit=args.limit,
                                    title=f"{name}: residual vibration vs model error\n"
                                          f"{plant.describe()}")
        write_whole(output, lambda partial: figure.savefig(partial, dpi=110))
        print(f"wrote {output}")
    if vectors is not None:
        from qcontrol.plots.saccade import vector_diagram

        diagram = vector_diagram(plant, timeline, title=f"{Path(args.timeline).name}: switch "
                                                         "vectors at the last switch (eqs 62-63)")
        write_whole(vectors, lambda partial: diagram.savefig(partial, dpi=110))
        print(f"wrote {vectors}")
    return 0


def add_saccade_commands(sub: argparse._SubParsersAction) -> None:
    """Register ``qcontrol sensitivity`` on the CLI's subparsers.

    Examples
    --------
    >>> import argparse
    >>> from qcontrol.cli.sensitivity import add_saccade_commands
    >>> parser = argparse.ArgumentParser()
    >>> add_saccade_commands(parser.add_subparsers(dest="command"))
    >>> parser.parse_args(["sensitivity", "tl.json", "--band", "0.2"]).band
    0.2
    """
    p = sub.add_parser("sensitivity", help=COMMANDS["sensitivity"])
    p.add_argument("timeline", help="timeline file (qcontrol.timeline/1 JSON)")
    p.add_argument("--plant", help="plant YAML/JSON (default: the timeline's, else the thesis's)")
    p.add_argument("--band", type=float, default=0.1, help="relative error band (0.1 = +-10 %%)")
    p.add_argument("--limit", type=float, default=0.05,
                   help="acceptable residual, fraction of the move (default 0.05)")
    p.add_argument("-o", "--output", help="write the sensitivity curves (PNG)")
    p.add_argument("--vectors", help="write the switch-vector diagram (PNG)")
    p.set_defaults(run=_cmd_sensitivity)
