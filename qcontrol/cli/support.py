"""Small helpers shared by the command-line tools (``qcontrol``, its subcommand modules and
``eye-vision``): how a timeline file's plant is chosen, and how errors become one line."""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # imported where used, so run_command stays light for --help/--version
    from qcontrol.plant import Plant
    from qcontrol.timeline import Timeline

__all__ = ["figure_path", "load_timeline", "output_path", "plant_for_timeline", "plant_source",
           "read_text", "run_command", "timeline_label"]

DEFAULT_PLANT_NOTE = "thesis 2nd-order default (the timeline carries none)"


def read_text(path: str, what: str) -> str:
    """The UTF-8 text (a leading BOM dropped) of a user's ``what`` file; a binary file is a
    ``ValueError`` naming the file (an unreadable one stays an ``OSError``, which names it too).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from qcontrol.cli.support import read_text
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "tl.json"
    >>> _ = path.write_bytes(bytes([0xA6, 0x00]))
    >>> try:
    ...     read_text(str(path), "timeline")
    ... except ValueError as error:
    ...     print(str(error).split(": ", 1)[1])
    not a text timeline file (byte 0xa6 at offset 0 is not UTF-8)
    """
    try:
        return Path(path).read_text(encoding="utf-8-sig")  # a Windows editor's BOM is no text
    except UnicodeDecodeError as error:
        byte = error.object[error.start:error.start + 1].hex()
        raise ValueError(f"{path}: not a text {what} file (byte 0x{byte} at offset "
                         f"{error.start} is not UTF-8)") from None


def load_timeline(path: str) -> Timeline:
    """Read a ``qcontrol.timeline/1`` file, naming the file in every error.

    Examples
    --------
    >>> import tempfile, pathlib, qcontrol as qc
    >>> from qcontrol.cli.support import load_timeline
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "tl.json"
    >>> _ = path.write_text("{}")
    >>> try:
    ...     load_timeline(str(path))
    ... except ValueError as error:
    ...     print(str(error).startswith(str(path)), str(error).split(": ", 1)[1])
    True missing 'format' (expected 'qcontrol.timeline/1')
    """
    from qcontrol.timeline import Timeline

    text = read_text(path, "timeline")
    try:
        return Timeline.from_json(text)
    except ValueError as error:
        raise ValueError(f"{path}: {error}") from None


def plant_source(timeline: Timeline, plant_file: str | None = None) -> tuple[Plant | None, str]:
    """The plant a user chose for a timeline file: ``--plant FILE``, else the one the
    timeline carries, else ``None``; and where it came from (for messages).

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.cli.support import plant_source
    >>> plant_source(qc.Timeline.step(0, 2))
    (None, 'the timeline carries no plant')
    """
    if plant_file:
        from qcontrol.scenario import load_plant  # the scenario layer reads plant files

        return load_plant(plant_file), f"--plant {plant_file}"
    if timeline.plant is not None:
        return timeline.plant, "carried by the timeline"
    return None, "the timeline carries no plant"


def plant_for_timeline(timeline: Timeline, plant_file: str | None = None, *,
                       source: tuple[Plant | None, str] | None = None) -> tuple[Plant, str]:
    """The linear plant for a timeline file's move, and where it came from (for the user).

    Order: an explicit plant file, else the plant the timeline carries (:func:`plant_source`,
    or ``source`` when the caller already has it), else the thesis's second-order plant
    (said so in the returned note).  The library's plant-per-move rule
    (:meth:`Plant.for_command`, §3.2.2) is applied, and the note says so when it changes
    the frequency.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.cli.support import plant_for_timeline
    >>> plant_for_timeline(qc.Timeline.step(0, 2))[1]
    'thesis 2nd-order default (the timeline carries none)'
    >>> plant_for_timeline(qc.Timeline.step(0, 2, plant=qc.Plant.thesis(order=3)))[1]
    'carried by the timeline'
    >>> plant, note = plant_for_timeline(qc.Timeline.step(0, 16))
    >>> plant.natural_frequency_hz, note.split("; ")[1]
    (16.1, '16.1 Hz for this 16-level move (§3.2.2)')
    """
    plant, origin = source if source is not None else plant_source(timeline, plant_file)
    if plant is None:
        from qcontrol.plant import Plant

        plant, origin = Plant.thesis(), DEFAULT_PLANT_NOTE
    moved = plant.for_command(timeline)
    if moved.natural_frequency_hz != plant.natural_frequency_hz:
        origin += (f"; {moved.natural_frequency_hz:g} Hz for this "
                   f"{abs(timeline.final_level - timeline.initial_level)}-level move (§3.2.2)")
    return moved, origin


