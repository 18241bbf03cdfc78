"""The Sphinx site's structure (issue 14 item 2), checked without building it (.ci/run
builds it with warnings as errors): every page is in a toctree, the API reference lists
every public object of both package faces, and the docs extra is installed by dev."""

from __future__ import annotations

import re
import tomllib
import types
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"


def _toctree_entries(page: Path) -> set[Path]:
    text = page.read_text(encoding="utf-8")
    entries = set()
    for block in re.findall(r"```\{toctree\}\n(.*?)```", text, re.S):
        for line in block.splitlines():
            line = line.strip()
            if line and not line.startswith(":"):
                entries.add((page.parent / line).resolve())
    return entries


def test_every_page_is_in_a_toctree():
    pages = {p.resolve() for p in DOCS.rglob("*.md")} | {p.resolve() for p in DOCS.rglob("*.rst")}
    pages = {p for p in pages if "generated" not in p.parts and p != (DOCS / "index.md").resolve()}
    listed = {entry for page in DOCS.rglob("*.md") for entry in _toctree_entries(page)}
    missing = sorted(str(p.relative_to(DOCS)) for p in pages if p.with_suffix("") not in listed)
    assert not missing, f"pages in no toctree (Sphinx would warn): {missing}"


@pytest.mark.parametrize("package", ["qcontrol", "eye_vision"])
def test_the_api_reference_lists_every_public_object(package):
    face = __import__(package)
    page = (DOCS / "api" / f"{package}.rst").read_text(encoding="utf-8")
    listed = set(re.findall(r"^   ([\w.]+)$", page, re.M))
    wanted = set()
    for name in face.__all__:
        value = getattr(face, name)
        if isinstance(value, types.ModuleType):
            wanted.add(f"{package}.{name}")
        elif callable(value):
            wanted.add(name)
    assert wanted <= listed, f"missing from docs/api/{package}.rst: {sorted(wanted - listed)}"


def test_the_docs_extra_is_part_of_dev_and_ci_builds_with_warnings_as_errors():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    extras = project["optional-dependencies"]
    names = {re.split(r"[<>=\[ ]", req)[0].lower() for req in extras["docs"]}
    assert {"sphinx", "myst-parser", "numpydoc"} <= names
    assert "qcontrol[docs]" in extras["dev"]
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    assert re.search(r"sphinx-build -W .*-b html docs ", ci)
