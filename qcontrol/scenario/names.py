"""File names of scenario outputs: a label's normalised form, and labels that would clash."""

from __future__ import annotations

import re
from collections.abc import Sequence

__all__ = ["clash", "slug"]


def slug(text: str) -> str:
    """File-name-safe form of a label.

    Examples
    --------
    >>> slug("0->4 / MSDSVS (bounded)")
    '0-4_msdsvs_bounded'
    """
    cleaned = re.sub(r"[^a-z0-9-]+", "_", text.lower().replace("->", "-")).strip("_")
    return cleaned or "case"


def clash(labels: Sequence[str]) -> tuple[str, str, str] | None:
    """The first two labels that give the same file name, and that name (else ``None``).

    Examples
    --------
    >>> clash(["A B", "step", "a_b"])
    ('A B', 'a_b', 'a_b')
    >>> clash(["step", "msdsvs"]) is None
    True
    """
    seen: dict[str, str] = {}
    for label in labels:
        name = slug(label)
        if name in seen:
            return seen[name], label, name
        seen[name] = label
    return None
