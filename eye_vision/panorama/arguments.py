"""Checks of :func:`~eye_vision.stitch`'s options, run before any work: each bad value is a
one-line ``ValueError``/``TypeError`` naming the argument, the rule and the value."""

from __future__ import annotations

import numbers
from collections.abc import Sequence

import numpy as np

from qcontrol import validate
from qcontrol.simulate import Command
from qcontrol.timeline import Exposure

__all__ = ["band_values", "check_command", "check_exposures", "check_fraction", "check_progress"]


def check_command(timeline: object) -> Command:
    """``timeline`` if it is a command (a :class:`qcontrol.Timeline`, or anything with
    ``times``, ``deltas`` and ``initial_level``), else ``TypeError``.

    Examples
    --------
    >>> from eye_vision.panorama.arguments import check_command
    >>> check_command([0, 1])
    Traceback (most recent call last):
    ...
    TypeError: timeline=[0, 1] must be a qcontrol.Timeline or another Command; got list
    """
    if not isinstance(timeline, Command):
        raise TypeError(f"timeline={timeline!r:.60} must be a qcontrol.Timeline or another Command; "
                        f"got {type(timeline).__name__}")
    return timeline


def check_exposures(exposures: object) -> list[Exposure]:
    """``exposures`` as :class:`qcontrol.timeline.Exposure` windows: each an ``Exposure`` or
    a ``(start, end)`` pair of seconds.

    Examples
    --------
    >>> from eye_vision.panorama.arguments import check_exposures
    >>> check_exposures([(0.0, 0.01)])[0].end
    0.01
    >>> check_exposures([0.01])
    Traceback (most recent call last):
    ...
    TypeError: exposures[0]=0.01 must be an Exposure or a (start, end) pair of seconds
    """
    if isinstance(exposures, (str, bytes)) or not isinstance(exposures, (Sequence, np.ndarray)):
        raise TypeError(f"exposures={exposures!r:.60} must be a sequence of (start, end) windows, "
                        f"one per frame")
    windows = []
    for i, window in enumerate(exposures):
        if isinstance(window, Exposure):
            windows.append(window)
            continue
        if isinstance(window, (str, bytes)) or not isinstance(window, (Sequence, np.ndarray)) \
                or len(window) != 2:
            raise TypeError(f"exposures[{i}]={window!r:.60} must be an Exposure or a (start, end) "
                            f"pair of seconds")
        try:
            windows.append(Exposure(*window))
        except (TypeError, ValueError) as error:
            raise ValueError(f"exposures[{i}]: {error}") from None
    return windows


def check_fraction(name: str, value: object) -> float:
    """``value`` as a float in [0, 1] (a fraction of a frame).

    Examples
    --------
    >>> from eye_vision.panorama.arguments import check_fraction
    >>> check_fraction("min_overlap", -1)
    Traceback (most recent call last):
    ...
    ValueError: min_overlap=-1 must be a finite number >= 0 and <= 1
    """
    return validate.real(name, value, minimum=0.0, maximum=1.0)


def check_progress(progress: object) -> None:
    """``progress`` must be ``None`` or callable as ``progress(done, total)``.

    Examples
    --------
    >>> from eye_vision.panorama.arguments import check_progress
    >>> check_progress(3)
    Traceback (most recent call last):
    ...
    TypeError: progress=3 must be None or a callable progress(done, total); got int
    """
    if progress is not None and not callable(progress):
        raise TypeError(f"progress={progress!r:.60} must be None or a callable progress(done, "
                        f"total); got {type(progress).__name__}")


def band_values(band_deg: object, n_frames: int) -> tuple[float, ...]:
    """``band_deg`` (one value, or one per frame) as ``n_frames`` non-negative degrees.

    Examples
    --------
    >>> from eye_vision.panorama.arguments import band_values
    >>> band_values(0.5, 2), band_values([0.0, 1], 2)
    ((0.5, 0.5), (0.0, 1.0))
    >>> band_values([1.0, 2.0, 3.0], 2)
    Traceback (most recent call last):
    ...
    ValueError: band_deg has 3 values for 2 frames: give one, or one per frame
    """
    if isinstance(band_deg, numbers.Real) and not isinstance(band_deg, (bool, np.bool_)):
        values = [band_deg] * n_frames
    elif isinstance(band_deg, (Sequence, np.ndarray)) and not isinstance(band_deg, (str, bytes)):
        values = list(np.ravel(np.asarray(band_deg, dtype=object)))
        if len(values) != n_frames:
            raise ValueError(f"band_deg has {len(values)} values for {n_frames} frames: give one, "
                             f"or one per frame")
    else:
        raise TypeError(f"band_deg={band_deg!r:.60} must be degrees: a number, or one per frame")
    return tuple(validate.real(f"band_deg[{i}]" if not isinstance(band_deg, numbers.Real) else "band_deg",
                               value, minimum=0.0, unit="degrees")
                 for i, value in enumerate(values))
