"""Durations as users write them, and the controller's two timing facts.

The real-time controller of the thesis ticks at 100 kHz (a 10 µs period), and "the
activations of the distributed actuators were switched every 0.9 ms at the fastest"
(§4.1.2).  Users give periods as numbers of seconds or strings (``"10us"``, ``"1ms"``,
``"400kHz"``); these parsers are shared by synthesis (from-rest moves), export and the
hardware layer, so every layer reads a duration the same way.
"""

from __future__ import annotations

import math
import re

__all__ = ["DEFAULT_MIN_INTERVAL_S", "DEFAULT_TICK_S", "MIN_TICK_S", "format_tick", "parse_interval",
           "parse_tick", "shown_seconds"]

#: the thesis controller's tick (100 kHz)
DEFAULT_TICK_S = 10e-6
#: §4.1.2: "activations of the distributed actuators were switched every 0.9 ms at the fastest"
DEFAULT_MIN_INTERVAL_S = 0.9e-3
#: the finest tick of a switching table (1 ns, as a saccade's ``tick_s``)
MIN_TICK_S = 1e-9
_UNITS = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "µs": 1e-6, "μs": 1e-6, "ns": 1e-9}
_HERTZ = {"hz": 1.0, "khz": 1e3, "mhz": 1e6}
_TICK_RE = re.compile(r"^\s*([0-9]*\.?[0-9]+(?:[eE][-+]?[0-9]+)?)\s*([a-zA-Zµμ]*)\s*$")


def parse_tick(text: str | float, *, name: str = "tick") -> float:
    """Tick period in seconds from ``"10us"``, ``"2.5us"``, ``"1ms"``, ``"400kHz"``, ``1e-5``.

    A bare number is seconds; ``Hz``/``kHz``/``MHz`` give a rate, whose period is used.
    ``name`` is the option named in errors (the CLI passes ``"--tick"``).

    Examples
    --------
    >>> from qcontrol.durations import parse_tick
    >>> parse_tick("10us"), parse_tick("2.5us"), parse_tick("1ms"), parse_tick("400kHz")
    (1e-05, 2.5e-06, 0.001, 2.5e-06)
    >>> parse_tick("0ms", name="--tick")
    Traceback (most recent call last):
    ...
    ValueError: --tick='0ms' must be a positive, finite period
    """
    if isinstance(text, (int, float)) and not isinstance(text, bool):
        value = float(text)
    else:
        match = _TICK_RE.match(str(text))
        unit = match.group(2) if match else ""
        if not match or (unit not in _UNITS and unit.lower() not in _HERTZ and unit != ""):
            raise ValueError(
                f"{name}={text!r} must be a duration like '10us', '2.5us', '1ms', '1e-5' (seconds) "
                "or a rate like '100kHz'"
            )
        number = float(match.group(1))
        if unit.lower() in _HERTZ:
            if number <= 0:
                raise ValueError(f"{name}={text!r}: a rate must be > 0")
            value = 1.0 / (number * _HERTZ[unit.lower()])
        else:
            value = number * _UNITS.get(unit, 1.0)
        value = float(f"{value:.12g}")  # 2.5 * 1e-6 -> 2.5e-06 exactly as typed
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"{name}={text!r} must be a positive, finite period")
    return value


def parse_interval(text: str | float | None, *, name: str = "min_interval") -> float:
    """A minimum switching interval in seconds; ``0``, ``"0ms"``, ``"none"``, ``"off"`` and
    ``None`` mean 0 (no check).  Otherwise as :func:`parse_tick`, naming ``name`` in errors.

    Examples
    --------
    >>> from qcontrol.durations import parse_interval
    >>> parse_interval("0.9ms"), parse_interval("0ms"), parse_interval("off"), parse_interval(None)
    (0.0009, 0.0, 0.0, 0.0)
    >>> parse_interval("-1ms", name="--min-interval")
    Traceback (most recent call last):
    ...
    ValueError: --min-interval='-1ms' must be a duration like '10us', '2.5us', '1ms', '1e-5' (seconds)
    or a rate like '100kHz'
    """
    if text is None or (isinstance(text, str) and text.strip().lower() in ("none", "off")):
        return 0.0
    match = _TICK_RE.match(text) if isinstance(text, str) else None
    zero_duration = match is not None and float(match.group(1)) == 0.0 and match.group(2) in (*_UNITS, "")
    if zero_duration or (not isinstance(text, str) and text == 0):
        return 0.0
    return parse_tick(text, name=name)


def format_tick(tick_s: float) -> str:
    """Short human form of a tick period (``1e-05`` -> ``'10us'``).

    Examples
    --------
    >>> from qcontrol.durations import format_tick
    >>> format_tick(1e-05), format_tick(2.5e-06), format_tick(0.001)
    ('10us', '2.5us', '1ms')
    """
    for unit, scale in (("s", 1.0), ("ms", 1e-3), ("us", 1e-6), ("ns", 1e-9)):
        if tick_s >= scale or unit == "ns":
            return f"{tick_s / scale:.6g}{unit}"
    raise AssertionError("unreachable")  # pragma: no cover


def shown_seconds(t: float) -> str:
    """An instant for a message: 12 significant digits, so binary artefacts never show.

    Examples
    --------
    >>> from qcontrol.durations import shown_seconds
    >>> shown_seconds(0.34199999999999997), shown_seconds(0.0), shown_seconds(-1e-3)
    ('0.342', '0.0', '-0.001')
    """
    return repr(float(f"{float(t):.12g}"))
