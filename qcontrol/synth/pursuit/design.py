"""Smooth-pursuit design: Algorithm 1 + tail for a task, its result object, and the user
functions :func:`design_pursuit` (the result) and :func:`pursuit` (the Timeline).

See :mod:`qcontrol.synth.pursuit` for the method; the options are declared once by
:class:`~qcontrol.synth.pursuit.options.PursuitOptions`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from qcontrol.plant import Plant
from qcontrol.synth.base import PursuitTask
from qcontrol.synth.options import takes_options
from qcontrol.synth.pursuit.on_time import constrained_sides, on_durations
from qcontrol.synth.pursuit.optimise import RmsOptimum, optimise_timings, snap_coincident
from qcontrol.synth.pursuit.options import PursuitOptions
from qcontrol.synth.pursuit.tail import Tail, vibration_tail
from qcontrol.synth.pursuit.targets import (
    ProfileLike,
    check_control_frequency,
    desired_motion,
    increment,
    make_task,
    on_grid,
    renamed_duration,
    settle_side,
    task_pulses,
)
from qcontrol.synth.pursuit.tracking import Tracking, track
from qcontrol.timeline import Exposure, Timeline

__all__ = ["PursuitDesign", "design_pursuit", "design_task", "pursuit"]


@dataclass(frozen=True)
class PursuitDesign:
    """A smooth-pursuit command and the facts of its design.

    Failures are exceptions (:class:`~qcontrol.synth.pursuit.InfeasiblePrimitiveError`,
    :class:`~qcontrol.synth.pursuit.IntervalLimitError`, ``ValueError``), so a design
    object always holds a command; :attr:`timeline`'s ``meta`` stores the same facts as
    JSON.

    Attributes
    ----------
    timeline : Timeline
        The command (tracking, then the tail); it carries :attr:`evaluation_plant`.
    tracking : Tracking
        Algorithm 1's primitives (targets, midpoint switches, misses).
    tail : Tail or None
        The vibration-suppression tail (``None`` with ``tail=False``).
    optimum : RmsOptimum or None
        The joint optimisation of ``objective="rms"`` (``None`` for ``"targets"``).
    pulses : int
        Pulse primitives ``m``.
    design_plant, evaluation_plant : Plant
        The second-order model Algorithm 1 designs on (eq 43) and the move's full model.
    lag_compensation : bool
        Whether eq 42 fed the desired motion.
    settle_level : str
        Where the tail lands (``"target"`` or ``"nearest"``).

    Examples
    --------
    >>> import qcontrol as qc
    >>> d = qc.design_pursuit(qc.Plant.thesis(order=3), "ramp", duration_s=0.36, pulses=20)
    >>> d.pulses, d.lag_compensation, d.design_plant.order, d.evaluation_plant.order
    (20, True, 2, 3)
    >>> d.tail.n_switches == d.timeline.meta["tail_switches"], d.optimum is None
    (True, True)
    """

    timeline: Timeline
    tracking: Tracking
    tail: Tail | None
    optimum: RmsOptimum | None
    pulses: int
    design_plant: Plant
    evaluation_plant: Plant
    lag_compensation: bool
    settle_level: str

    @property
    def message(self) -> str:
        """One line on what was designed.

        Examples
        --------
        >>> import qcontrol as qc
        >>> qc.design_pursuit(qc.Plant.thesis(), "ramp", duration_s=0.36, pulses=20).message
        'pursuit 0->1: 20 primitives, 1 midpoint switches, tail of 2 switches, 41 switches in all'
        """
        tl = self.timeline
        tail = f"tail of {self.tail.n_switches} switches" if self.tail is not None else "no tail"
        midpoints = sum(p.midpoint_switch for p in self.tracking.primitives)
        return (f"pursuit {tl.initial_level}->{tl.final_level}: {len(self.tracking.primitives)} "
                f"primitives, {midpoints} midpoint switches, {tail}, {tl.n_switches} switches "
                "in all")


def design_task(plant: Plant, task: PursuitTask, options: PursuitOptions) -> PursuitDesign:
    """Algorithm 1 (+ tail) for ``task`` on ``plant``: the design behind :func:`pursuit`,
    :func:`design_pursuit` and the registry entry ``pursuit``.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.synth.pursuit import PursuitOptions, make_task
    >>> from qcontrol.synth.pursuit.design import design_task
    >>> p3 = qc.Plant.thesis(order=3)
    >>> task = make_task(p3, "half_triangle", duration_s=0.36, pulses=20)
    >>> d = design_task(p3, task, PursuitOptions())
    >>> d.lag_compensation, d.pulses, int(d.timeline.levels.min()), int(d.timeline.levels.max())
    (True, 20, 0, 1)
    """
    direction = increment(task)
    model = plant.for_move(task.start_level, task.target_level)
    design_plant = model.second_order_part()
    lag = model.order == 3 if options.lag_compensation is None else options.lag_compensation
    objective = options.objective
    with_tail = options.tail
    settle_level = options.settle_level
    if settle_level == "nearest" and not with_tail:
        raise ValueError(f"{settle_level=} needs tail=True: tracking only (tail=False) ends "
                         "where Algorithm 1's last primitive leaves the reference")
    pulses = task_pulses(task, options.pulses)
    check_control_frequency(design_plant, task.duration, pulses)
    window = task.window
    desired = desired_motion(model, task, lag_compensation=lag)
    settle = settle_side(desired, settle_level)  # 1: Θ_k+1 (eq 64), 0: Θ_k (mirrored)
    t_on, t_target = on_grid(task.duration, pulses, end=window.end if with_tail else None)
    min_on = options.min_on_time_s
    if min_on >= task.duration / pulses:
        raise ValueError(
            f"min_on_time_s={min_on:g} must be shorter than a primitive (duration / pulses = "
            f"{task.duration / pulses:g} s): a pulse could only be empty or fill it; use "
            "fewer pulses or a smaller limit")
    sides = constrained_sides(task.start_level, direction, plant.units_per_actuator)
    tracking = track(design_plant, desired, t_on, t_target, start_level=task.start_level,
                     direction=direction, tolerance=options.tolerance,
                     min_interval=min_on, closing_on=with_tail, settle=settle,
                     interval_tolerance=options.interval_tolerance)
    times, deltas = tracking.steps()
    merged = Timeline.from_steps(times, deltas, initial_level=task.start_level,
                                 min_level=plant.min_level, max_level=plant.max_level)
    times, deltas = merged.times, merged.deltas
    meta: dict[str, Any] = {
        "method": "pursuit",
        "objective": objective,
        "pulses": pulses,
        "primitives": len(tracking.primitives),
        "control_frequency_hz": pulses / task.duration,
        "design_model": design_plant.describe(),
        "evaluation_model": model.describe(),
        "lag_compensation": lag,
        "lag_time_constant_s": desired.lag_compensation_s,
        "midpoint_primitives": [p.index for p in tracking.primitives if p.midpoint_switch],
        "tracking_end_s": float(t_target[-1]),
        "tracking_switches": int(np.abs(deltas).sum()),
        "target_misses": [[j, miss] for j, miss in tracking.misses],
        "min_on_time_s": min_on,
        "settle_level": settle_level,
        "interval_limited_primitives": [p.index for p in tracking.primitives
                                        if p.interval_limited],
    }
    optimum = None
    if objective == "rms":
        start_angle = float(model.angle_of_level(task.start_level))
        optimum = optimise_timings(
            model, times, deltas, task.start_level,
            lambda t: start_angle + task.profile(t), (window.start, window.end),
            bounds=(float(t_on[0]), float(t_target[-1])), min_on_time=min_on,
            hold_levels=[task.start_level + direction * side for side in sides],
            closing_switch=float(t_target[-1]) if with_tail else None,
            solver=options.rms_solver,
        )
        optimised = Timeline.from_steps(snap_coincident(optimum.times), deltas,
                                        initial_level=task.start_level,
                                        min_level=plant.min_level, max_level=plant.max_level)
        times, deltas = optimised.times, optimised.deltas
        meta.update(rms_targets_deg=optimum.rms_before, rms_optimised_deg=optimum.rms_after,
                    optimiser_success=optimum.success, optimiser_message=optimum.message,
                    optimiser_iterations=optimum.iterations, optimiser=options.rms_solver,
                    tracking_switches=int(np.abs(deltas).sum()))
    tail_switches = 0
    tail = None
    if with_tail:
        tail = vibration_tail(design_plant, times, deltas * direction, earliest=window.end,
                              next_on=float(t_target[-1]), min_on_time=min_on, sides=sides,
                              settle=settle)
        tail_switches = tail.n_switches
        times = np.concatenate((times, tail.times))
        deltas = np.concatenate((deltas, np.asarray(tail.deltas, dtype=np.int64) * direction))
        meta.update(tail_on_added=tail.on_added, tail_residual_before=tail.residual_amplitude,
                    tail_undamped_reference_s=list(tail.undamped),
                    tail_times_s=list(tail.times))
    meta.update(tail=with_tail, tail_switches=tail_switches,
                min_interval_levels=[task.start_level + direction * side for side in sides])
    command = Timeline.from_steps(times, deltas, initial_level=task.start_level,
                                  min_level=plant.min_level, max_level=plant.max_level,
                                  exposures=(window,), plant=model, meta=meta)
    if min_on:
        _check_stays(command, sides, direction, min_on)
    return PursuitDesign(command, tracking, tail, optimum, pulses, design_plant, model, lag,
                         settle_level)


def _check_stays(command: Timeline, sides: tuple[int, ...], direction: int,
                 min_on: float) -> None:
    """Raise if a stay on a single-unit side is shorter than ``min_on`` (never expected)."""
    normalised = command.deltas * direction
    for side in sides:
        stays = on_durations(command.times, normalised, on_level=side)
        if np.any(stays < min_on - 1e-12):
            level = command.initial_level + direction * side
            raise ValueError(
                f"the command stays on level {level} for {np.min(stays) * 1e3:.3f} ms, less "
                f"than min_on_time_s = {min_on * 1e3:g} ms (one unit serves that level)")


@takes_options(PursuitOptions)
def design_pursuit(
    plant: Plant,
    profile: ProfileLike,
    *,
    duration_s: float | None = None,
    start_level: int = 0,
    target_level: int = 1,
    exposure: Exposure | tuple[float, float] | None = None,
    amplitude: float | None = None,
    velocity: float | None = None,
    units: str | None = None,
    duration: float | None = None,
    options: PursuitOptions,
) -> PursuitDesign:
    """Smooth-pursuit design within one level increment, with its facts (:class:`PursuitDesign`).

    Same parameters as :func:`pursuit`.

    Examples
    --------
    >>> import qcontrol as qc
    >>> d = qc.design_pursuit(qc.Plant.thesis(order=3), "half_sine", duration_s=0.407, pulses=20)
    >>> d.timeline.meta["tail_switches"], d.tail.n_switches
    (3, 3)
    """
    duration_s = renamed_duration(duration_s, duration, where="design_pursuit", stacklevel=4)
    task = make_task(plant, profile, duration_s=duration_s, start_level=start_level,
                     target_level=target_level, pulses=options.pulses, exposure=exposure,
                     amplitude=amplitude, velocity=velocity, units=units)
    return design_task(plant, task, options)


@takes_options(PursuitOptions)
def pursuit(
    plant: Plant,
    profile: ProfileLike,
    *,
    duration_s: float | None = None,
    start_level: int = 0,
    target_level: int = 1,
    exposure: Exposure | tuple[float, float] | None = None,
    amplitude: float | None = None,
    velocity: float | None = None,
    units: str | None = None,
    duration: float | None = None,
    options: PursuitOptions,
) -> Timeline:
    """Smooth-pursuit command within one level increment (Algorithm 1 + tail).

    Parameters
    ----------
    plant : Plant
        Second-order (eq 5) or third-order (eq 40) model; a third-order one is designed
        on its second-order part with the lag compensation of eq 42.
    profile : Profile, callable or str
        Desired angle in degrees above the start level as a function of time on
        ``[0, duration]`` (a callable may be vectorised or scalar), or a shape name
        (``ramp``, ``half_triangle``, ``half_sine``, ``abs_sine``,
        ``constant_velocity``).  It must stay within the increment (eq 47), else
        ``ValueError``.
    duration_s : float
        Desired-motion time in seconds (``duration`` is its deprecated alias).
    start_level, target_level : int
        ``p_k`` and ``p_k+1`` (one level apart).
    pulses : int
        Number of pulse primitives ``m`` over ``duration`` (``m / duration ≥ 2 fn``).
    exposure : Exposure or (start, end), optional
        Image-acquisition window (default the whole duration): tracking runs until it
        ends, the tail follows.
    objective : {"targets", "rms"}
        Algorithm 1 (default) or jointly optimised instants (beyond the thesis).
    rms_solver : {"slsqp", "ipopt"}
        Optimiser of ``objective="rms"``: scipy SLSQP (default, faster here) or IPOPT
        through CasADi (exact gradient and Hessian); docs/pursuit.md compares them.
    tail : bool
        Append the vibration-suppression tail (default); ``False`` = tracking only.
    lag_compensation : bool, optional
        Eq 42 (default: on for a third-order plant).
    tolerance : float
        Largest shortfall in levels (default 0.001 level, 0.00064°) with which an
        out-of-reach target is accepted — the primitive then takes the nearest end of
        eq 60's bracket and ``meta["target_misses"]`` lists ``[j, miss]``; beyond it
        :class:`InfeasiblePrimitiveError` is raised.  0 makes every miss an error.
    min_on_time_s : float
        Shortest time between two switches of one unit (the thesis's drivers switch a
        unit every 0.9 ms at the fastest).  It limits the stays on the levels that only
        one unit can leave (``meta["min_interval_levels"]``, see
        :func:`~qcontrol.synth.pursuit.tracking.constrained_sides`: the upper level of
        ``0 ↔ ±1``, level ±15 of ``±15 ↔ ±16``, the ON side otherwise).  A pulse, gap or
        hold Algorithm 1 would make shorter moves to the admissible instant with the
        smallest target error; the primitive is listed in
        ``meta["interval_limited_primitives"]``.  Stays on the other level are served by
        a different, rested unit each time: export with a wear-levelling allocation
        (``fifo``/``least_used``).  0 (default): Algorithm 1 exactly as in the thesis.
        Must be shorter than a primitive (``duration / pulses``).
    interval_tolerance : float
        Largest target miss (levels, default 0.05; the 0.9 ms limit costs at most 0.02
        on Table 13) accepted when ``min_on_time_s`` moves an OFF instant; a larger
        one raises :class:`IntervalLimitError` naming the primitive and the miss.
    settle_level : {"target", "nearest"}
        Where the tail lands.  ``"target"`` (default): on ``target_level``, the
        thesis's parity rule (§6.3.4, eq 64: the first ON after the window is included
        "to make ΣA = 1") — also when the profile ends back on ``start_level`` (half
        triangle, half sine, ``|sin|``: the command then steps up after the motion).
        ``"nearest"``: on the end of the increment nearer the profile's final value,
        the rule mirrored (ending there: a ``+1, −1`` bump; else the next eq 45 instant
        steps back first) — what :func:`~qcontrol.pwm_open_loop` and
        :func:`~qcontrol.pwm_lqr` do by default.  Needs ``tail=True``.
    amplitude : float, optional
        Peak (a ramp's final) displacement of a named shape in ``units``, signed (above
        the start level; default one level toward ``target_level``).
    velocity : float, optional
        Signed speed of ``constant_velocity`` in ``units`` per second (default one level
        over ``duration``).
    units : {"levels", "degrees"}, optional
        Units of ``amplitude`` / ``velocity`` (default levels); only for shape names.

    The options (``pulses`` to ``settle_level``) are declared once, with their checks, by
    :class:`~qcontrol.synth.pursuit.options.PursuitOptions`.

    Returns
    -------
    Timeline
        Levels stay within ``[start_level, target_level]`` (eq 47); ``meta`` records the
        design (pulses, models, lag compensation, midpoint primitives, tail, objective).

    Raises
    ------
    InfeasiblePrimitiveError
        A target is out of reach of its primitive (eq 61); the error names it.
    IntervalLimitError
        ``min_on_time_s`` forces a target miss above ``interval_tolerance``.
    ValueError
        The profile leaves the increment, options are inconsistent (e.g. ``amplitude``
        with a callable), or the Nyquist rule ``m / T ≥ 2 fn`` is broken.

    Examples
    --------
    >>> import qcontrol as qc
    >>> p3 = qc.Plant.thesis(order=3)
    >>> tl = qc.pursuit(p3, "half_sine", duration_s=0.407, pulses=20)
    >>> tl.meta["tail_switches"], tl.final_level  # ends on Θ_k: next ON, then -1, +1
    (3, 1)
    >>> back = qc.pursuit(p3, "half_sine", duration_s=0.407, pulses=20, settle_level="nearest")
    >>> back.meta["tail_switches"], back.final_level  # mirrored: +1, -1 on Θ_k
    (2, 0)
    >>> bool(qc.residual(p3, tl).amplitude < 0.01)
    True
    >>> rms = qc.metrics.rms_error(p3, tl, lambda t: qc.profiles.Profile.named(
    ...     "half_sine", duration=0.407)(t), (0.0, 0.407))
    >>> bool(rms < 0.0210)  # the thesis's measured 0.0210 deg (Table 13, test 3)
    True
    """
    duration_s = renamed_duration(duration_s, duration, where="pursuit", stacklevel=4)
    return design_pursuit(plant, profile, duration_s=duration_s, start_level=start_level,
                          target_level=target_level, exposure=exposure, amplitude=amplitude,
                          velocity=velocity, units=units, options=options).timeline
