"""The report as one HTML page: the same markdown, rendered by Python-Markdown.

The demo's sections are markdown written by the scenario and experiment results
(pipe tables, lists, inline code, relative image links); Python-Markdown's ``tables``
extension renders exactly that subset, so the HTML cannot drift from ``report.md``.
Images stay relative links, so the output folder is self-contained.
"""

from __future__ import annotations

import html

__all__ = ["markdown_to_html"]

_STYLE = """
body { font-family: system-ui, sans-serif; max-width: 1200px; margin: 2em auto; padding: 0 1em;
       line-height: 1.45; color: #222; }
table { border-collapse: collapse; margin: 0.8em 0; font-size: 0.9em; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.5em; vertical-align: top; }
th { background: #f0f0f0; }
tr:nth-child(even) td { background: #fafafa; }
code { background: #f4f4f4; padding: 0 0.2em; }
img { max-width: 32%; margin: 0.2em; border: 1px solid #ddd; vertical-align: top; }
img.wide { max-width: 100%; }
h1 { border-bottom: 2px solid #444; } h2 { border-bottom: 1px solid #aaa; margin-top: 2em; }
"""


def markdown_to_html(text: str, *, title: str) -> str:
    """A standalone HTML document (inline style sheet, no scripts) from markdown ``text``.

    Examples
    --------
    >>> from qcontrol.report import markdown_to_html
    >>> page = markdown_to_html("# R\\n\\n| a | b |\\n|---|---|\\n| 1 | 2 |\\n", title="R & D")
    >>> "<td>1</td>" in page, "<title>R &amp; D</title>" in page
    (True, True)
    """
    try:
        import markdown
    except ImportError as error:  # pragma: no cover - a declared dependency
        raise ImportError("the HTML report needs the 'markdown' package: pip install markdown") from error
    body = markdown.markdown(text, extensions=["tables"], output_format="html")
    return ("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
            f"<title>{html.escape(title)}</title>\n<style>{_STYLE}</style>\n</head>\n<body>\n"
            f"{body}\n</body>\n</html>\n")