def output_path(value: str, flag: str, *, folder: bool = False) -> Path:
    """An output file (or ``folder``) given as ``flag VALUE``, checked before any work:
    a file's folder must exist and the file must not be a folder; a folder must not be an
    existing file and must sit inside an existing folder.  ``ValueError`` names the flag.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from qcontrol.cli.support import output_path
    >>> root = pathlib.Path(tempfile.mkdtemp())
    >>> output_path(str(root / "r.json"), "--report") == root / "r.json"
    True
    >>> output_path(str(root / "missing" / "r.json"), "--report")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: --report .../missing/r.json: the folder .../missing does not exist
    >>> _ = (root / "file").write_text("x")
    >>> output_path(str(root / "file"), "-o", folder=True)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: -o .../file: is an existing file, not a folder
    """
    path = Path(value)
    if folder:
        if path.exists() and not path.is_dir():
            raise ValueError(f"{flag} {value}: is an existing file, not a folder")
        ancestor = path
        while not ancestor.exists() and ancestor != ancestor.parent:
            ancestor = ancestor.parent
        if not ancestor.is_dir():
            raise ValueError(f"{flag} {value}: {ancestor} is not a folder")
        return path
    if path.is_dir():
        raise ValueError(f"{flag} {value}: is a folder; give a file name")
    if not path.parent.is_dir():
        raise ValueError(f"{flag} {value}: the folder {path.parent} does not exist")
    return path


def figure_path(value: str, flag: str) -> Path:
    """The file a figure given as ``flag VALUE`` is written to, decided before any work.

    A name without a suffix gets ``.png`` (what matplotlib's ``savefig`` does, so the
    message names the real file); a suffix matplotlib cannot write is a ``ValueError``.

    Examples
    --------
    >>> from qcontrol.cli.support import figure_path
    >>> str(figure_path("plot", "--plot")), str(figure_path("x.svg", "--plot"))
    ('plot.png', 'x.svg')
    >>> figure_path("x.docx", "--plot")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: --plot x.docx: matplotlib cannot write '.docx' files; use one of ...
    """
    path = output_path(value, flag)
    if not path.suffix:
        return output_path(str(path.with_name(path.name + ".png")), flag)
    from matplotlib.backend_bases import FigureCanvasBase

    kinds = FigureCanvasBase.get_supported_filetypes()
    if path.suffix[1:].lower() not in kinds:
        raise ValueError(f"{flag} {value}: matplotlib cannot write {path.suffix!r} files; use one "
                         f"of {', '.join('.' + k for k in sorted(kinds))}")
    return path


def timeline_label(path: str) -> str:
    """How a figure's legend names the timeline in ``path``: the file name without
    ``.json`` / ``.timeline``.

    Examples
    --------
    >>> from qcontrol.cli.support import timeline_label
    >>> timeline_label("out/0-4__msdsvs.timeline.json")
    '0-4__msdsvs'
    """
    return Path(path).name.removesuffix(".json").removesuffix(".timeline")


def run_command(prog: str, parser: argparse.ArgumentParser, argv: Sequence[str] | None) -> int:
    """Parse ``argv`` and run the chosen subcommand (``args.run``); bad input (``ValueError``,
    ``OSError``) becomes one line ``<prog>: error: ...`` on stderr and exit status 2.  An error that carries a
    ``safety_outcome`` (what the hardware's safety STOP did) gets it on a second line,
    ``<prog>: safety: ...``: it is never lost with the rest of the message.  Ctrl-C
    (``KeyboardInterrupt``) prints ``<prog>: interrupted`` (and the safety line, if any) and
    returns 130, the shell's status for SIGINT.

    Examples
    --------
    >>> import argparse
    >>> from qcontrol.cli.support import run_command
    >>> parser = argparse.ArgumentParser(prog="demo")
    >>> def fail(args):
    ...     raise ValueError("speed=-1 must be >= 0\\nmore detail")
    >>> parser.set_defaults(run=fail)
    >>> run_command("demo", parser, [])
    2
    >>> def unsafe(args):
    ...     error = OSError("no reply to START")
    ...     error.safety_outcome = "STOP after the error failed too: the device may still be RUNNING"
    ...     raise error
    >>> import contextlib, io
    >>> err = io.StringIO()
    >>> parser.set_defaults(run=unsafe)
    >>> with contextlib.redirect_stderr(err):
    ...     run_command("demo", parser, [])
    2
    >>> print(err.getvalue().splitlines()[-1])
    demo: safety: STOP after the error failed too: the device may still be RUNNING
    """
    args = parser.parse_args(argv)
    try:
        return args.run(args)
    except KeyboardInterrupt as interrupt:  # Ctrl-C: one line (and what the safety STOP did), no traceback
        print(f"{prog}: interrupted", file=sys.stderr)
        if getattr(interrupt, "safety_outcome", ""):
            print(f"{prog}: safety: {interrupt.safety_outcome}", file=sys.stderr)
        return 130
    except BrokenPipeError:  # e.g. ``| head``: the reader left; stop quietly, as SIGPIPE would
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 141
    except (ValueError, OSError) as error:
        message = str(error).splitlines()[0] if str(error) else type(error).__name__
        if isinstance(error, OSError) and error.filename and error.strerror:
            message = f"{error.filename}: {error.strerror}"
        print(f"{prog}: error: {message}", file=sys.stderr)
        if getattr(error, "safety_outcome", ""):
            print(f"{prog}: safety: {error.safety_outcome}", file=sys.stderr)
        return 2
