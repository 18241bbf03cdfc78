"""The thesis's published figures, as data: :func:`load_thesis` reads ``thesis.yaml``.

Every number the demo report sets beside ours lives in that one file (packaged with
``qcontrol``), each with its table/figure reference, quantity, unit and the key of the
computed counterpart (see :mod:`qcontrol.report.results` for the key syntax).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

__all__ = ["Claim", "ThesisFigure", "ThesisSection", "load_thesis", "parse_thesis"]

_FIGURE_KEYS = {"id", "reference", "quantity", "unit", "thesis", "ours", "why", "headline", "full_only"}
_SECTION_KEYS = {"id", "title", "figures", "text"}
_CLAIM = re.compile(r"^\s*(<=|>=|<|>)\s*(-?[0-9.eE+-]+)\s*$")


@dataclass(frozen=True)
class Claim:
    """The thesis's side of a row: a value, a range ``[low, high]`` or a bound (``"> 1"``).

    Attributes
    ----------
    low, high : float
        Equal for a single value; a bound leaves one side infinite.
    strict : bool
        ``<`` / ``>`` rather than ``<=`` / ``>=`` (bounds only).
    kind : {"value", "range", "bound"}

    Examples
    --------
    >>> from qcontrol.report.thesis import Claim
    >>> Claim.parse(55).text, Claim.parse([55, 65]).text, Claim.parse("> 1").text
    ('55', '55–65', '> 1')
    >>> Claim.parse("> 1").holds(3.0), Claim.parse([55, 65]).holds(70.0)
    (True, False)
    """

    low: float
    high: float
    kind: str
    strict: bool = False

    @classmethod
    def parse(cls, value: Any) -> Claim:
        """A claim from YAML: a number, ``[low, high]`` or a string ``"< x"``, ``">= x"``, …

        Examples
        --------
        >>> from qcontrol.report.thesis import Claim
        >>> Claim.parse("<= 0.5")
        Claim(low=-inf, high=0.5, kind='bound', strict=False)
        """
        if isinstance(value, bool):
            raise TypeError(f"thesis value {value!r} must be a number, [low, high] or a bound like '> 1'")
        if isinstance(value, (int, float)):
            if not math.isfinite(value):
                raise ValueError(f"thesis value {value!r} must be finite")
            return cls(float(value), float(value), "value")
        if isinstance(value, list) and len(value) == 2 and all(
                isinstance(v, (int, float)) and not isinstance(v, bool) for v in value):
            low, high = map(float, value)
            if not low <= high:
                raise ValueError(f"thesis range {value!r} must be [low, high] with low <= high")
            return cls(low, high, "range")
        if isinstance(value, str) and (match := _CLAIM.match(value)):
            op, number = match.group(1), float(match.group(2))
            strict = op in ("<", ">")
            return (cls(number, math.inf, "bound", strict) if op.startswith(">")
                    else cls(-math.inf, number, "bound", strict))
        raise ValueError(f"thesis value {value!r} must be a number, [low, high] or a bound like '> 1'")

    @property
    def text(self) -> str:
        """How the thesis column shows it."""
        if self.kind == "value":
            return f"{self.low:g}"
        if self.kind == "range":
            return f"{self.low:g}–{self.high:g}"
        if math.isinf(self.high):
            return f"{'>' if self.strict else '>='} {self.low:g}"
        return f"{'<' if self.strict else '<='} {self.high:g}"

    def holds(self, value: float) -> bool:
        """Whether ``value`` satisfies a range or bound (a single value: equality).

        Examples
        --------
        >>> from qcontrol.report.thesis import Claim
        >>> Claim.parse("<= 55").holds(39.0), Claim.parse(0.19).holds(0.19)
        (True, True)
        """
        if self.strict:
            return self.low < value if math.isinf(self.high) else value < self.high
        return self.low <= value <= self.high


@dataclass(frozen=True)
class ThesisFigure:
    """One published figure and where our counterpart is.

    Attributes
    ----------
    id : str
        Unique, stable identifier (``table13_test1_proposed``).
    reference : str
        Where the thesis states it (``"Table 13, test 1"``).
    quantity, unit : str
        What is compared, and its unit (ours is in the same unit).
    thesis : Claim
        The published value, range or bound.
    ours : tuple or dict
        Key of the computed counterpart (:func:`qcontrol.report.results.resolve`).
    why : str
        One line on why the two differ (simulation vs hardware, model, exposure).
    headline : bool
        Also shown in the report's headline table.
    full_only : bool
        Computed by the full demo only (``--quick`` leaves its case out).

    Examples
    --------
    >>> from qcontrol.report import load_thesis
    >>> figure = load_thesis().figure("table13_test1_proposed")
    >>> figure.reference, figure.thesis.text, figure.unit
    ('Table 13, test 1', '0.0259', 'deg')
    """

    id: str
    reference: str
    quantity: str
    unit: str
    thesis: Claim
    ours: Any
    why: str
    headline: bool = False
    full_only: bool = False


@dataclass(frozen=True)
class ThesisSection:
    """A thesis experiment: a title, an optional paragraph and its figures.

    Examples
    --------
    >>> from qcontrol.report import load_thesis
    >>> load_thesis().sections[0].title
    'Saccade-like motion vs step (Figs 6-7, Table 1)'
    """

    id: str
    title: str
    figures: tuple[ThesisFigure, ...]
    text: str = ""


@dataclass(frozen=True)
class Thesis:
    """Every section of the thesis data file.

    Examples
    --------
    >>> from qcontrol.report import load_thesis
    >>> thesis = load_thesis()
    >>> len(thesis.figures) == sum(len(s.figures) for s in thesis.sections)
    True
    """

    sections: tuple[ThesisSection, ...]
    source: str = ""

    @property
    def figures(self) -> tuple[ThesisFigure, ...]:
        """All figures, in file order."""
        return tuple(f for s in self.sections for f in s.figures)

    def figure(self, figure_id: str) -> ThesisFigure:
        """The figure with this id (``KeyError`` naming the known ids otherwise)."""
        for f in self.figures:
            if f.id == figure_id:
                return f
        raise KeyError(f"no thesis figure {figure_id!r}; known: {', '.join(f.id for f in self.figures)}")


def _check_keys(where: str, data: Any, allowed: set[str], required: set[str]) -> None:
    if not isinstance(data, dict):
        raise ValueError(f"{where}: must be a mapping, got {type(data).__name__}")
    unknown = sorted(set(data) - allowed)
    if unknown:
        raise ValueError(f"{where}: unknown key(s) {unknown}; allowed: {sorted(allowed)}")
    missing = sorted(required - set(data))
    if missing:
        raise ValueError(f"{where}: missing key(s) {missing}")


def parse_thesis(data: Any, *, source: str = "<data>") -> Thesis:
    """Validate the parsed YAML of a thesis data file (``version: 1``, ``sections: [...]``).

    Examples
    --------
    >>> from qcontrol.report.thesis import parse_thesis
    >>> t = parse_thesis({"version": 1, "sections": [{"id": "s", "title": "S", "figures": [
    ...     {"id": "f", "reference": "Fig 1", "quantity": "q", "unit": "ms", "thesis": 55,
    ...      "ours": ["scenario", "x", "0->4", "step", "settling_time_ms"], "why": "model"}]}]})
    >>> t.figure("f").ours
    ('scenario', 'x', '0->4', 'step', 'settling_time_ms')
    >>> parse_thesis({"version": 2, "sections": []})
    Traceback (most recent call last):
    ...
    ValueError: <data>: version 2 is not supported (this reader knows version 1)
    """
    _check_keys(source, data, {"version", "sections"}, {"version", "sections"})
    if data["version"] != 1:
        raise ValueError(f"{source}: version {data['version']!r} is not supported "
                         "(this reader knows version 1)")
    seen: set[str] = set()
    sections = []
    for i, s in enumerate(data["sections"] or []):
        where = f"{source}: sections[{i}]"
        _check_keys(where, s, _SECTION_KEYS, {"id", "title", "figures"})
        figures = []
        for j, f in enumerate(s["figures"] or []):
            at = f"{where}.figures[{j}]"
            _check_keys(at, f, _FIGURE_KEYS, _FIGURE_KEYS - {"headline", "full_only"})
            if f["id"] in seen:
                raise ValueError(f"{at}: id {f['id']!r} is used twice")
            seen.add(f["id"])
            try:
                claim = Claim.parse(f["thesis"])
            except (TypeError, ValueError) as error:
                raise ValueError(f"{at} ({f['id']}): {error}") from None
            ours = f["ours"]
            if isinstance(ours, list):
                ours = tuple(dict(e) if isinstance(e, dict) else e for e in ours)
            elif not isinstance(ours, dict):
                raise ValueError(f"{at} ({f['id']}): ours={ours!r} must be a key path (list) or an "
                                 f"operation mapping")
            figures.append(ThesisFigure(str(f["id"]), str(f["reference"]), str(f["quantity"]),
                                        str(f["unit"]), claim, ours, str(f["why"]).strip(),
                                        bool(f.get("headline", False)), bool(f.get("full_only", False))))
        sections.append(ThesisSection(str(s["id"]), str(s["title"]), tuple(figures),
                                      str(s.get("text", "")).strip()))
    return Thesis(tuple(sections), source)


def load_thesis(path: str | Path | None = None) -> Thesis:
    """Read a thesis data file (default: the packaged ``qcontrol/report/thesis.yaml``).

    Examples
    --------
    >>> from qcontrol.report import load_thesis
    >>> any(f.headline for f in load_thesis().figures)
    True
    """
    import yaml

    if path is None:
        text = resources.files("qcontrol.report").joinpath("thesis.yaml").read_text(encoding="utf-8")
        source = "qcontrol/report/thesis.yaml"
    else:
        text, source = Path(path).read_text(encoding="utf-8"), str(path)
    return parse_thesis(yaml.safe_load(text), source=source)
