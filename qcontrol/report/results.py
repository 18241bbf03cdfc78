"""What the demo computed, as one tree of plain JSON data, and the keys that look values up.

The tree (:meth:`ComputedResults.from_folder` reads it from a demo's output folder)::

    scenario/<scenario>/<case>/<method>/<metric>      from <scenario>/metrics.json
                                 .../design_plant/<field>, evaluation_plant/<field>, design_seconds
    vision/<experiment>/<row>/<column>               from vision/<experiment>.json (a table)
    results/<stem>/...                               any results/<stem>.json (added by later work)

A key is a path through the tree, a list: ``[scenario, table13_test1, "ramp 500 ms",
"Algorithm 1", rms_error_deg]``.  In a table a row is selected by its first column's value
(``"step 0->4"``) or by a mapping of column values (``{method: step, "t_stationary ms": 113}``)
that must match exactly one row; a ``*`` in a string matches any text (``"cv2.Stitcher*"``).
A key may also be an operation on keys:
``{subtract: [a, b]}`` (a − b), ``{divide: [a, b]}`` (a / b), ``{improvement: [ours, peer]}``
((peer − ours) / peer) and ``{scale: k, of: a}`` (k · a).
"""

from __future__ import annotations

import fnmatch
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

__all__ = ["ComputedResults", "CounterpartError", "NotRun"]

_OPS = ("subtract", "divide", "improvement")
#: the roots of the tree (a root with nothing computed under it is simply absent)
ROOTS = ("scenario", "vision", "results")


class CounterpartError(ValueError):
    """A thesis figure's key does not resolve in results that were computed."""


class NotRun(Exception):
    """The key's source (a scenario or experiment) was not part of this run."""

    def __init__(self, source: tuple[str, str]) -> None:
        super().__init__("/".join(source))
        self.source = source


def _is_table(node: Any) -> bool:
    return isinstance(node, Mapping) and "columns" in node and "rows" in node


def _same(cell: Any, wanted: Any) -> bool:
    """A table cell matches a selector value: numbers to 1e-9, strings exactly or by a
    ``*`` wildcard (``"cv2.Stitcher*"``)."""
    if isinstance(cell, (int, float)) and isinstance(wanted, (int, float)) and not isinstance(cell, bool):
        return math.isclose(float(cell), float(wanted), rel_tol=1e-9, abs_tol=1e-12)
    if isinstance(cell, str) and isinstance(wanted, str) and "*" in wanted:
        return fnmatch.fnmatchcase(cell, wanted)
    return cell == wanted


def _select_row(table: Mapping, selector: Any, where: str) -> dict:
    columns = list(table["columns"])
    rows = [dict(zip(columns, row, strict=True)) for row in table["rows"]]
    if isinstance(selector, Mapping):
        unknown = [c for c in selector if c not in columns]
        if unknown:
            raise CounterpartError(f"{where}: no column(s) {unknown}; columns: {columns}")
        found = [r for r in rows if all(_same(r[c], v) for c, v in selector.items())]
    else:
        found = [r for r in rows if _same(r[columns[0]], selector)]
    if len(found) != 1:
        labels = sorted({str(r[columns[0]]) for r in rows})
        raise CounterpartError(f"{where}: row {selector!r} matches {len(found)} rows (must match one); "
                               f"first-column values: {labels}")
    return found[0]


