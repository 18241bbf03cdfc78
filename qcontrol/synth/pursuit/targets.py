"""What a pursuit command must do: the task, the desired motion and its targets.

Shared by Algorithm 1 (:mod:`qcontrol.synth.pursuit.tracking`) and the PWM baselines
(:mod:`qcontrol.synth.pwm`):

* :func:`make_task` turns the public keyword form (profile callable or shape name,
  duration, levels, pulses, exposure) into a validated :class:`PursuitTask`, and
  :func:`profile_from_spec` builds a scenario's profile by the same sizing rule (a
  level is :func:`level_step_deg`, an omitted size one level toward the target);
* :func:`desired_motion` gives the desired motion in the *normalised level coordinate*
  of one increment (0 at ``Θ_k``, 1 at ``Θ_k+1``), with the lag compensation
  ``θ_des = θ_d + τ θ̇_d`` of eq 42 when asked;
* :func:`on_grid` gives the periodic ON instants of eq 45 and the target instants of eq 48.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from qcontrol.plant import Plant, require_plant
from qcontrol.profiles import SHAPES, Profile
from qcontrol.synth.base import PursuitTask
from qcontrol.timeline import Exposure

__all__ = [
    "renamed_duration",
    "RANGE_SLACK",
    "SETTLE_LEVELS",
    "DesiredMotion",
    "check_control_frequency",
    "check_within_increment",
    "desired_motion",
    "increment",
    "level_step_deg",
    "make_task",
    "on_grid",
    "profile_from_spec",
    "settle_side",
    "task_pulses",
]

ProfileLike = Profile | Callable[[np.ndarray], np.ndarray] | str


def renamed_duration(duration_s: float | None, duration: float | None, *, where: str,
                     stacklevel: int = 3) -> float | None:
    """``duration_s``, or the deprecated ``duration`` keyword (with a ``DeprecationWarning``).

    Durations carry their unit in the name everywhere (``duration_s`` in YAML and the API);
    ``duration=`` keeps working for one release.

    Examples
    --------
    >>> import warnings
    >>> from qcontrol.synth.pursuit.targets import renamed_duration
    >>> renamed_duration(0.36, None, where="pursuit")
    0.36
    >>> with warnings.catch_warnings(record=True) as caught:
    ...     warnings.simplefilter("always")
    ...     value = renamed_duration(None, 0.36, where="pursuit")
    >>> value, caught[0].category.__name__
    (0.36, 'DeprecationWarning')
    """
    if duration is None:
        return duration_s
    if duration_s is not None:
        raise TypeError(f"{where}() got both duration_s and its deprecated alias duration")
    warnings.warn(f"{where}(duration=...) is deprecated; use duration_s=... (seconds)",
                  DeprecationWarning, stacklevel=stacklevel)
    return duration


def make_task(
    plant: Plant,
    profile: ProfileLike,
    *,
    duration_s: float | None = None,
    duration: float | None = None,
    start_level: int = 0,
    target_level: int = 1,
    pulses: int | None = None,
    exposure: Exposure | tuple[float, float] | None = None,
    amplitude: float | None = None,
    velocity: float | None = None,
    units: str | None = None,
) -> PursuitTask:
    """A :class:`PursuitTask` from the keyword form of :func:`qcontrol.pursuit`.

    Parameters
    ----------
    plant : Plant
        Supplies Ψ (degrees per level) to convert a named shape given in levels.
    profile : Profile, callable or str
        A :class:`~qcontrol.profiles.Profile`; a callable ``t [s] -> degrees above the
        start level`` on ``[0, duration]`` (vectorised, or scalar: it is then applied
        element by element); or a shape name of :data:`qcontrol.profiles.SHAPES`
        (``ramp``, ``half_triangle``, ...).
    duration_s : float, optional
        Length of the desired motion in seconds (required unless ``profile`` is a
        Profile, whose duration is used).  ``duration`` is its deprecated alias.
    start_level, target_level : int
        The increment ``Θ_k -> Θ_k+1`` (they must differ by one level).
    pulses : int, optional
        Number of pulse primitives ``m`` over ``duration``.
    exposure : Exposure or (start, end), optional
        Image-acquisition window (default: the whole duration).
    amplitude : float, optional
        For a named shape other than ``constant_velocity``: its peak (a ramp's final)
        displacement in ``units``, *signed* like every profile (above the start level):
        positive moves up, so a downward increment needs a negative amplitude.  Default:
        one level toward ``target_level``.  The motion must stay within the increment
        (``0 < amplitude ≤ 1`` level toward the target, with a slack of
        :data:`RANGE_SLACK`), see :func:`check_within_increment`.
    velocity : float, optional
        For ``constant_velocity``: the signed speed in ``units`` per second (default one
        level over ``duration`` toward ``target_level``).
    units : {"levels", "degrees"}, optional
        Units of ``amplitude`` / ``velocity`` (default levels: one level is the angle
        between ``start_level`` and ``target_level``, Ψ for the linear map of eq 36 or
        the step of a measured level table).

    Raises
    ------
    ValueError
        ``amplitude``, ``velocity`` or ``units`` given with a profile that is not a shape
        name (they would be ignored), ``amplitude`` for ``constant_velocity`` or
        ``velocity`` for another shape, an unknown shape, no duration.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.synth.pursuit.targets import make_task
    >>> task = make_task(qc.Plant.thesis(), "half_sine", duration_s=0.407, pulses=20)
    >>> task.profile.shape, round(float(task.profile(0.2035)), 4), task.pulses
    ('half_sine', 0.6407, 20)
    >>> down = make_task(qc.Plant.thesis(), "ramp", duration_s=0.3, start_level=1,
    ...                  target_level=0, amplitude=-0.5)
    >>> round(float(down.profile(0.3)), 5)  # half a level toward level 0
    -0.32035
    """
    require_plant(plant)
    duration = renamed_duration(duration_s, duration, where="make_task")
    if isinstance(profile, Profile):
        if duration is not None and abs(duration - profile.duration) > 1e-12:
            raise ValueError(f"duration_s={duration!r} differs from the profile's duration "
                             f"{profile.duration!r} s")
        duration = profile.duration
    if duration is None:
        raise ValueError("duration_s=None: give the desired motion's duration in seconds")
    if not isinstance(profile, str):
        given = {name: value for name, value in
                 (("amplitude", amplitude), ("velocity", velocity), ("units", units))
                 if value is not None}
        if given:
            raise ValueError(
                f"{', '.join(f'{k}={v!r}' for k, v in given.items())} only apply to a named "
                "shape; a Profile or callable already gives the motion in degrees above the "
                "start level")
    if isinstance(profile, str):
        if profile not in SHAPES:
            raise ValueError(f"{profile=} is not one of {', '.join(SHAPES)}")
        profile = Profile.named(profile, duration=duration, amplitude=amplitude,
                                velocity=velocity, units="levels" if units is None else units,
                                degrees_per_level=level_step_deg(plant, start_level, target_level),
                                direction=1 if target_level >= start_level else -1)
    elif not isinstance(profile, Profile):
        profile = Profile.from_callable(profile, duration=duration)
    if exposure is not None and not isinstance(exposure, Exposure):
        exposure = Exposure(*exposure)
    return PursuitTask(profile, float(duration), int(start_level), int(target_level),
                       exposure, pulses)


def level_step_deg(plant: Plant, start_level: int, target_level: int) -> float:
    """Degrees of one level of the increment ``start_level -> target_level``.

    The unit a named shape's ``amplitude`` / ``velocity`` in levels refers to, for the
    Python API (:func:`make_task`) and scenarios (:func:`profile_from_spec`) alike: Ψ for
    the linear map of eq 36, the step of a measured level table (``level_angles_deg``,
    Fig 71) otherwise.  An increment of several levels (refused later by the methods)
    gives the mean step; ``start_level == target_level`` gives the step above it.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.synth.pursuit.targets import level_step_deg
    >>> level_step_deg(qc.Plant.thesis(), 1, 0)
    0.6407
    >>> angles = [0.0, 0.833] + [0.833 + 0.6 * k for k in range(1, 16)]
    >>> table = qc.Plant.thesis().replace(level_angles_deg=angles)
    >>> round(level_step_deg(table, 0, 1), 4), round(level_step_deg(table, 2, 1), 4)
    (0.833, 0.6)
    """
    if target_level == start_level:
        target_level = start_level + (1 if start_level < plant.max_level else -1)
    span = float(plant.angle_of_level(target_level) - plant.angle_of_level(start_level))
    return abs(span) / abs(target_level - start_level)


def profile_from_spec(plant: Plant, spec: object, *, duration: float, start_level: int,
                      target_level: int, where: str = "profile") -> Profile:
    """A scenario's ``profile`` mapping, sized like :func:`qcontrol.pursuit` sizes a shape.

    :meth:`Profile.from_spec` with one level = :func:`level_step_deg` of this increment
    and an omitted ``amplitude`` / ``velocity`` meaning one level toward
    ``target_level`` — the same rule as :func:`make_task`, so a scenario and the Python
    call with the same numbers give the same profile.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.synth.pursuit.targets import make_task, profile_from_spec
    >>> p = qc.Plant.thesis()
    >>> levels = dict(start_level=1, target_level=0)
    >>> down = profile_from_spec(p, {"shape": "half_sine"}, duration=0.4, **levels)
    >>> down.describe() == make_task(p, "half_sine", duration_s=0.4, **levels).profile.describe()
    True
    >>> down.describe()
    'half_sine, -0.6407 deg over 400 ms'
    """
    return Profile.from_spec(spec, duration=duration,  # type: ignore[arg-type]
                             degrees_per_level=level_step_deg(plant, start_level, target_level),
                             direction=1 if target_level >= start_level else -1, where=where)


def increment(task: PursuitTask) -> int:
    """Direction ``+1`` / ``−1`` of the one-level increment ``Θ_k -> Θ_k+1``.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.synth.pursuit.targets import increment, make_task
    >>> increment(make_task(qc.Plant.thesis(), "ramp", duration_s=0.3, start_level=3,
    ...                     target_level=2))
    -1
    """
    step = task.target_level - task.start_level
    if abs(step) != 1:
        raise ValueError(
            f"target_level - start_level = {step} must be +1 or -1: pursuit tracks within "
            "one level increment (§6.2, eq 47)"
        )
    return step


def task_pulses(task: PursuitTask, pulses: int | None) -> int:
    """The number of pulses ``m``: the method's option, else the task's test condition.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.synth.pursuit.targets import make_task, task_pulses
    >>> task = make_task(qc.Plant.thesis(), "ramp", duration_s=0.5, pulses=18)
    >>> task_pulses(task, None), task_pulses(task, 12)
    (18, 12)
    """
    chosen = pulses if pulses is not None else task.pulses
    if chosen is None:
        raise ValueError(
            "pulses=None and the task sets no pulses: give the number of pulse primitives "
            "(the method's 'pulses' option, or the scenario task's 'pulses')"
        )
    if isinstance(chosen, bool) or not isinstance(chosen, (int, np.integer)) or chosen < 1:
        raise ValueError(f"pulses={chosen!r} must be a positive integer")
    return int(chosen)


@dataclass(frozen=True)
class DesiredMotion:
    """Desired motion of one increment in the normalised level coordinate.

    ``x(t) = (p(t) − p_k) / (p_k+1 − p_k)``: 0 at ``Θ_k``, 1 at ``Θ_k+1``, where ``p`` is
    the level coordinate whose angle is ``θ(p_k) + θ_des(t)``.

    Attributes
    ----------
    start_level, direction : int
        ``p_k`` and ``p_k+1 − p_k`` (±1).
    lag_compensation_s : float
        ``τ`` used in eq 42 (0 when off).
    """

    plant: Plant
    profile: Profile
    start_level: int
    direction: int
    lag_compensation_s: float

    def angle(self, t: np.ndarray | float) -> np.ndarray:
        """``θ_des(t)`` in degrees above the start level (eq 42 if compensated).

        Examples
        --------
        >>> import qcontrol as qc
        >>> from qcontrol.synth.pursuit.targets import desired_motion, make_task
        >>> p3 = qc.Plant.thesis(order=3)
        >>> task = make_task(p3, "ramp", duration_s=0.5)      # one level (0.6407 deg) in 0.5 s
        >>> plain = desired_motion(p3, task, lag_compensation=False)
        >>> led = desired_motion(p3, task, lag_compensation=True)   # eq 42: + τ θ̇_d = 5 ms × 1.2814 deg/s
        >>> plain.angle([0.0, 0.25]).round(6).tolist(), led.angle([0.0, 0.25]).round(6).tolist()
        ([0.0, 0.32035], [0.006407, 0.326757])
        """
        value = self.profile(t)
        if self.lag_compensation_s:
            value = value + self.lag_compensation_s * self.profile.derivative(t)  # eq 42
        return value

    def __call__(self, t: np.ndarray | float) -> np.ndarray:
        """Normalised level coordinate of ``θ_des(t)``."""
        return self._normalised(self.angle(t))

    def lag_free(self, t: np.ndarray | float) -> np.ndarray:
        """Normalised level coordinate of the profile itself, ``θ_d(t)`` (no eq 42 term).

        Examples
        --------
        >>> import qcontrol as qc
        >>> from qcontrol.synth.pursuit.targets import desired_motion, make_task
        >>> p3 = qc.Plant.thesis(order=3)
        >>> x = desired_motion(p3, make_task(p3, "ramp", duration_s=0.5), lag_compensation=True)
        >>> round(float(x(0.5)), 4), round(float(x.lag_free(0.5)), 4)  # eq 42 adds τ/T = 0.01
        (1.01, 1.0)
        """
        return self._normalised(self.profile(t))

    def _normalised(self, angle: np.ndarray) -> np.ndarray:
        start_angle = float(self.plant.angle_of_level(self.start_level))
        level = _level_of_angle(self.plant, start_angle + angle)
        return (level - self.start_level) * self.direction


RANGE_SLACK = 0.1  # level: how far a profile may overshoot the increment's ends


def check_within_increment(plant: Plant, task: PursuitTask) -> tuple[float, float]:
    """Check the profile stays within ``[Θ_k, Θ_k+1]`` (eq 47); its normalised range.

    Every pursuit command (Algorithm 1, open-loop PWM, PWM-LQR) moves within one level
    increment, so ``θ(p_k) + θ_d(t)`` must lie between the angles of ``start_level`` and
    ``target_level`` on the whole of ``[0, duration]`` (sampled every 0.1 ms, at least
    2001 points and at most 10⁶, plus a sampled profile's own points), with a slack of
    :data:`RANGE_SLACK` (0.1 level) for a motion that overshoots a level slightly
    (e.g. a profile the user lag-compensated already).  A profile of the wrong sign or
    larger than the level is refused here, instead of surfacing as an infeasible
    primitive or an empty PWM command.

    The eq 42 term ``τ θ̇_d`` of a lag-compensated design is *not* bounded here: it
    takes the targets past the level by ``τ|θ̇_d|`` (0.09 level on Table 13 test 4,
    0.13 on a 250 ms ``|sin|``), and whether the carried vibration still reaches them
    is eq 61's test — :class:`~qcontrol.synth.pursuit.tracking.InfeasiblePrimitiveError`
    says so when a target outside the increment is the one missed.

    Returns
    -------
    (float, float)
        Smallest and largest normalised value of the profile (0 at ``Θ_k``, 1 at
        ``Θ_k+1``).

    Raises
    ------
    ValueError
        Naming the profile, the range it spans and the range allowed.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.synth.pursuit.targets import check_within_increment, make_task
    >>> p = qc.Plant.thesis()
    >>> check_within_increment(p, make_task(p, "half_sine", duration_s=0.4))
    (0.0, 1.0)
    >>> check_within_increment(p, make_task(p, "ramp", duration_s=0.4, amplitude=1.5))  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: profile='ramp, 0.9611 deg over 400 ms' leaves the increment 0 -> 1: ...
    """
    direction = increment(task)
    for name in ("start_level", "target_level"):
        level = getattr(task, name)
        if not plant.min_level <= level <= plant.max_level:
            raise ValueError(
                f"{name}={level} is outside the plant's levels [{plant.min_level}, "
                f"{plant.max_level}] (negative levels need the antagonistic pair, "
                "Plant.thesis(pair=True))")
    profile = task.profile
    n = min(max(2001, math.ceil(task.duration / 1e-4) + 1), 10**6)
    times = np.union1d(np.linspace(0.0, task.duration, n), np.asarray(profile.sample_times))
    start_angle = float(plant.angle_of_level(task.start_level))
    span = float(plant.angle_of_level(task.target_level)) - start_angle  # Θ_k+1 − Θ_k, signed
    values = np.asarray(profile(times), dtype=float) * np.ones_like(times)
    if not np.all(np.isfinite(values)):
        raise ValueError(f"profile={profile.describe()!r} returns non-finite values")
    x = values / span  # normalised: linear between two levels, also for a level table
    outside = (x < -RANGE_SLACK) | (x > 1.0 + RANGE_SLACK)
    if np.any(outside):
        first = times[int(np.flatnonzero(outside)[0])]
        raise ValueError(
            f"profile={profile.describe()!r} leaves the increment {task.start_level} -> "
            f"{task.target_level}: it spans {float(np.min(values)):+.4f} to "
            f"{float(np.max(values)):+.4f} deg above the start level "
            f"({float(np.min(x)):+.4f} to {float(np.max(x)):+.4f} of the level, first beyond "
            f"at t={first * 1e3:.2f} ms) but must stay within 0 to {span:+.4f} deg (0 to 1 "
            f"of the level toward target_level, eq 47; slack {RANGE_SLACK:g} level). A named "
            "shape's amplitude (or velocity) is signed, above the start level: use a "
            f"magnitude of at most one level with the sign {'+' if direction > 0 else '-'} "
            "for this increment")
    return float(np.min(x)), float(np.max(x))


def desired_motion(plant: Plant, task: PursuitTask, *, lag_compensation: bool) -> DesiredMotion:
    """The task's desired motion, normalised, with eq 42's lag term if asked.

    ``lag_compensation=True`` needs a third-order ``plant`` (its ``τ`` is used).  The
    profile is first checked to stay within the increment
    (:func:`check_within_increment`).

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.synth.pursuit.targets import desired_motion, make_task
    >>> p3 = qc.Plant.thesis(order=3)
    >>> task = make_task(p3, "ramp", duration_s=0.5)
    >>> x = desired_motion(p3, task, lag_compensation=True)
    >>> round(float(x(0.25)), 4)  # 0.5 + τ·(1 level / 0.5 s) = 0.5 + 0.01
    0.51
    """
    tau = 0.0
    if lag_compensation:
        if plant.time_constant_s is None:
            raise ValueError("lag_compensation=True needs a third-order plant (eq 42 uses its τ)")
        tau = plant.time_constant_s
    check_within_increment(plant, task)
    return DesiredMotion(plant, task.profile, task.start_level, increment(task), tau)


def _level_of_angle(plant: Plant, angle: np.ndarray) -> np.ndarray:
    """Inverse of :meth:`Plant.angle_of_level` (linear, or the monotone level table)."""
    angle = np.asarray(angle, dtype=float)
    if plant.level_angles_deg is None:
        return angle / plant.degrees_per_level  # eq 36 inverted
    table = np.asarray(plant.level_angles_deg)
    grid = np.arange(plant.min_level, plant.max_level + 1, dtype=float)
    inner = np.interp(angle, table, grid)
    below = grid[0] + (angle - table[0]) / (table[1] - table[0])
    above = grid[-1] + (angle - table[-1]) / (table[-1] - table[-2])
    return np.where(angle < table[0], below, np.where(angle > table[-1], above, inner))


#: where a pursuit command settles: the thesis's target level (eq 64), or the end of the
#: increment nearer the profile's final value
SETTLE_LEVELS = ("target", "nearest")


def settle_side(desired: DesiredMotion, settle_level: str) -> int:
    """Normalised level (1 = ``Θ_k+1``, 0 = ``Θ_k``) a command settles on after the motion.

    ``"target"``: ``Θ_k+1`` always — the thesis's parity rule (§6.3.4, eq 64: the first
    ON switch after the window is included "to make ΣA = 1"), the default of
    :func:`qcontrol.pursuit`.  ``"nearest"``: the end of the increment nearer the
    profile's final value ``θ_d(T)`` (without eq 42's term; a tie goes to the target),
    the default of the PWM baselines, which hold that level after the motion.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.synth.pursuit.targets import desired_motion, make_task, settle_side
    >>> p = qc.Plant.thesis()
    >>> sine = desired_motion(p, make_task(p, "half_sine", duration_s=0.4), lag_compensation=False)
    >>> settle_side(sine, "target"), settle_side(sine, "nearest")  # the half sine ends on Θ_k
    (1, 0)
    """
    if settle_level not in SETTLE_LEVELS:
        raise ValueError(f"{settle_level=} must be one of {', '.join(map(repr, SETTLE_LEVELS))}")
    if settle_level == "target":
        return 1
    return 1 if float(desired.lag_free(desired.profile.duration)) >= 0.5 else 0


def on_grid(duration: float, pulses: int, end: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """ON instants of eq 45 and target instants of eq 48 up to ``end``.

    ``t_on,j = t_k + (t_k+1 − t_k)/m · (j − 1)`` with ``t_k = 0``, ``t_k+1 = duration``;
    primitive ``j`` aims at ``θ_des(t_on,j+1)`` (``t_on,m+1 = duration``).  With ``end``
    (the end of the image-acquisition window) only the primitives whose ON instant is
    before ``end`` are kept, so the last target instant is the first grid point at or
    after ``end``.

    Examples
    --------
    >>> from qcontrol.synth.pursuit.targets import on_grid
    >>> t_on, t_tar = on_grid(0.36, 20)
    >>> len(t_on), round(float(t_on[1]), 3), float(t_tar[-1])
    (20, 0.018, 0.36)
    >>> len(on_grid(0.3, 18, end=0.1)[0])  # 100 ms of a 300 ms motion at 60 Hz
    6
    """
    period = duration / pulses
    grid = period * np.arange(pulses + 1)  # eq 45
    grid[-1] = duration
    t_on, t_target = grid[:-1], grid[1:]  # eq 48 samples θ_des at t_on,j+1
    if end is not None:
        keep = t_on < end - 1e-12 * max(1.0, duration)
        if not np.any(keep):
            raise ValueError(f"{end=} leaves no primitive: the window must outlast t_on,1 = 0")
        t_on, t_target = t_on[keep], t_target[keep]
    return t_on, t_target


def check_control_frequency(plant: Plant, duration: float, pulses: int) -> None:
    """Check the thesis's Nyquist rule ``ω_c ≥ 2 ω_n`` (§6.3.2); ``ValueError`` if broken.

    It also guarantees that a pulse is shorter than half a damped period, so the
    response at the next target instant is monotone in the OFF instant and a sign
    check at the ends of eq 60's interval decides whether eq 59 has a root.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.synth.pursuit.targets import check_control_frequency
    >>> check_control_frequency(qc.Plant.thesis(order=3), 0.5, 18)  # 36 Hz >= 2 x 11.4 Hz
    """
    control_hz = pulses / duration
    if control_hz < 2.0 * plant.natural_frequency_hz - 1e-9:
        raise ValueError(
            f"pulses={pulses} over {duration * 1e3:g} ms is a control frequency of "
            f"{control_hz:.1f} Hz, below 2 x the natural frequency ({2 * plant.natural_frequency_hz:g}"
            " Hz) that §6.3.2 requires (Nyquist); use more pulses"
        )
    if not math.isfinite(control_hz):
        raise ValueError(f"{duration=} must be positive")
