"""The generated reference pages: every command-line flag, and the scenario reference.

The command-line reference walks the real argparse parsers of ``qcontrol`` and
``eye-vision`` (every subcommand, every argument: flags, value, default, help), so it
lists exactly what the programs accept.  The scenario tables come from
:mod:`qcontrol.scenario.reference`.

``python -m qcontrol.cli.reference`` rewrites the generated sections (between
``<!-- generated: NAME -->`` and ``<!-- end generated -->``) of ``docs/cli.md`` and
``docs/scenarios.md``; ``--check`` only compares them and exits 1 if they are stale.

Examples
--------
>>> from qcontrol.cli.reference import commands
>>> [(prog, name) for prog, name, _ in commands()][:2]
[('qcontrol', 'simulate'), ('qcontrol', 'design')]
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

__all__ = ["PAGES", "cli_markdown", "commands", "main", "pages"]

#: the documentation pages holding generated sections, relative to the docs folder
PAGES = ("cli.md", "scenarios.md")


def _subcommands(parser: argparse.ArgumentParser) -> dict[str, tuple[str, argparse.ArgumentParser]]:
    """``{name: (help, parser)}`` of a parser's subcommands."""
    for action in parser._actions:  # argparse keeps its subparsers here
        if isinstance(action, argparse._SubParsersAction):
            helps = {choice.dest: choice.help or "" for choice in action._choices_actions}
            return {name: (helps.get(name, ""), sub) for name, sub in action.choices.items()}
    return {}


def commands() -> list[tuple[str, str, argparse.ArgumentParser]]:
    """Every ``(program, subcommand, parser)`` of ``qcontrol`` and ``eye-vision``.

    Examples
    --------
    >>> from qcontrol.cli.reference import commands
    >>> sorted({prog for prog, _, _ in commands()})   # sorted: a set's order follows the string hash seed
    ['eye-vision', 'qcontrol']
    """
    from eye_vision.cli import _parser as vision_parser
    from qcontrol.cli.app import _parser as qcontrol_parser

    found = []
    for prog, parser in (("qcontrol", qcontrol_parser()), ("eye-vision", vision_parser())):
        found += [(prog, name, sub) for name, (_, sub) in _subcommands(parser).items()]
    return found


def _value(action: argparse.Action) -> str:
    if action.nargs == 0:
        return ""
    if action.choices is not None:
        return "{" + ",".join(map(str, action.choices)) + "}"
    if not action.option_strings:
        return "" if action.nargs is None else "..." if action.nargs in ("+", "*") else ""
    metavar = action.metavar or action.dest.upper()
    if isinstance(metavar, tuple):
        return " ".join(metavar)
    if action.nargs in ("+", "*"):
        return f"{metavar} ..."
    if isinstance(action.nargs, int) and action.nargs > 1:
        return " ".join([metavar] * action.nargs)
    return str(metavar)


def _row(action: argparse.Action) -> str:
    names = ", ".join(f"`{s}`" for s in action.option_strings) or f"`{action.dest}` (positional)"
    default = action.default
    shown = ("" if default in (None, False, argparse.SUPPRESS) or action.nargs == 0
             else f"`{default}`")
    if action.required and action.option_strings:
        shown = "required"
    text = argparse.HelpFormatter("prog")._expand_help(action) if action.help else ""  # %% -> %
    text = text.replace("|", "\\|").replace("\n", " ")
    value = _value(action).replace("|", "\\|")
    return f"| {names} | {f'`{value}`' if value else ''} | {shown} | {text} |"


def cli_markdown() -> str:
    """The reference of every subcommand's arguments (markdown).

    Examples
    --------
    >>> from qcontrol.cli.reference import cli_markdown
    >>> "### `qcontrol compare`" in cli_markdown() and "`--strict`" in cli_markdown()
    True
    """
    from eye_vision.cli import COMMANDS as VISION_COMMANDS
    from qcontrol.cli import COMMANDS

    helps = {"qcontrol": COMMANDS, "eye-vision": VISION_COMMANDS}
    parts = []
    for prog, name, parser in commands():
        rows = [_row(a) for a in parser._actions if not isinstance(a, argparse._HelpAction)]
        head = f"### `{prog} {name}`\n\n{helps[prog][name]}.\n\n"
        table = ["| argument | value | default | meaning |", "|---|---|---|---|", *rows]
        parts.append(head + ("\n".join(table) if rows else "No arguments."))
    parts.append("Every command also takes `-h`/`--help`; `qcontrol --version` and "
                 "`eye-vision --version` print the version.")
    return "\n\n".join(parts)


def pages(docs: Path) -> dict[Path, tuple[str, str]]:
    """``{page: (committed text, regenerated text)}`` for the pages of :data:`PAGES`.

    Examples
    --------
    >>> from pathlib import Path
    >>> from qcontrol.cli.reference import pages
    >>> docs = Path(__file__).resolve().parents[2] / "docs"
    >>> all(old == new for old, new in pages(docs).values()) if docs.is_dir() else True
    True
    """
    from qcontrol.scenario.reference import generated_sections, replace_section, sections

    fresh = {**sections(), "cli": cli_markdown()}
    result = {}
    for name in PAGES:
        path = docs / name
        old = path.read_text(encoding="utf-8")
        new = old
        for section in generated_sections(old):
            if section not in fresh:
                raise ValueError(f"{path}: unknown generated section {section!r}; known: "
                                 f"{', '.join(sorted(fresh))}")
            new = replace_section(new, section, fresh[section])
        result[path] = (old, new)
    return result


def main(argv: Sequence[str] | None = None) -> int:
    """Regenerate (or, with ``--check``, compare) the generated documentation sections.

    Examples
    --------
    >>> from pathlib import Path
    >>> from qcontrol.cli.reference import main
    >>> main(["--docs", "no-such-folder", "--check"])
    2
    """
    from qcontrol.cli.support import run_command

    parser = argparse.ArgumentParser(prog="python -m qcontrol.cli.reference",
                                     description="Regenerate the generated sections of the docs.")
    parser.add_argument("--docs", default="docs", help="the documentation folder (default: docs)")
    parser.add_argument("--check", action="store_true",
                        help="only compare; exit 1 if a generated section is stale")

    def run(args: argparse.Namespace) -> int:
        docs = Path(args.docs)
        if not docs.is_dir():
            raise ValueError(f"--docs {docs}: not a folder")
        stale = 0
        for path, (old, new) in pages(docs).items():
            if old == new:
                continue
            stale += 1
            if args.check:
                print(f"{path}: generated sections are stale", file=sys.stderr)
            else:
                path.write_text(new, encoding="utf-8")
                print(f"wrote {path}")
        return 1 if args.check and stale else 0

    parser.set_defaults(run=run)
    return run_command("python -m qcontrol.cli.reference", parser, argv)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