@dataclass(frozen=True)
class ComputedResults:
    """The computed tree and its lookups.

    Attributes
    ----------
    tree : mapping
        ``{"scenario": {...}, "vision": {...}, "results": {...}}`` of plain JSON data.

    Examples
    --------
    >>> from qcontrol.report import ComputedResults
    >>> r = ComputedResults({"scenario": {"s": {"0->4": {"step": {"settling_time_ms": 220.0}}}},
    ...                      "vision": {"e": {"columns": ["case", "dB"], "rows": [["a", 1.0], ["b", 4.0]]}}})
    >>> r.resolve(["scenario", "s", "0->4", "step", "settling_time_ms"])
    220.0
    >>> r.resolve({"divide": [["vision", "e", "b", "dB"], ["vision", "e", "a", "dB"]]})
    4.0
    >>> r.resolve(["scenario", "s", "0->8", "step", "settling_time_ms"])
    Traceback (most recent call last):
    ...
    qcontrol.report.results.CounterpartError: scenario/s: no '0->8' (has: 0->4)
    """

    tree: Mapping[str, Any] = field(default_factory=dict)

    @classmethod
    def from_folder(cls, folder: str | Path) -> ComputedResults:
        """Read a demo output folder (``*/metrics.json``, ``vision/*.json``, ``results/*.json``).

        Examples
        --------
        >>> import json, tempfile, pathlib
        >>> from qcontrol.report import ComputedResults
        >>> d = pathlib.Path(tempfile.mkdtemp()); (d / "vision").mkdir()
        >>> _ = (d / "vision" / "e.json").write_text(json.dumps({"columns": ["c"], "rows": [[1]]}))
        >>> ComputedResults.from_folder(d).sources
        [('vision', 'e')]
        """
        folder = Path(folder)
        scenarios: dict[str, Any] = {}
        for path in sorted(folder.glob("*/metrics.json")):
            data = json.loads(path.read_text(encoding="utf-8"))
            cases: dict[str, dict[str, Any]] = {}
            for r in data["results"]:
                entry = dict(r["metrics"])
                entry.update(design_plant=r["design_plant"], evaluation_plant=r["evaluation_plant"],
                             design_seconds=r["design_seconds"], error=r["error"])
                cases.setdefault(r["case"], {})[r["method"]] = entry
            scenarios[data["scenario"]] = cases
        tree: dict[str, Any] = {"scenario": scenarios}
        for root in ("vision", "results"):
            tree[root] = {p.stem: json.loads(p.read_text(encoding="utf-8"))
                          for p in sorted((folder / root).glob("*.json"))}
        return cls(tree)

    @property
    def sources(self) -> list[tuple[str, str]]:
        """``(root, name)`` of every scenario, experiment and result file present."""
        return [(root, name) for root, names in self.tree.items() for name in names]

    def source_of(self, key: Any) -> list[tuple[str, str]]:
        """The ``(root, name)`` sources a key reads.

        Examples
        --------
        >>> from qcontrol.report import ComputedResults
        >>> key = {"subtract": [["scenario", "a", "c", "m", "x"], ["vision", "b", "r", "c"]]}
        >>> ComputedResults().source_of(key)
        [('scenario', 'a'), ('vision', 'b')]
        """
        if isinstance(key, Mapping):
            return [s for k in self._operands(key) for s in self.source_of(k)]
        key = list(key)
        if len(key) < 2:
            raise CounterpartError(f"key {key!r} must start with a root and a name (scenario/vision/results)")
        return [(str(key[0]), str(key[1]))]

    @staticmethod
    def _operands(key: Mapping) -> list[Any]:
        ops = [op for op in _OPS if op in key]
        if "scale" in key or "of" in key:
            if set(key) != {"scale", "of"} or not isinstance(key["scale"], (int, float)):
                raise CounterpartError(f"operation {dict(key)!r} must be {{scale: number, of: key}}")
            return [key["of"]]
        if len(ops) != 1 or len(key) != 1 or not isinstance(key[ops[0]], list) or len(key[ops[0]]) != 2:
            raise CounterpartError(f"operation {dict(key)!r} must be one of {list(_OPS)} with two keys, "
                                   f"or {{scale: number, of: key}}")
        return list(key[ops[0]])

    def resolve(self, key: Any) -> float | None:
        """The value at ``key`` (``None`` where the computation stored no number, e.g. a
        method that failed); :class:`NotRun` if its source is absent, :class:`CounterpartError`
        if the source is present but the key does not resolve.

        Examples
        --------
        >>> from qcontrol.report import ComputedResults
        >>> r = ComputedResults({"vision": {"e": {"columns": ["case", "dB"], "rows": [["a", 2.0]]}}})
        >>> r.resolve({"scale": 10, "of": ["vision", "e", "a", "dB"]})
        20.0
        """
        if isinstance(key, Mapping):
            values = [self.resolve(k) for k in self._operands(key)]
            if any(v is None for v in values):
                return None
            if "scale" in key:
                return float(key["scale"]) * values[0]
            a, b = values
            if "subtract" in key:
                return a - b
            if b == 0:
                return None
            return a / b if "divide" in key else (b - a) / b
        path = list(key)
        (root, name), = self.source_of(path)
        if root not in ROOTS:
            raise CounterpartError(f"key {path!r}: root {root!r} must be one of {list(ROOTS)}")
        if name not in self.tree.get(root, {}):
            raise NotRun((root, name))
        node: Any = self.tree[root][name]
        where = f"{root}/{name}"
        for step in path[2:]:
            if _is_table(node):
                node = _select_row(node, step, where)
            elif isinstance(node, Mapping):
                if step not in node:
                    raise CounterpartError(f"{where}: no {step!r} (has: {', '.join(map(str, node))})")
                node = node[step]
            else:
                raise CounterpartError(f"{where}: {node!r} is a value; the key goes on with {step!r}")
            where += f"/{step}"
        if node is None:
            return None
        if isinstance(node, str) and node in ("inf", "-inf"):
            return float(node)
        if isinstance(node, bool) or not isinstance(node, (int, float)):
            raise CounterpartError(f"{where}: {node!r} is not a number")
        return float(node)
