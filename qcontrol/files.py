"""Output files written whole: through a partial file beside the target, renamed over it.

An interrupted run (Ctrl-C, a full disk, an error half-way through a writer) then leaves
either the previous file or none, never a truncated one (issue 9, item 10).
"""

from __future__ import annotations

import os
import stat
from collections.abc import Callable
from pathlib import Path

__all__ = ["write_whole"]


def write_whole(path: str | os.PathLike, write: Callable[[Path], object]) -> Path:
    """Call ``write(partial)`` to write ``.<name>.partial<suffix>`` beside ``path``, then
    rename it over ``path`` (atomic on one file system); on any exception, including
    ``KeyboardInterrupt``, the partial file is removed and the exception propagates.

    A new file gets the mode the umask gives; a replaced one keeps its mode.  The
    partial file keeps ``path``'s suffix, so writers that pick a format from it
    (``Figure.savefig``, ``numpy.savetxt``) write the same format.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from qcontrol.files import write_whole
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> write_whole(folder / "a.txt", lambda p: p.write_text("done")).read_text()
    'done'
    >>> def broken(p):
    ...     p.write_text("half")
    ...     raise KeyboardInterrupt
    >>> try:
    ...     write_whole(folder / "b.txt", broken)
    ... except KeyboardInterrupt:
    ...     pass
    >>> sorted(p.name for p in folder.iterdir())
    ['a.txt']
    """
    target = Path(path)
    partial = target.with_name(f".{target.name}.partial{target.suffix}")
    try:
        write(partial)
        if target.is_file():  # keep the replaced file's mode, as writing it in place would
            os.chmod(partial, stat.S_IMODE(target.stat().st_mode))
        os.replace(partial, target)
    except BaseException:
        partial.unlink(missing_ok=True)
        raise
    return target
