"""Package attributes imported on first use (PEP 562), for packages whose modules are heavy.

A package lists its public names and the module each comes from; importing one submodule
(as the CLI's argument parsers do) then does not load the others, or the libraries behind
them.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from typing import Any

__all__ = ["lazy_names"]


def lazy_names(package: str, public: Mapping[str, str],
               namespace: dict[str, Any]) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """``(__getattr__, __dir__)`` for ``package``: ``public`` maps each name to its module;
    a name is imported on first use and then kept in ``namespace`` (the package's
    ``globals()``), so later look-ups are plain attribute reads.

    Examples
    --------
    >>> from qcontrol.lazy import lazy_names
    >>> space = {"__all__": ["sqrt"]}
    >>> getattr_, dir_ = lazy_names("demo", {"sqrt": "math"}, space)
    >>> getattr_("sqrt")(9.0), "sqrt" in space, dir_()
    (3.0, True, ['__all__', 'sqrt'])
    >>> getattr_("cbrt")
    Traceback (most recent call last):
    ...
    AttributeError: module 'demo' has no attribute 'cbrt'
    """

    def __getattr__(name: str) -> Any:
        if name in public:
            value = getattr(importlib.import_module(public[name]), name)
            namespace[name] = value
            return value
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    def __dir__() -> list[str]:
        return sorted(set(namespace) | set(namespace.get("__all__", ())))

    return __getattr__, __dir__
