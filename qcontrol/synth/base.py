"""The small protocol every synthesis method follows: plant + task -> command.

A :class:`Method` is a stateless strategy: a name, the task kinds it solves, the options
it accepts (each an :class:`Option` with type, default and allowed values, so scenarios
and the CLI validate them generically), and a pure ``design(plant, task, options)``
function returning a :class:`~qcontrol.Timeline` (or, for reference shapers that binary
units cannot realise, another :class:`~qcontrol.simulate.Command`, flagged
``implementable=False``).

Tasks are small frozen records: :class:`SaccadeTask`, :class:`PursuitTask`,
:class:`ScanTask`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

from qcontrol.plant import Plant
from qcontrol.profiles import Profile
from qcontrol.simulate import Command
from qcontrol.timeline import Exposure

__all__ = ["Method", "Option", "PursuitTask", "SaccadeTask", "ScanTask", "Task"]


@dataclass(frozen=True)
class SaccadeTask:
    """Point-to-point move from ``start_level`` to ``target_level`` starting at t = 0.

    ``exposures`` are camera frames to evaluate (e.g. 30 fps frames after the command).

    Examples
    --------
    >>> from qcontrol import Exposure
    >>> from qcontrol.synth.base import SaccadeTask
    >>> task = SaccadeTask(0, 4, exposures=[Exposure(0.05, 0.06, "frame 1")])
    >>> task.kind, task.label, task.exposures[0].label
    ('saccade', '0->4', 'frame 1')
    """

    start_level: int
    target_level: int
    exposures: tuple[Exposure, ...] = ()
    kind: str = field(default="saccade", init=False)

    def __post_init__(self) -> None:
        for name in ("start_level", "target_level"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int):
                raise ValueError(f"{name}={value!r} must be an integer level")
        object.__setattr__(self, "exposures", tuple(self.exposures))

    @property
    def label(self) -> str:
        return f"{self.start_level}->{self.target_level}"


@dataclass(frozen=True)
class PursuitTask:
    """Track ``profile`` (degrees above the start level) for ``duration`` seconds.

    ``exposure`` is the window in which tracking matters (default: the whole duration);
    the RMS error is evaluated there.  ``pulses`` is the test condition's number of
    pulse primitives (Table 13), used by pulse-based methods unless their own ``pulses``
    option overrides it.

    Examples
    --------
    >>> from qcontrol.profiles import Profile
    >>> from qcontrol.synth.base import PursuitTask
    >>> task = PursuitTask(Profile.named("ramp", duration=0.36), 0.36, pulses=20)
    >>> task.kind, task.label, (task.window.start, task.window.end)
    ('pursuit', 'ramp 360 ms', (0.0, 0.36))
    """

    profile: Profile
    duration: float
    start_level: int = 0
    target_level: int = 1
    exposure: Exposure | None = None
    pulses: int | None = None
    kind: str = field(default="pursuit", init=False)

    def __post_init__(self) -> None:
        if not (isinstance(self.duration, (int, float)) and math.isfinite(self.duration)
                and self.duration > 0):
            raise ValueError(f"duration={self.duration!r} must be a positive number of seconds")
        if abs(self.profile.duration - self.duration) > 1e-12:
            raise ValueError(
                f"the profile lasts {self.profile.duration} s but the task's duration is "
                f"{self.duration} s"
            )
        for name in ("start_level", "target_level"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int):
                raise ValueError(f"{name}={value!r} must be an integer level")
        if self.pulses is not None and (
            isinstance(self.pulses, bool) or not isinstance(self.pulses, int) or self.pulses < 1
        ):
            raise ValueError(f"pulses={self.pulses!r} must be a positive integer")
        if self.exposure is not None and (
            self.exposure.start < 0 or self.exposure.end > self.duration + 1e-12
        ):
            raise ValueError(
                f"exposure [{self.exposure.start}, {self.exposure.end}] s must lie within the "
                f"tracking duration [0, {self.duration}] s"
            )

    @property
    def window(self) -> Exposure:
        return self.exposure if self.exposure is not None else Exposure(0.0, self.duration)

    @property
    def label(self) -> str:
        return f"{self.profile.shape} {self.duration * 1e3:g} ms"


@dataclass(frozen=True)
class ScanTask:
    """Visit ``levels`` in turn, exposing a frame at each (Fig 54's scan timeline).

    Frame ``j`` is exposed for ``exposure_s``; the move to the next level starts when the
    exposure ends and lasts ``move_time_s`` before the next exposure opens.

    Examples
    --------
    >>> from qcontrol.synth.base import ScanTask
    >>> scan = ScanTask((0, 4, 8), exposure_s=0.033, move_time_s=0.06)
    >>> scan.label, scan.move_starts, [e.label for e in scan.exposures]
    ('scan 0-4-8', (0.033, 0.126), ['frame 0', 'frame 1', 'frame 2'])
    """

    levels: tuple[int, ...]
    exposure_s: float
    move_time_s: float
    kind: str = field(default="scan", init=False)

    def __post_init__(self) -> None:
        levels = tuple(self.levels)
        if len(levels) < 2 or any(isinstance(v, bool) or not isinstance(v, int) for v in levels):
            raise ValueError(f"levels={self.levels!r} must list at least two integer levels")
        if any(a == b for a, b in zip(levels, levels[1:], strict=False)):
            raise ValueError(f"levels={levels!r}: consecutive levels must differ")
        object.__setattr__(self, "levels", levels)
        for name in ("exposure_s", "move_time_s"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"{name}={value!r} must be a positive number of seconds")

    @property
    def label(self) -> str:
        return "scan " + "-".join(str(level) for level in self.levels)

    @property
    def move_starts(self) -> tuple[float, ...]:
        """Start time of each move (one fewer than ``levels``)."""
        period = self.exposure_s + self.move_time_s
        return tuple(self.exposure_s + j * period for j in range(len(self.levels) - 1))

    @property
    def exposures(self) -> tuple[Exposure, ...]:
        period = self.exposure_s + self.move_time_s
        return tuple(
            Exposure(j * period, j * period + self.exposure_s, f"frame {j}")
            for j in range(len(self.levels))
        )


Task = SaccadeTask | PursuitTask | ScanTask


@dataclass(frozen=True)
class Option:
    """One option of a method: name, accepted type(s), default, allowed values.

    Examples
    --------
    >>> from qcontrol.synth.base import Option
    >>> Option("objective", str, "min_switches", choices=("min_switches", "min_time")).check(
    ...     "min_time", where="methods[0]")
    'min_time'
    """

    name: str
    kind: type | tuple[type, ...]
    default: Any
    description: str = ""
    choices: tuple[Any, ...] = ()
    minimum: float | None = None
    maximum: float | None = None
    optional: bool = False  # None allowed

    def check(self, value: Any, *, where: str) -> Any:
        """Return ``value`` validated (ints accepted for floats), or raise naming it.

        Examples
        --------
        >>> from qcontrol.synth.base import Option
        >>> tick = Option("tick_s", float, None, minimum=0.0, optional=True)
        >>> tick.check(1, where="methods[0]"), tick.check(None, where="methods[0]")   # int -> float
        (1.0, None)
        >>> tick.check(-1e-5, where="methods[0]")
        Traceback (most recent call last):
        ...
        ValueError: methods[0].tick_s: -1e-05 must be >= 0.0
        """
        if value is None and self.optional:
            return None
        kinds = self.kind if isinstance(self.kind, tuple) else (self.kind,)
        if float in kinds and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if isinstance(value, bool) and bool not in kinds:
            ok = False
        else:
            ok = isinstance(value, kinds)
        if not ok:
            names = " or ".join(k.__name__ for k in kinds)
            raise ValueError(f"{where}.{self.name}: {value!r} must be {names}")
        if self.choices and value not in self.choices:
            allowed = ", ".join(repr(c) for c in self.choices)
            raise ValueError(f"{where}.{self.name}: {value!r} is not allowed; choose one of {allowed}")
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            if isinstance(value, float) and not math.isfinite(value):
                raise ValueError(f"{where}.{self.name}: {value!r} must be finite")
            if self.minimum is not None and value < self.minimum:
                raise ValueError(f"{where}.{self.name}: {value!r} must be >= {self.minimum}")
            if self.maximum is not None and value > self.maximum:
                raise ValueError(f"{where}.{self.name}: {value!r} must be <= {self.maximum}")
        return value


@dataclass(frozen=True)
class Method:
    """A synthesis strategy registered for scenarios and the CLI.

    Attributes
    ----------
    name : str
        Registry key (``step``, ``msdsvs``, ``pursuit``, ...).
    summary : str
        One line for ``qcontrol methods``.
    tasks : frozenset of str
        Task kinds it designs directly (``saccade`` methods also serve ``scan`` tasks,
        composed move by move).
    design : callable
        ``design(plant, task, options) -> Command``; pure.
    options : tuple of Option
        Accepted options with defaults.
    implementable : bool
        False for reference commands binary units cannot produce (continuous shapers).
    model : str
        Which plant model the method designs on (shown in reports).
    """

    name: str
    summary: str
    tasks: frozenset[str]
    design: Callable[[Plant, Task, Mapping[str, Any]], Command]
    options: tuple[Option, ...] = ()
    implementable: bool = True
    model: str = "the scenario plant"

    def resolve_options(self, given: Mapping[str, Any], *, where: str) -> Mapping[str, Any]:
        """Defaults filled in, unknown names refused, values validated.

        Examples
        --------
        >>> from qcontrol.synth import get_method
        >>> opts = get_method("msdsvs").resolve_options({"objective": "min_time"}, where="methods[0]")
        >>> opts["objective"], opts["levels"], opts["min_interval_s"]   # given, then defaults
        ('min_time', 'bounded', 0.0)
        >>> get_method("step").resolve_options({"objective": "min_time"}, where="methods[0]")
        Traceback (most recent call last):
        ...
        ValueError: methods[0]: unknown option(s) objective for method 'step'; allowed: none
        """
        known = {option.name: option for option in self.options}
        unknown = sorted(set(given) - set(known))
        if unknown:
            allowed = ", ".join(sorted(known)) or "none"
            raise ValueError(
                f"{where}: unknown option(s) {', '.join(unknown)} for method {self.name!r}; "
                f"allowed: {allowed}"
            )
        resolved = {
            name: option.check(given[name], where=where) if name in given else option.default
            for name, option in known.items()
        }
        return MappingProxyType(resolved)

    def __call__(self, plant: Plant, task: Task, **options: Any) -> Command:
        """Design with keyword options (validated like a scenario's).

        Examples
        --------
        >>> import qcontrol as qc
        >>> from qcontrol.synth import get_method
        >>> from qcontrol.synth.base import SaccadeTask
        >>> get_method("step")(qc.Plant.thesis(), SaccadeTask(0, 4)).deltas.tolist()
        [4]
        """
        if task.kind not in self.tasks:
            raise ValueError(
                f"method {self.name!r} designs {', '.join(sorted(self.tasks))} tasks, "
                f"not {task.kind!r}"
            )
        return self.design(plant, task, self.resolve_options(options, where=self.name))
