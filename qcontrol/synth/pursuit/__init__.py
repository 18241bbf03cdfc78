"""Smooth pursuit within one level increment (thesis Chapter VI, §6.3).

A pursuit command has two parts:

1. **tracking** during the image-acquisition (exposure) window: Algorithm 1, pulse
   primitives on a periodic ON grid (eq 45) whose OFF instants make the response hit
   the targets sampled on the desired motion (eqs 46–61), with the midpoint reference
   switch of Figs 79–80 (:mod:`.tracking`);
2. a **vibration-suppression tail** after the window: the fewest extra switches that
   land on ``Θ_k+1`` with no residual vibration (eqs 62–71, :mod:`.tail`).  That is the
   thesis's parity rule and the default (``settle_level="target"``), also for a profile
   that ends back on ``Θ_k`` (half triangle, half sine, ``|sin|``);
   ``settle_level="nearest"`` mirrors the rule to land on the end of the increment
   nearer the profile's end, as the PWM baselines do by default.

Model: Algorithm 1 designs on the *second-order* model (eq 43).  Given a third-order
plant (eq 40) it designs on :meth:`Plant.second_order_part` and feeds it the lag
compensated motion ``θ_des = θ_d + τ θ̇_d`` (eq 42, Fig 74b); the command is meant to be
evaluated on the third-order plant.  ``objective="rms"`` (beyond the thesis) keeps
Algorithm 1's switch pattern but moves all tracking instants jointly to minimise the RMS
error over the window on the full model given (:mod:`.optimise`).

``tail=False`` is the thesis's *tracking-only* controller of Tables 14–15: tracking goes
on over the whole desired-motion duration and nothing is switched after it.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from qcontrol.plant import Plant
from qcontrol.synth.base import Method, Option, PursuitTask
from qcontrol.synth.pursuit.optimise import RmsOptimum, optimise_timings, snap_coincident
from qcontrol.synth.pursuit.tail import Tail, TailError, undamped_tail_phases, vibration_tail
from qcontrol.synth.pursuit.targets import (
    SETTLE_LEVELS,
    ProfileLike,
    check_control_frequency,
    desired_motion,
    increment,
    make_task,
    on_grid,
    settle_side,
    task_pulses,
)
from qcontrol.synth.pursuit.tracking import (
    INTERVAL_TOLERANCE,
    InfeasiblePrimitiveError,
    IntervalLimitError,
    Primitive,
    Tracking,
    constrained_sides,
    equivalent_impulse,
    iter_track,
    max_displacement,
    on_durations,
    primitive_response,
    track,
)
from qcontrol.timeline import Exposure, Timeline

__all__ = [
    "METHOD",
    "InfeasiblePrimitiveError",
    "IntervalLimitError",
    "Primitive",
    "RmsOptimum",
    "Tail",
    "TailError",
    "Tracking",
    "constrained_sides",
    "design_pursuit",
    "equivalent_impulse",
    "iter_track",
    "make_task",
    "max_displacement",
    "optimise_timings",
    "primitive_response",
    "pursuit",
    "track",
    "undamped_tail_phases",
    "vibration_tail",
]

OBJECTIVES = ("targets", "rms")


def design_pursuit(plant: Plant, task: PursuitTask, options: Mapping[str, Any]) -> Timeline:
    """Registry entry: Algorithm 1 (+ tail) for ``task`` on ``plant`` (see :func:`pursuit`).

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.synth import get_method
    >>> from qcontrol.synth.pursuit import make_task
    >>> p3 = qc.Plant.thesis(order=3)
    >>> task = make_task(p3, "half_triangle", duration=0.36, pulses=20)
    >>> tl = get_method("pursuit")(p3, task)
    >>> tl.meta["lag_compensation"], tl.meta["pulses"], int(tl.levels.min()), int(tl.levels.max())
    (True, 20, 0, 1)
    """
    direction = increment(task)
    model = plant.for_move(task.start_level, task.target_level)
    design_plant = model.second_order_part()
    lag = options.get("lag_compensation")
    lag = model.order == 3 if lag is None else bool(lag)
    objective = options.get("objective", "targets")
    if objective not in OBJECTIVES:
        raise ValueError(f"{objective=} must be one of {', '.join(OBJECTIVES)}")
    with_tail = bool(options.get("tail", True))
    settle_level = options.get("settle_level", "target")
    if settle_level == "nearest" and not with_tail:
        raise ValueError(f"{settle_level=} needs tail=True: tracking only (tail=False) ends "
                         "where Algorithm 1's last primitive leaves the reference")
    pulses = task_pulses(task, options.get("pulses"))
    check_control_frequency(design_plant, task.duration, pulses)
    window = task.window
    desired = desired_motion(model, task, lag_compensation=lag)
    settle = settle_side(desired, settle_level)  # 1: Θ_k+1 (eq 64), 0: Θ_k (mirrored)
    t_on, t_target = on_grid(task.duration, pulses, end=window.end if with_tail else None)
    min_on = float(options.get("min_on_time_s") or 0.0)
    if min_on >= task.duration / pulses:
        raise ValueError(
            f"min_on_time_s={min_on:g} must be shorter than a primitive (duration / pulses = "
            f"{task.duration / pulses:g} s): a pulse could only be empty or fill it; use "
            "fewer pulses or a smaller limit")
    sides = constrained_sides(task.start_level, direction, plant.units_per_actuator)
    tracking = track(design_plant, desired, t_on, t_target, start_level=task.start_level,
                     direction=direction, tolerance=float(options.get("tolerance", 0.001)),
                     min_interval=min_on, closing_on=with_tail, settle=settle,
                     interval_tolerance=float(options.get("interval_tolerance",
                                                          INTERVAL_TOLERANCE)))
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
    if objective == "rms":
        start_angle = float(model.angle_of_level(task.start_level))
        optimum = optimise_timings(
            model, times, deltas, task.start_level,
            lambda t: start_angle + task.profile(t), (window.start, window.end),
            bounds=(float(t_on[0]), float(t_target[-1])), min_on_time=min_on,
            hold_levels=[task.start_level + direction * side for side in sides],
            closing_switch=float(t_target[-1]) if with_tail else None,
        )
        optimised = Timeline.from_steps(snap_coincident(optimum.times), deltas,
                                        initial_level=task.start_level,
                                        min_level=plant.min_level, max_level=plant.max_level)
        times, deltas = optimised.times, optimised.deltas
        meta.update(rms_targets_deg=optimum.rms_before, rms_optimised_deg=optimum.rms_after,
                    optimiser_success=optimum.success, optimiser_message=optimum.message,
                    optimiser_iterations=optimum.iterations,
                    tracking_switches=int(np.abs(deltas).sum()))
    tail_switches = 0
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
    return command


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


METHOD = Method(
    name="pursuit",
    summary="Algorithm 1 pulse-primitive tracking (eqs 45-61) + vibration-suppression tail "
            "(eqs 62-71)",
    tasks=frozenset({"pursuit"}),
    design=design_pursuit,
    options=(
        Option("pulses", int, None, "pulse primitives m over the duration (default: the "
               "task's pulses)", minimum=1, optional=True),
        Option("objective", str, "targets", "'targets': Algorithm 1 as in the thesis; 'rms': "
               "all instants optimised jointly for the RMS error", choices=OBJECTIVES),
        Option("tail", bool, True, "vibration-suppression tail after the exposure window; "
               "False = tracking only over the whole duration (Tables 14-15)"),
        Option("lag_compensation", bool, None, "eq 42 (default: on for a third-order plant)",
               optional=True),
        Option("tolerance", float, 0.001, "largest target shortfall (levels) accepted, and "
               "recorded in meta, before an infeasible primitive (eq 61) raises", minimum=0.0),
        Option("min_on_time_s", float, 0.0, "shortest time a unit stays ON (the drivers' "
               "0.9 ms, §4.1.2; export with a wear-levelling policy); 0 = unconstrained",
               minimum=0.0),
        Option("interval_tolerance", float, INTERVAL_TOLERANCE, "largest target miss (levels) "
               "accepted when min_on_time_s moves an OFF instant, before it raises",
               minimum=0.0),
        Option("settle_level", str, "target", "'target': the tail lands on target_level "
               "(eq 64, the thesis); 'nearest': on the end of the increment nearer the "
               "profile's end", choices=SETTLE_LEVELS),
    ),
    model="the 2nd-order part (eq 43); eq 42 lag compensation for a 3rd-order plant",
)


def pursuit(
    plant: Plant,
    profile: ProfileLike,
    *,
    duration: float | None = None,
    start_level: int = 0,
    target_level: int = 1,
    pulses: int | None = None,
    exposure: Exposure | tuple[float, float] | None = None,
    objective: str = "targets",
    tail: bool = True,
    lag_compensation: bool | None = None,
    tolerance: float = 0.001,
    min_on_time_s: float = 0.0,
    interval_tolerance: float = INTERVAL_TOLERANCE,
    settle_level: str = "target",
    amplitude: float | None = None,
    velocity: float | None = None,
    units: str | None = None,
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
    duration : float
        Desired-motion time in seconds.
    start_level, target_level : int
        ``p_k`` and ``p_k+1`` (one level apart).
    pulses : int
        Number of pulse primitives ``m`` over ``duration`` (``m / duration ≥ 2 fn``).
    exposure : Exposure or (start, end), optional
        Image-acquisition window (default the whole duration): tracking runs until it
        ends, the tail follows.
    objective : {"targets", "rms"}
        Algorithm 1 (default) or jointly optimised instants (beyond the thesis).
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
    >>> tl = qc.pursuit(p3, "half_sine", duration=0.407, pulses=20)
    >>> tl.meta["tail_switches"], tl.final_level  # ends on Θ_k: next ON, then -1, +1
    (3, 1)
    >>> back = qc.pursuit(p3, "half_sine", duration=0.407, pulses=20, settle_level="nearest")
    >>> back.meta["tail_switches"], back.final_level  # mirrored: +1, -1 on Θ_k
    (2, 0)
    >>> bool(qc.residual(p3, tl).amplitude < 0.01)
    True
    >>> rms = qc.metrics.rms_error(p3, tl, lambda t: qc.profiles.Profile.named(
    ...     "half_sine", duration=0.407)(t), (0.0, 0.407))
    >>> bool(rms < 0.0210)  # the thesis's measured 0.0210 deg (Table 13, test 3)
    True
    """
    task = make_task(plant, profile, duration=duration, start_level=start_level,
                     target_level=target_level, pulses=pulses, exposure=exposure,
                     amplitude=amplitude, velocity=velocity, units=units)
    return METHOD(plant, task, objective=objective, tail=tail, lag_compensation=lag_compensation,
                  tolerance=tolerance, min_on_time_s=min_on_time_s,
                  interval_tolerance=interval_tolerance, settle_level=settle_level)
