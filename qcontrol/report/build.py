"""Thesis vs ours: each published figure beside its computed counterpart, as markdown tables."""

from __future__ import annotations

import math
from dataclasses import dataclass

from qcontrol.report.results import ComputedResults, CounterpartError, NotRun
from qcontrol.report.thesis import Thesis, ThesisFigure

__all__ = ["Comparison", "compare", "comparison_markdown", "headline_markdown"]


def _number(value: float) -> str:
    if math.isinf(value):
        return "inf" if value > 0 else "-inf"
    if value == 0:
        return "0"
    if abs(value) >= 1e4 or abs(value) < 1e-3:
        return f"{value:.3g}"
    return f"{value:.4g}"


@dataclass(frozen=True)
class Comparison:
    """A thesis figure and our value.

    Attributes
    ----------
    figure : ThesisFigure
    ours : float or None
        ``None`` when not computed (see ``status``).
    status : {"computed", "no value", "not run", "full run only"}
        ``"no value"``: the computation ran but stored no number (a method that failed);
        ``"not run"``: the scenario or experiment was not part of this run;
        ``"full run only"``: a case ``--quick`` leaves out.

    Examples
    --------
    >>> from qcontrol.report.build import Comparison
    >>> from qcontrol.report.thesis import Claim, ThesisFigure
    >>> f = ThesisFigure("x", "Table 13", "rms", "deg", Claim.parse(0.0319), [], "hardware")
    >>> Comparison(f, 0.0193, "computed").ratio
    '0.605'
    >>> Comparison(f, None, "not run").ours_text
    'not run'
    """

    figure: ThesisFigure
    ours: float | None
    status: str

    @property
    def ours_text(self) -> str:
        """Our value as shown (or why there is none)."""
        return _number(self.ours) if self.ours is not None else self.status

    @property
    def ratio(self) -> str:
        """ours / thesis for a value; for a range or a bound whether ours satisfies it."""
        claim, ours = self.figure.thesis, self.ours
        if ours is None:
            return "—"
        if claim.kind == "bound":
            return "holds" if claim.holds(ours) else "does not hold"
        if claim.kind == "range":
            if claim.holds(ours):
                return "in range"
            bound = claim.low if ours < claim.low else claim.high
            return f"{ours / bound:.3g} of the {'low' if ours < claim.low else 'high'} end" if bound else "—"
        return f"{ours / claim.low:.3g}" if claim.low != 0 else "—"


def compare(thesis: Thesis, results: ComputedResults, *, quick: bool = False) -> tuple[Comparison, ...]:
    """Every figure of ``thesis`` with its counterpart in ``results`` (``quick``: the results
    of ``qcontrol demo --quick``, where the figures marked ``full_only`` are not computed).

    Raises
    ------
    CounterpartError
        If any figure whose source (scenario or experiment) was computed has no counterpart
        at its key — one message listing every such figure, its reference and what is missing.

    Examples
    --------
    >>> from qcontrol.report import ComputedResults, compare
    >>> from qcontrol.report.thesis import parse_thesis
    >>> thesis = parse_thesis({"version": 1, "sections": [{"id": "s", "title": "S", "figures": [
    ...     {"id": "fig6", "reference": "Fig 6", "quantity": "settling", "unit": "ms", "thesis": 55,
    ...      "ours": ["scenario", "fig", "0->4", "msdsvs", "settling_time_ms"], "why": "simulation"}]}]})
    >>> done = ComputedResults({"scenario": {"fig": {"0->4": {"msdsvs": {"settling_time_ms": 39.0}}}}})
    >>> [(c.ours, c.ratio) for c in compare(thesis, done)]
    [(39.0, '0.709')]
    >>> try:
    ...     compare(thesis, ComputedResults({"scenario": {"fig": {"0->4": {}}}}))
    ... except ValueError as error:
    ...     print(error)
    1 thesis figure(s) have no computed counterpart: fig6 (Fig 6): scenario/fig/0->4: no 'msdsvs' (has: )
    """
    rows, missing = [], []
    for figure in thesis.figures:
        if quick and figure.full_only:
            rows.append(Comparison(figure, None, "full run only"))
            continue
        try:
            value = results.resolve(figure.ours)
            rows.append(Comparison(figure, value, "computed" if value is not None else "no value"))
        except NotRun:
            rows.append(Comparison(figure, None, "not run"))
        except CounterpartError as error:
            missing.append(f"{figure.id} ({figure.reference}): {error}")
    if missing:
        raise CounterpartError(f"{len(missing)} thesis figure(s) have no computed counterpart: "
                               + "; ".join(missing))
    return tuple(rows)


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def headline_markdown(comparisons: tuple[Comparison, ...]) -> str:
    """The headline table: the figures marked ``headline``.

    Examples
    --------
    >>> from qcontrol.report.build import Comparison, headline_markdown
    >>> from qcontrol.report.thesis import Claim, ThesisFigure
    >>> f = ThesisFigure("x", "Table 13, test 2", "RMS error, proposed", "deg", Claim.parse(0.0319), [],
    ...                  "hardware", headline=True)
    >>> print(headline_markdown((Comparison(f, 0.0193, "computed"),)))
    | thesis experiment | quantity | thesis | ours | ours / thesis |
    |---|---|---|---|---|
    | Table 13, test 2 | RMS error, proposed [deg] | 0.0319 | 0.0193 | 0.605 |
    """
    lines = ["| thesis experiment | quantity | thesis | ours | ours / thesis |", "|---|---|---|---|---|"]
    for c in comparisons:
        if c.figure.headline:
            f = c.figure
            lines.append(f"| {_cell(f.reference)} | {_cell(f.quantity)} [{f.unit}] | {f.thesis.text} | "
                         f"{c.ours_text} | {c.ratio} |")
    return "\n".join(lines)


def comparison_markdown(thesis: Thesis, comparisons: tuple[Comparison, ...], *, level: int = 2) -> str:
    """One section per thesis experiment: a table of thesis, ours, ratio and why they differ.

    Examples
    --------
    >>> from qcontrol.report import ComputedResults, compare, comparison_markdown, load_thesis
    >>> thesis = load_thesis()
    >>> text = comparison_markdown(thesis, compare(thesis, ComputedResults({})))
    >>> text.count("| not run |") == len(thesis.figures)
    True
    """
    by_id = {c.figure.id: c for c in comparisons}
    out: list[str] = []
    for section in thesis.sections:
        out += [f"{'#' * level} {section.title}", ""]
        if section.text:
            out += [section.text, ""]
        out += ["| reference | quantity | unit | thesis | ours | ours / thesis | why they differ |",
                "|---|---|---|---|---|---|---|"]
        for figure in section.figures:
            c = by_id[figure.id]
            out.append(f"| {_cell(figure.reference)} | {_cell(figure.quantity)} | {figure.unit} | "
                       f"{figure.thesis.text} | {c.ours_text} | {c.ratio} | {_cell(figure.why)} |")
        out.append("")
    return "\n".join(out)
