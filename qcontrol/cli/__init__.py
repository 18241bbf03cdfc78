"""The ``qcontrol`` command line: the top layer, a thin shell over the library.

Every argparse parser of the toolbox lives in this package, one module per group of
subcommands; nothing below it parses arguments or prints.

=================  ==============================================================
``app``            the parser, ``simulate``, ``design``, ``compare``, ``demo``, ``methods``
``sensitivity``    ``qcontrol sensitivity`` (Fig 12 curves, Fig 83 vectors)
``export``         ``qcontrol export`` and the table options ``send`` shares
``hardware``       ``qcontrol send`` and ``qcontrol link-test``
``emulate``        ``qcontrol emulate`` (also ``python -m qcontrol.cli.emulate``)
``identify``       ``qcontrol identify`` (the plant from a measured response, §3.2.1)
``support``        how a timeline file's plant is chosen, files and output paths, errors
                   as one line
``reference``      the generated reference sections of the docs (``python -m
                   qcontrol.cli.reference [--check]``)
=================  ==============================================================

The entry point imports the subcommand modules only when called, so importing
:mod:`qcontrol.cli.support` (as ``eye-vision`` does) stays light.

Examples
--------
>>> from qcontrol.cli import main
>>> main(["simulate", "no-such-file.json"])
2
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

__all__ = ["COMMANDS", "DESCRIPTION", "main"]

DESCRIPTION = "Command design for quantized, compliant actuators."

#: every subcommand and its one-line help, in the order ``--help`` lists them: the one
#: table the subcommand modules take their help from, so ``qcontrol --help`` can be printed
#: without importing them (and with them numpy, scipy, matplotlib)
COMMANDS = {
    "simulate": "metrics (and samples/plot) of a timeline JSON",
    "design": "design a scenario and write all outputs",
    "compare": "print methods x metrics for a scenario",
    "methods": "list synthesis methods and their options",
    "demo": "run every shipped scenario and experiment into a folder, with report.md/.html",
    "export": "write the switching table of a timeline (CSV, JSON or C header)",
    "send": "upload a timeline or table to a PZT driver, run it, print the report",
    "link-test": "round trip and a fault-free and a fault-injected upload to a device "
                 "(nothing runs)",
    "emulate": "emulated PZT driver on a serial port or a new pty",
    "sensitivity": "residual vibration vs frequency/damping error (Fig 12) of a timeline",
    "identify": "fit the plant (fn, zeta, deg/level, tau) to a measured response CSV",
}


def add_version(parser: argparse.ArgumentParser, prog: str) -> None:
    """``--version``: print ``<prog> <qcontrol version>`` and exit 0."""
    from qcontrol.version import __version__

    parser.add_argument("--version", action="version", version=f"{prog} {__version__}")


def _top_parser() -> argparse.ArgumentParser:
    """The top level alone: subcommand names and helps, no subcommand module imported."""
    parser = argparse.ArgumentParser(prog="qcontrol", description=DESCRIPTION)
    add_version(parser, "qcontrol")
    sub = parser.add_subparsers(dest="command", required=True)
    for name, text in COMMANDS.items():
        sub.add_parser(name, help=text)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``qcontrol`` console script; returns the exit status.

    ``--help``, ``--version`` and a missing subcommand are answered by the top-level
    parser alone; a subcommand imports its module (and the library) only then.

    Examples
    --------
    >>> from qcontrol.cli import main
    >>> main(["methods"]) == 0  # doctest: +ELLIPSIS
    step: unshaped step...
    True
    """
    args = list(sys.argv[1:] if argv is None else argv)
    try:
        if not args or args[0].startswith("-"):
            _top_parser().parse_args(args)  # prints help / version / the usage error and exits
        from qcontrol.cli.app import main as run

        return run(args)
    except KeyboardInterrupt:  # Ctrl-C while the parser is built (the command's own is run_command's)
        print("qcontrol: interrupted", file=sys.stderr)
        return 130
