"""Every how-to runs as written (issue 14 item 2): the fenced python blocks of each
docs/howto/*.md page run in order, in one namespace, in a fresh folder; the getting-started
scenario runs and prints the table the page shows."""

from __future__ import annotations

import contextlib
import io
import re
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
HOWTO = ROOT / "docs" / "howto"
#: a python block right after this marker is shown but not run; the reason follows it
NOT_RUN = re.compile(r"<!-- howto: not run \((?P<reason>[^)]*)\) -->\n```python\n")
_BLOCK = re.compile(r"^```(?P<lang>\w*)[^\n]*\n(?P<body>.*?)^```\s*$", re.M | re.S)
#: pages whose blocks take over ~1 s together (measured with --durations; the default run
#: keeps the fast ones)
SLOW = {"saccade.md", "pursuit.md", "export-send.md", "deblur.md", "panorama.md", "identify.md"}


def python_blocks(text: str) -> tuple[list[str], list[str]]:
    """``(blocks to run, blocks marked not run)`` of a page, in page order."""
    skipped = {m.end() for m in NOT_RUN.finditer(text)}
    run, held = [], []
    for m in _BLOCK.finditer(text):
        if m.group("lang") != "python":
            continue
        (held if m.start("body") in skipped else run).append(m.group("body"))
    return run, held


PAGES = sorted(HOWTO.glob("*.md"))


def test_the_guides_are_there():
    names = {page.name for page in PAGES}
    assert {"saccade.md", "pursuit.md", "export-send.md", "deblur.md", "panorama.md",
            "identify.md", "index.md"} <= names
    assert SLOW <= names


@pytest.mark.parametrize("page", [pytest.param(p, id=p.name, marks=[pytest.mark.slow] if p.name in SLOW else [])
                                  for p in PAGES if python_blocks(p.read_text(encoding="utf-8"))[0]])
def test_howto_runs_as_written(page, tmp_path, monkeypatch):
    import matplotlib

    matplotlib.use("Agg")
    monkeypatch.chdir(tmp_path)
    namespace: dict = {"__name__": f"howto_{page.stem}"}
    for k, block in enumerate(python_blocks(page.read_text(encoding="utf-8"))[0]):
        with contextlib.redirect_stdout(io.StringIO()):
            exec(compile(block, f"{page.name}[block {k + 1}]", "exec"), namespace)  # noqa: S102


def test_no_guide_holds_a_block_back():
    held = {page.name: python_blocks(page.read_text(encoding="utf-8"))[1] for page in PAGES}
    assert not any(held.values()), f"guides with blocks that do not run: {[n for n, b in held.items() if b]}"


def test_the_not_run_marker_is_recognised():
    text = ("<!-- howto: not run (waits for X) -->\n```python\nraise SystemExit\n```\n\n"
            "```python\nx = 1\n```\n```bash\nls\n```\n")
    assert python_blocks(text) == (["x = 1\n"], ["raise SystemExit\n"])


# ------------------------------------------------------------ getting started
def _getting_started():
    text = (ROOT / "docs" / "getting-started.md").read_text(encoding="utf-8")
    blocks = [(m.group("lang"), m.group("body")) for m in _BLOCK.finditer(text)]
    return [b for lang, b in blocks if lang == "yaml"], [b for lang, b in blocks if lang == "text"]


def test_the_step_by_step_pieces_make_the_whole_file():
    pieces, _ = _getting_started()
    *steps, whole = pieces
    assembled = {k: v for step in steps for k, v in yaml.safe_load(step).items()}
    full = yaml.safe_load(whole)
    full.pop("description")
    assert assembled == full


@pytest.mark.slow
def test_the_first_scenario_prints_the_table_the_page_shows(tmp_path, monkeypatch, capsys):
    from qcontrol.cli import main

    pieces, outputs = _getting_started()
    monkeypatch.chdir(tmp_path)
    Path("first.yaml").write_text(pieces[-1], encoding="utf-8")
    assert main(["compare", "first.yaml", "--quiet"]) == 0
    printed = capsys.readouterr().out
    assert outputs[-1].strip() in printed, printed


def test_every_complete_scenario_shown_in_a_guide_is_valid():
    from qcontrol.scenario import parse_scenario

    pages = [*PAGES, ROOT / "docs" / "getting-started.md"]
    checked = 0
    for page in pages:
        for m in _BLOCK.finditer(page.read_text(encoding="utf-8")):
            data = yaml.safe_load(m.group("body")) if m.group("lang") == "yaml" else None
            if isinstance(data, dict) and {"version", "plant", "task", "methods"} <= set(data):
                parse_scenario(m.group("body"), source=page.name)
                checked += 1
    assert checked >= 2
