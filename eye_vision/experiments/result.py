"""The result of one experiment (a table, images, notes) and its writer (PNGs + markdown)."""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType

import numpy as np

__all__ = ["ExperimentResult", "write_result"]


def _cell(value) -> str:
    if isinstance(value, float):
        if math.isinf(value):
            return "inf"
        if math.isnan(value):
            return "n/a"
        return f"{value:.4g}" if abs(value) < 1e4 else f"{value:.0f}"
    return str(value)


@dataclass(frozen=True)
class ExperimentResult:
    """Tables and images of one experiment.

    Attributes
    ----------
    name : str
        Short identifier (file stem of the written table).
    title : str
        What the experiment reproduces (thesis figure / section).
    setup : str
        One paragraph: plant, camera, command, exposure, scene, noise.
    columns : tuple of str
        Table header.
    rows : tuple of tuple
        Table rows (numbers or strings), one per case.
    images : mapping of str -> ndarray
        uint8 pictures to write as ``<name>_<key>.png`` (stored read-only).
    notes : tuple of str
        Findings and caveats, one sentence each.

    Examples
    --------
    >>> from eye_vision.experiments import ExperimentResult
    >>> r = ExperimentResult("demo", "Demo", "none", ("case", "psnr dB"), (("blurry", 21.5),))
    >>> print(r.to_markdown().splitlines()[-1])
    | blurry | 21.5 |
    """

    name: str
    title: str
    setup: str
    columns: tuple[str, ...]
    rows: tuple[tuple, ...]
    images: Mapping[str, np.ndarray] = field(default_factory=dict)
    notes: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        columns = tuple(self.columns)
        rows = tuple(tuple(row) for row in self.rows)
        for i, row in enumerate(rows):
            if len(row) != len(columns):
                raise ValueError(f"rows[{i}] has {len(row)} cells; the table has {len(columns)} columns")
        frozen = {}
        for key, image in self.images.items():
            array = np.array(image)          # a private copy, read-only
            array.setflags(write=False)
            frozen[str(key)] = array
        object.__setattr__(self, "columns", columns)
        object.__setattr__(self, "rows", rows)
        object.__setattr__(self, "images", MappingProxyType(frozen))
        object.__setattr__(self, "notes", tuple(self.notes))

    def column(self, name: str) -> list:
        """The values of one column, in row order.

        Examples
        --------
        >>> from eye_vision.experiments import ExperimentResult
        >>> ExperimentResult("d", "D", "", ("case", "dB"), (("a", 1.0), ("b", 2.0))).column("dB")
        [1.0, 2.0]
        """
        index = self.columns.index(name)
        return [row[index] for row in self.rows]

    def to_dict(self) -> dict:
        """JSON-ready data: name, title, setup, columns, rows (NaN as ``None``, infinity as
        ``"inf"``), notes, image keys.

        This is what :func:`write_result` stores as ``<name>.json``; the demo report looks
        values up in it (see :mod:`qcontrol.report`).

        Examples
        --------
        >>> from eye_vision.experiments import ExperimentResult
        >>> ExperimentResult("d", "D", "", ("case", "dB"), (("a", float("nan")),)).to_dict()["rows"]
        [['a', None]]
        """
        def plain(value):
            if isinstance(value, (bool, np.bool_)):
                return bool(value)
            if isinstance(value, (int, np.integer)):
                return int(value)
            if isinstance(value, (float, np.floating)):
                if math.isinf(value):          # JSON has no infinity
                    return "inf" if value > 0 else "-inf"
                return None if math.isnan(value) else float(value)
            return str(value)

        return {"name": self.name, "title": self.title, "setup": self.setup, "columns": list(self.columns),
                "rows": [[plain(v) for v in row] for row in self.rows], "notes": list(self.notes),
                "images": list(self.images)}

    def to_markdown(self) -> str:
        """The experiment as a markdown section (title, setup, table, notes, image list).

        Examples
        --------
        >>> from eye_vision.experiments import ExperimentResult
        >>> r = ExperimentResult("d", "Demo", "Setup.", ("x",), ((float("inf"),),), notes=("n",))
        >>> print(r.to_markdown())
        ## Demo
        <BLANKLINE>
        Setup.
        <BLANKLINE>
        | x |
        |---|
        | inf |
        <BLANKLINE>
        - n
        """
        lines = [f"## {self.title}", "", self.setup, "",
                 "| " + " | ".join(self.columns) + " |",
                 "|" + "|".join("---" for _ in self.columns) + "|"]
        lines += ["| " + " | ".join(_cell(v) for v in row) + " |" for row in self.rows]
        if self.notes:
            lines += [""] + [f"- {note}" for note in self.notes]
        if self.images:
            lines += ["", "Images: " + ", ".join(f"`{self.name}_{key}.png`" for key in self.images)]
        return "\n".join(lines)


def write_result(result: ExperimentResult, out_dir: str | os.PathLike) -> list[Path]:
    """Write ``<name>.md``, ``<name>.json`` (:meth:`ExperimentResult.to_dict`) and one PNG per
    image into ``out_dir`` (which must exist).

    Examples
    --------
    >>> import numpy as np, tempfile, pathlib
    >>> from eye_vision.experiments import ExperimentResult, write_result
    >>> r = ExperimentResult("demo", "Demo", "none", ("a",), ((1,),), {"dot": np.zeros((2, 2), np.uint8)})
    >>> with tempfile.TemporaryDirectory() as d:
    ...     [p.name for p in write_result(r, d)]
    ['demo_dot.png', 'demo.md', 'demo.json']
    """
    from eye_vision.image_files import _atomic, write_image

    out = Path(out_dir)
    if not out.is_dir():
        raise ValueError(f"out_dir={str(out)!r} must be an existing directory")
    paths = [write_image(out / f"{result.name}_{key}.png", image) for key, image in result.images.items()]
    table = out / f"{result.name}.md"
    text = result.to_markdown() + "\n"
    _atomic(table, lambda tmp: Path(tmp).write_text(text, encoding="utf-8"))   # the umask's mode
    data = out / f"{result.name}.json"
    payload = json.dumps(result.to_dict(), indent=1, allow_nan=False) + "\n"
    _atomic(data, lambda tmp: Path(tmp).write_text(payload, encoding="utf-8"))
    return [*paths, table, data]
