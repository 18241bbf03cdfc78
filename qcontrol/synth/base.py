"""The small protocol every synthesis method follows: plant + task -> command.

A :class:`Method` is a stateless strategy: a name, the task kinds it solves, the options
it accepts (each an :class:`Option` with type, default and allowed values, so scenarios
and the CLI validate them generically), and a pure ``design(plant, task, options)``
function returning a :class:`~qcontrol.Timeline` (or, for reference shapers that binary
units cannot realise, another :class:`~qcontrol.simulate.Command`, flagged
``implementable=False``).

Tasks are small frozen records: :class:`SaccadeTask`, :class:`PursuitTask`,
:class:`ScanTask`.

Naming rule: a registry entry is a :class:`Method` object (``METHOD`` / ``METHODS`` of its
module) whose ``design`` function is private (``_design``); the user functions are
``qc.saccade`` / ``qc.pursuit`` / ``qc.pwm_*`` (a Timeline) and ``qc.design_saccade`` /
``qc.design_pursuit`` (a result object with the design's facts), with keyword-only options.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

from qcontrol.plant import Plant
from qcontrol.profiles import Profile
from qcontrol.simulate import Command
from qcontrol.synth.options import Option, Options
from qcontrol.timeline import Exposure
from qcontrol.validate import integer, seconds


class SolverError(ValueError):
    """A numerical solver (Clarabel, IPOPT) did not reach an optimum.

    The message names the problem, the task, the solver and its status; ``solver`` and
    ``status`` are kept for scripts.  One class for every solver path of :mod:`qcontrol.synth`
    (the pursuit limit, the MPC peer, the CasADi designs), a ``ValueError`` like every other
    refusal of a task.

    Examples
    --------
    >>> from qcontrol.synth.base import SolverError
    >>> error = SolverError("pursuit limit for 'ramp 500 ms': CLARABEL stopped with status "
    ...                     "MaxIterations (no optimum)", solver="CLARABEL", status="MaxIterations")
    >>> isinstance(error, ValueError), error.solver, error.status
    (True, 'CLARABEL', 'MaxIterations')
    """

    def __init__(self, message: str, *, solver: str, status: str) -> None:
        super().__init__(message)
        self.solver, self.status = solver, status


__all__ = ["Method", "Option", "PursuitTask", "SaccadeTask", "ScanTask", "Task"]  # Option: re-exported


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
            object.__setattr__(self, name, integer(name, getattr(self, name)))
        object.__setattr__(self, "exposures", tuple(self.exposures))

    @property
    def label(self) -> str:
        return f"{self.start_level}->{self.target_level}"


#: bounds of a pursuit task's sizes, checked before any work (a thesis pursuit lasts < 1 s
#: with 20 pulses): a day-long duration would need ~10^10 error samples, a billion pulses
#: as many primitives
MAX_PURSUIT_DURATION_S = 60.0
MAX_PULSES = 100_000
#: bounds of a scan's and a saccade's frame sizes (the thesis scans 5 levels at 30 fps):
#: a scan's span, levels x (exposure + move), stays below the timeline's 1e6 s
MAX_SCAN_LEVELS = 1_000
MAX_SCAN_DWELL_S = 60.0
MAX_FRAMES = 10_000
MAX_FRAME_RATE_HZ = 100_000.0  # the controller's 10 us tick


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
        object.__setattr__(self, "duration", seconds("duration", self.duration,
                                                     maximum=MAX_PURSUIT_DURATION_S))
        if abs(self.profile.duration - self.duration) > 1e-12:
            raise ValueError(
                f"the profile lasts {self.profile.duration} s but the task's duration is "
                f"{self.duration} s"
            )
        for name in ("start_level", "target_level"):
            object.__setattr__(self, name, integer(name, getattr(self, name)))
        step = self.target_level - self.start_level
        if abs(step) != 1:  # every pursuit method tracks within one increment: refuse up front
            raise ValueError(
                f"target_level - start_level = {step} must be +1 or -1: pursuit tracks within "
                "one level increment (§6.2, eq 47)"
            )
        if self.pulses is not None:
            object.__setattr__(self, "pulses", integer("pulses", self.pulses, minimum=1,
                                                       maximum=MAX_PULSES))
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
        if len(levels) > MAX_SCAN_LEVELS:
            raise ValueError(f"levels lists {len(levels):,} levels, over the limit of "
                             f"{MAX_SCAN_LEVELS:,}; split the scan into several")
        if len(levels) < 2:
            raise ValueError(f"levels={self.levels!r} must list at least two integer levels")
        levels = tuple(integer(f"levels[{i}]", v) for i, v in enumerate(levels))
        if any(a == b for a, b in zip(levels, levels[1:], strict=False)):
            raise ValueError(f"levels={levels!r}: consecutive levels must differ")
        object.__setattr__(self, "levels", levels)
        for name in ("exposure_s", "move_time_s"):
            object.__setattr__(self, name, seconds(name, getattr(self, name),
                                                   maximum=MAX_SCAN_DWELL_S))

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
        ``design(plant, task, options) -> Command``; pure; ``options`` is an instance of
        ``options_type``.
    options_type : type of Options or None
        The method's options, declared once (:mod:`qcontrol.synth.options`); ``None`` for
        a method without options.
    implementable : bool
        False for reference commands binary units cannot produce (continuous shapers).
    model : str
        Which plant model the method designs on (shown in reports).
    evaluation_aware : bool
        True for a method that also optimises on the evaluation plant: scenarios call
        ``design(plant, task, options, evaluation_plant=...)``.
    """

    name: str
    summary: str
    tasks: frozenset[str]
    design: Callable[[Plant, Task, Any], Command]
    options_type: type[Options] | None = None
    implementable: bool = True
    model: str = "the scenario plant"
    evaluation_aware: bool = False

    @property
    def options(self) -> tuple[Option, ...]:
        """The accepted options with their defaults (from :attr:`options_type`)."""
        return self.options_type.declared() if self.options_type is not None else ()

    def resolve_options(self, given: Mapping[str, Any], *, where: str) -> Mapping[str, Any]:
        """The method's options object: defaults filled in, unknown names refused, values
        validated (an empty mapping for a method without options).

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
        if self.options_type is None:
            if given:
                raise ValueError(f"{where}: unknown option(s) {', '.join(sorted(map(str, given)))} "
                                 f"for method {self.name!r}; allowed: none")
            return MappingProxyType({})
        try:
            return self.options_type.resolve(given, where=where)
        except ValueError as error:
            message = str(error)
            if "unknown option(s)" in message:
                head, allowed = message.split("; allowed: ", 1)
                raise ValueError(f"{head} for method {self.name!r}; allowed: {allowed}") from None
            raise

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
