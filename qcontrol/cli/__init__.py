"""The ``qcontrol`` command line: the top layer, a thin shell over the library.

Every argparse parser of the toolbox lives in this package, one module per group of
subcommands; nothing below it parses arguments or prints.

=================  ==============================================================
``app``            the parser, ``simulate``, ``design``, ``compare``, ``demo``, ``methods``
``sensitivity``    ``qcontrol sensitivity`` (Fig 12 curves, Fig 83 vectors)
``export``         ``qcontrol export`` and the table options ``send`` shares
``support``        how a timeline file's plant is chosen; errors as one line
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

from collections.abc import Sequence

__all__ = ["main"]


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``qcontrol`` console script; returns the exit status.

    Examples
    --------
    >>> from qcontrol.cli import main
    >>> main(["methods"]) == 0  # doctest: +ELLIPSIS
    step: unshaped step...
    True
    """
    from qcontrol.cli.app import main as run

    return run(argv)
