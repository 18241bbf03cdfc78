"""The demo's report: the thesis's figures beside ours (``qcontrol demo`` writes it).

=========================  ================================================================
:func:`load_thesis`        the thesis's figures, one data file (``thesis.yaml``)
:class:`ComputedResults`   what the demo computed, one tree; keys look values up
:func:`compare`            each figure with its counterpart (fails if one has none)
:func:`headline_markdown`  the headline table
:func:`comparison_markdown` one table per thesis experiment: thesis, ours, ratio, why
:func:`markdown_to_html`   ``report.html`` from the same markdown
=========================  ================================================================

Adding a row after new work lands: put its result where :class:`ComputedResults` reads it
(a scenario's ``metrics.json``, an experiment's ``vision/<name>.json`` or any
``results/<name>.json``) and add an entry with its key to ``thesis.yaml``.
"""

from qcontrol.report.build import Comparison, compare, comparison_markdown, headline_markdown
from qcontrol.report.html import markdown_to_html
from qcontrol.report.results import ComputedResults, CounterpartError, NotRun
from qcontrol.report.thesis import Claim, Thesis, ThesisFigure, ThesisSection, load_thesis, parse_thesis

__all__ = ["Claim", "Comparison", "ComputedResults", "CounterpartError", "NotRun", "Thesis", "ThesisFigure",
           "ThesisSection", "compare", "comparison_markdown", "headline_markdown", "load_thesis",
           "markdown_to_html", "parse_thesis"]
