"""The shared rules for user-given numbers: one place, so every layer agrees.

* An **integer** is a Python ``int`` or a NumPy integer scalar, never a ``bool``; a float
  is refused even when it is whole (``4.0``), so a half level (``4.5``) can never be
  rounded away silently.
* A **real number** is any ``int``/``float`` or NumPy integer/floating scalar, never a
  ``bool`` or a string (``"0.02"`` is refused: numbers are written as numbers).
* **Seconds** are finite real numbers with a stated lower bound.

Each checker returns the plain Python value (``int``/``float``) and raises ``ValueError``
naming the argument, the rule and the value; the wrong *type* (a string, ``None``) is a
``ValueError`` too, because these values come from files and command lines as often as
from code.

Examples
--------
>>> import numpy as np
>>> from qcontrol.validate import integer, real, seconds
>>> integer("start_level", np.int64(3)), real("band", np.float32(0.5)), seconds("dt", 1)
(3, 0.5, 1.0)
>>> integer("target_level", 4.5)
Traceback (most recent call last):
...
ValueError: target_level=4.5 must be an integer
"""

from __future__ import annotations

import math
import numbers
from typing import Any

import numpy as np

__all__ = ["integer", "is_integer", "is_real", "real", "seconds"]


def is_integer(value: Any) -> bool:
    """A Python or NumPy integer, not a bool.

    Examples
    --------
    >>> import numpy as np
    >>> from qcontrol.validate import is_integer
    >>> is_integer(3), is_integer(np.int8(3)), is_integer(True), is_integer(3.0)
    (True, True, False, False)
    """
    return isinstance(value, numbers.Integral) and not isinstance(value, (bool, np.bool_))


def is_real(value: Any) -> bool:
    """A Python or NumPy real number, not a bool (and not a string).

    Examples
    --------
    >>> import numpy as np
    >>> from qcontrol.validate import is_real
    >>> is_real(0.5), is_real(np.float32(0.5)), is_real(np.int64(2)), is_real("0.5"), is_real(False)
    (True, True, True, False, False)
    """
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


def _bounds_text(minimum: float | None, maximum: float | None, *, open_minimum: bool) -> str:
    low = "" if minimum is None else f"{'>' if open_minimum else '>='} {minimum:g}"
    high = "" if maximum is None else f"<= {maximum:g}"
    return " and ".join(part for part in (low, high) if part)


def integer(name: str, value: Any, *, minimum: int | None = None,
            maximum: int | None = None) -> int:
    """``value`` as a Python ``int`` if it is an integer within the bounds.

    Examples
    --------
    >>> from qcontrol.validate import integer
    >>> integer("pulses", 20, minimum=1)
    20
    >>> integer("pulses", 0, minimum=1)
    Traceback (most recent call last):
    ...
    ValueError: pulses=0 must be an integer >= 1
    """
    bounds = _bounds_text(minimum, maximum, open_minimum=False)
    rule = f"must be an integer{' ' + bounds if bounds else ''}"
    if not is_integer(value):
        raise ValueError(f"{name}={value!r} {rule}")
    value = int(value)
    if (minimum is not None and value < minimum) or (maximum is not None and value > maximum):
        raise ValueError(f"{name}={value!r} {rule}")
    return value


def real(name: str, value: Any, *, minimum: float | None = None, maximum: float | None = None,
         open_minimum: bool = False, unit: str = "") -> float:
    """``value`` as a finite Python ``float`` within the bounds (``open_minimum``: ``>``).

    Examples
    --------
    >>> from qcontrol.validate import real
    >>> real("band", 0.02, minimum=0.0, maximum=1.0, open_minimum=True)
    0.02
    >>> real("band", float("nan"))
    Traceback (most recent call last):
    ...
    ValueError: band=nan must be a finite number
    """
    bounds = _bounds_text(minimum, maximum, open_minimum=open_minimum)
    what = f"a finite number{' of ' + unit if unit else ''}"
    rule = f"must be {what}{' ' + bounds if bounds else ''}"
    if not is_real(value):
        raise ValueError(f"{name}={value!r} {rule}")
    number = float(value)
    below = minimum is not None and (number <= minimum if open_minimum else number < minimum)
    if not math.isfinite(number) or below or (maximum is not None and number > maximum):
        raise ValueError(f"{name}={value!r} {rule}")
    return number


def seconds(name: str, value: Any, *, positive: bool = True, maximum: float | None = None) -> float:
    """A duration or instant in seconds: finite, ``> 0`` (``positive``) or ``>= 0``.

    Examples
    --------
    >>> from qcontrol.validate import seconds
    >>> seconds("min_interval_s", 0, positive=False), seconds("duration_s", 0.36)
    (0.0, 0.36)
    >>> seconds("duration_s", -1)
    Traceback (most recent call last):
    ...
    ValueError: duration_s=-1 must be a finite number of seconds > 0
    """
    return real(name, value, minimum=0.0, maximum=maximum, open_minimum=positive, unit="seconds")
