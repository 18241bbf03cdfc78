"""The README's Python example runs as written (so the front page stays true)."""

from __future__ import annotations

import os
import re
from pathlib import Path

from hypothesis import settings

README = Path(__file__).resolve().parent.parent / "README.md"


def test_readme_python_example_runs():
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(encoding="utf-8"), re.S)
    assert blocks, "the README has a Python example"
    for block in blocks:
        exec(compile(block, "README.md", "exec"), {})  # noqa: S102 - our own documentation


def test_readme_quick_start_is_two_commands():
    text = README.read_text(encoding="utf-8")
    quick = text.split("## Quick start", 1)[1].split("```bash\n", 1)[1].split("```", 1)[0]
    commands = [line.split("#")[0].strip() for line in quick.splitlines() if line.strip()]
    assert commands == ['pip install -e ".[dev]" && qcontrol demo', "pytest"]


def _ci_lines() -> list[str]:
    ci = (README.parent / ".ci" / "run").read_text(encoding="utf-8")
    return [line.split("  #")[0].strip() for line in ci.splitlines()
            if line.strip() and not line.strip().startswith("#")]


def test_ci_runs_the_readme_quick_start():
    """`.ci/run` installs and tests exactly as the README's two commands say."""
    lines = _ci_lines()
    assert 'pip install -e ".[dev]"' in lines and "qcontrol demo" in lines
    assert "pytest" in lines
    assert lines.index('pip install -e ".[dev]"') < lines.index("qcontrol demo") \
        < lines.index("pytest")
    assert "set -euo pipefail" in lines  # a failing command fails CI


def test_ci_runs_the_readme_test_command_then_the_slow_tests():
    """CI runs the README's test command (the default run, which leaves out the slow tests),
    then exactly the tests that run leaves out, deterministically; exit code 5 ("no test
    selected") is the only failure the second step forgives."""
    lines = _ci_lines()
    steps = [line for line in lines if line.startswith("pytest")]
    assert steps == ["pytest", "pytest -m slow || test $? -eq 5"]
    assert lines.index("export CI=true") < lines.index("pytest")  # tests/conftest.py: "ci" profile
    pyproject = (README.parent / "pyproject.toml").read_text(encoding="utf-8")
    assert "addopts = \"--doctest-modules -q --strict-markers -m 'not slow'\"" in pyproject
    assert '"slow: ' in pyproject  # the marker is registered (--strict-markers refuses typos)
    development = README.read_text(encoding="utf-8").split("## Development", 1)[1]
    block = development.split("```bash\n", 1)[1].split("```", 1)[0]
    commands = [line.split("#")[0].strip() for line in block.splitlines()]
    assert {"pytest", "pytest -m slow", ".ci/run"} <= set(commands)


def test_hypothesis_is_derandomised_unless_exploring():
    """The README's claim: `pytest` (and CI) draw the same examples every run."""
    if os.environ.get("HYPOTHESIS_PROFILE") == "explore" and not os.environ.get("CI"):
        assert not settings.default.derandomize and settings.default.max_examples == 1000
    else:
        assert settings.default.derandomize and settings.default.database is None
        assert settings.default.deadline is None and settings.default.print_blob
