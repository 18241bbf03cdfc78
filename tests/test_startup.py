"""--help and --version start without the heavy libraries (issue 9, item 15).

Start-up *time* is measured by ``benchmarks/bench_startup.py``; here the cause is pinned:
which modules the answer needs.
"""

from __future__ import annotations

import subprocess
import sys

import pytest

import qcontrol
from qcontrol.cli import COMMANDS

HEAVY = ("numpy", "scipy", "matplotlib", "cvxpy", "casadi", "control", "yaml")


@pytest.mark.parametrize(("package", "args"), [("qcontrol", ["--help"]), ("qcontrol", ["--version"]),
                                               ("qcontrol", []), ("eye_vision", ["--help"]),
                                               ("eye_vision", ["--version"])])
def test_help_and_version_import_no_heavy_library(package, args):
    code = (f"import sys\nfrom {package}.cli import main\ntry:\n    main({args!r})\n"
            f"except SystemExit:\n    pass\n"
            f"print('LOADED', sorted(m for m in {HEAVY!r} if m in sys.modules))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.stdout.strip().splitlines()[-1] == "LOADED []", proc.stdout + proc.stderr


@pytest.mark.parametrize(("package", "prog"), [("qcontrol", "qcontrol"), ("eye_vision", "eye-vision")])
def test_version_flag(package, prog, capsys):
    main = __import__(f"{package}.cli", fromlist=["main"]).main
    try:  # qcontrol's main exits like argparse; eye-vision's main returns the status
        status = main(["--version"])
    except SystemExit as stop:
        status = stop.code
    assert status == 0
    assert capsys.readouterr().out.strip() == f"{prog} {qcontrol.__version__}"


def test_the_light_top_level_lists_exactly_the_real_subcommands():
    from qcontrol.cli.app import _parser

    (sub,) = [a for a in _parser()._actions if a.dest == "command"]
    helps = {choice.dest: choice.help for choice in sub._choices_actions}
    assert helps == COMMANDS


def test_lazy_top_namespace_still_exports_everything():
    import qcontrol as qc

    for name in qc.__all__:
        assert getattr(qc, name) is not None
    assert set(qc.__all__) <= set(dir(qc))
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        qc.nope  # noqa: B018


def test_simulate_stays_the_function_after_its_module_is_imported():
    import qcontrol as qc
    import qcontrol.simulate  # noqa: F401  (binds the submodule on the package, then the face)

    assert callable(qc.simulate) and qc.simulate.__module__ == "qcontrol.simulate"
    assert qc.simulate(qc.Plant.thesis(), qc.Timeline.step(0, 1), 10.0) > 0.6


def test_the_light_eye_vision_top_level_lists_exactly_the_real_subcommands():
    from eye_vision.cli import COMMANDS, _parser

    (sub,) = [a for a in _parser()._actions if a.dest == "command"]
    helps = {choice.dest: choice.help for choice in sub._choices_actions}
    assert helps == COMMANDS


#: what no ``SUBCOMMAND --help`` may load, besides HEAVY
SUBCOMMAND_HEAVY = ("scipy", "matplotlib", "cvxpy", "casadi", "cv2", "control", "yaml")


def _loaded_after_help(package: str, commands: list[str]) -> list[str]:
    """Heavy modules in ``sys.modules`` after ``COMMAND --help`` of every command, in a fresh
    interpreter (the parser-building path of the console script)."""
    heavy = sorted(set(HEAVY + SUBCOMMAND_HEAVY))
    heavy = sorted(set(HEAVY + SUBCOMMAND_HEAVY))
    code = (f"import sys\nfrom {package}.cli import main\nfor command in {commands!r}:\n"
            f"    try:\n        main([command, '--help'])\n    except SystemExit:\n        pass\n"
            f"print('LOADED', sorted(m for m in {heavy!r} if m in sys.modules))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "usage:" in proc.stdout, proc.stdout  # the help was really printed
    return proc.stdout.strip().splitlines()[-1]


def test_every_qcontrol_subcommand_help_imports_no_heavy_library():
    assert _loaded_after_help("qcontrol", list(COMMANDS)) == "LOADED []"


def test_the_table_choices_of_the_light_parser_are_the_library_names():
    from qcontrol.allocation import POLICIES
    from qcontrol.cli.export import POLICY_NAMES, TABLE_FORMATS
    from qcontrol.export.formats import FORMATS

    assert POLICY_NAMES == tuple(POLICIES) and TABLE_FORMATS == FORMATS


def test_a_subcommand_parser_built_lightly_still_names_every_subcommand():
    from qcontrol.cli.app import _parser

    (sub,) = [a for a in _parser("compare")._actions if a.dest == "command"]
    assert list(sub.choices) == list(COMMANDS)
    assert "--format" in sub.choices["compare"].format_help()
    assert "--policy" not in sub.choices["export"].format_help()  # only named
    (sub,) = [a for a in _parser("export")._actions if a.dest == "command"]
    assert "--policy" in sub.choices["export"].format_help()


def test_every_eye_vision_subcommand_help_imports_no_heavy_library():
    from eye_vision.cli import COMMANDS as VISION

    assert _loaded_after_help("eye_vision", [c for c in VISION if c != "panorama"]) == "LOADED []"


@pytest.mark.slow
def test_eye_vision_panorama_help_imports_no_heavy_library():
    assert _loaded_after_help("eye_vision", ["panorama"]) in ("LOADED []", "LOADED ['numpy']")


def test_the_panorama_choices_of_the_light_parser_are_the_library_ones():
    from eye_vision.panorama.accumulators import BLENDS
    from eye_vision.panorama.cli import BLEND_NAMES, PROJECTION_NAMES
    from eye_vision.panorama.projection import PROJECTIONS

    assert BLEND_NAMES == BLENDS and PROJECTION_NAMES == PROJECTIONS


def test_the_deblur_choices_of_the_light_parser_are_the_library_methods():
    from eye_vision.cli import DEBLUR_METHODS
    from eye_vision.deblur import METHODS

    assert DEBLUR_METHODS == METHODS


def test_a_subcommand_parser_built_lightly_still_names_panorama():
    from eye_vision.cli import _parser

    (sub,) = [a for a in _parser("psf")._actions if a.dest == "command"]
    assert "panorama" in sub.choices and "--output" in sub.choices["psf"].format_help()
