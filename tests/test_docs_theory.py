"""docs/theory.md maps each thesis equation to the code that implements it and a test:
every row must point at a real object whose source cites the equation, and at a real
test that names the object or the equation."""

from __future__ import annotations

import ast
import importlib
import inspect
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGE = ROOT / "docs" / "theory.md"
_ROW = re.compile(r"^\| (?P<eqs>[0-9][0-9–, ]*) \| .*? \| `(?P<object>[\w.]+)` \| "
                  r"`(?P<file>tests/[\w/]+\.py)::(?P<test>\w+)` \|$", re.M)
_CITATION = re.compile(r"(?<![A-Za-z])eqs?[ _]?(\d+(?:\s*(?:[–-]|,|and)\s*\d+)*)")


def equations(text: str) -> set[int]:
    """The equation numbers of ``"8–11"``, ``"62, 63"``, ``"eqs 62-63 and 70"``."""
    found: set[int] = set()
    for part in re.split(r"\s*(?:,|and)\s*", text.strip()):
        if m := re.fullmatch(r"(\d+)\s*[–-]\s*(\d+)", part):
            found |= set(range(int(m[1]), int(m[2]) + 1))
        elif part.isdigit():
            found.add(int(part))
    return found


def cited(source: str) -> set[int]:
    """Every equation a piece of source cites (``eq 5``, ``eqs 49–58``, ``eq_47``)."""
    return {n for m in _CITATION.finditer(source) for n in equations(m.group(1))}


def resolve(dotted: str):
    parts = dotted.split(".")
    for cut in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:cut]))
        except ModuleNotFoundError:
            continue
        for name in parts[cut:]:
            obj = getattr(obj, name)
        return obj
    raise ImportError(dotted)


def source_of_test(file: str, name: str) -> str:
    path = ROOT / file
    tree = ast.parse(path.read_text(encoding="utf-8"))
    for node in tree.body:
        if isinstance(node, ast.FunctionDef) and node.name == name:
            return ast.get_source_segment(path.read_text(encoding="utf-8"), node) or ""
    raise LookupError(f"{file} has no test {name}")


ROWS = [m.groupdict() for m in _ROW.finditer(PAGE.read_text(encoding="utf-8"))]


def test_the_page_has_the_rows():
    """The table parses (a reformatted page would silently check nothing)."""
    table_rows = [line for line in PAGE.read_text(encoding="utf-8").splitlines()
                  if re.match(r"^\| [0-9]", line)]
    assert len(ROWS) == len(table_rows) >= 30


@pytest.mark.parametrize("row", ROWS, ids=[f"eq {r['eqs']} {r['object']}" for r in ROWS])
def test_each_row_points_at_code_that_cites_it_and_a_test_that_checks_it(row):
    wanted = equations(row["eqs"])
    obj = resolve(row["object"])  # exists
    source = inspect.getsource(obj)
    assert wanted <= cited(source), f"{row['object']} does not cite eq(s) {sorted(wanted - cited(source))}"
    test = source_of_test(row["file"], row["test"])  # exists
    names = {row["object"].rsplit(".", 1)[-1], *getattr(obj, "__all__", ())}
    names_it = any(re.search(rf"\b{re.escape(n)}\b", test) for n in names)
    assert names_it or wanted & cited(test), f"{row['test']} names neither {row['object']} nor eq {row['eqs']}"


def test_the_row_check_fails_on_a_wrong_row():
    assert equations("49–58") == set(range(49, 59)) and equations("62, 63") == {62, 63}
    assert not {13} <= cited(inspect.getsource(resolve("eye_vision.deblur.wiener")))
    with pytest.raises(AttributeError):
        resolve("qcontrol.plant.Plant.no_such_method")
    with pytest.raises(LookupError):
        source_of_test("tests/test_plant.py", "test_no_such_test")
