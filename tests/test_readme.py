"""The README's Python example runs as written (so the front page stays true)."""

from __future__ import annotations

import re
from pathlib import Path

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


def test_ci_runs_the_readme_quick_start():
    """`.ci/run` installs and tests exactly as the README's two commands say."""
    ci = (README.parent / ".ci" / "run").read_text(encoding="utf-8")
    lines = [line.strip() for line in ci.splitlines() if not line.strip().startswith("#")]
    assert 'pip install -e ".[dev]"' in lines and "qcontrol demo" in lines
    assert "pytest" in lines
    assert lines.index('pip install -e ".[dev]"') < lines.index("qcontrol demo") \
        < lines.index("pytest")
    assert "set -euo pipefail" in lines  # a failing command fails CI
