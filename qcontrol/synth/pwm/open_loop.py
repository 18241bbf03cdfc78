"""Open-loop PWM (Table 13's comparison): the same periodic ON grid and number of pulses as
Algorithm 1 (eq 45), each pulse's width *linear in its target* (duty = the target's
fraction of the level, eq 48's targets), ignoring the dynamics."""

from __future__ import annotations

import numpy as np

from qcontrol.plant import Plant
from qcontrol.synth.base import Method, PursuitTask
from qcontrol.synth.options import takes_options
from qcontrol.synth.pursuit.targets import (
    ProfileLike,
    desired_motion,
    increment,
    make_task,
    on_grid,
    renamed_duration,
    settle_side,
    task_pulses,
)
from qcontrol.synth.pwm.options import DUTY_EDGE, SHARED_PARAMETERS, OpenLoopOptions
from qcontrol.timeline import Exposure, Timeline

__all__ = ["OPEN_LOOP_METHOD", "pwm_open_loop"]


def _design(plant: Plant, task: PursuitTask, options: OpenLoopOptions) -> Timeline:
    """Registry entry of :func:`pwm_open_loop`.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.synth import get_method
    >>> from qcontrol.synth.pursuit import make_task
    >>> p = qc.Plant.thesis()
    >>> task = make_task(p, "ramp", duration_s=0.2, pulses=4)
    >>> tl = get_method("pwm_open_loop")(p, task)
    >>> [round(float(t), 3) for t in tl.times]  # ON every 50 ms, widths 25 %, 50 %, 75 %
    [0.0, 0.013, 0.05, 0.075, 0.1, 0.138, 0.15]
    """
    direction = increment(task)
    model = plant.for_move(task.start_level, task.target_level)
    lag = options.lag_compensation
    pulses = task_pulses(task, options.pulses)
    desired = desired_motion(model, task, lag_compensation=lag)
    t_on, t_target = on_grid(task.duration, pulses)
    duty = np.clip(desired(t_target), 0.0, 1.0)  # Δt linear in the target (eq 48's samples)
    duty = np.where(duty < DUTY_EDGE, 0.0, np.where(duty > 1.0 - DUTY_EDGE, 1.0, duty))
    period = task.duration / pulses
    times: list[float] = []
    deltas: list[int] = []
    for start, end, fraction in zip(t_on.tolist(), t_target.tolist(), duty.tolist(), strict=True):
        if fraction > 0.0:  # a full-width pulse ends exactly on the next ON (they merge)
            times += [start, end if fraction == 1.0 else start + fraction * period]
            deltas += [1, -1]
    settle_level = options.settle_level
    if settle_side(desired, settle_level):  # hold Θ_k+1 after the motion
        times.append(task.duration)
        deltas.append(1)
    return Timeline.from_steps(
        times, [d * direction for d in deltas], initial_level=task.start_level,
        min_level=plant.min_level, max_level=plant.max_level, exposures=(task.window,),
        plant=model,
        meta={"method": "pwm_open_loop", "pulses": pulses, "lag_compensation": lag,
              "control_frequency_hz": pulses / task.duration, "settle_level": settle_level},
    )


@takes_options(OpenLoopOptions)
def pwm_open_loop(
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
    options: OpenLoopOptions,
) -> Timeline:
    """Open-loop PWM with the same pulse grid as :func:`qcontrol.pursuit` (Table 13).

    Pulse ``j`` starts on the eq 45 grid and lasts ``T/m · x_tar,j`` (duty = the
    target's fraction of the level, eq 48's targets); no dynamics are modelled.

    Parameters
    ----------
    {shared}
    pulses : int
        Number of pulses ``m`` over ``duration`` (as for :func:`qcontrol.pursuit`).
    exposure : Exposure or (start, end), optional
        Image-acquisition window recorded in the timeline (default the whole duration).
    lag_compensation : bool
        Apply eq 42 to the targets (default False: the thesis's PWM ignores dynamics);
        needs a third-order plant.
    amplitude, velocity, units
        Size of a named shape, as for :func:`qcontrol.pursuit` (signed, default one
        level toward ``target_level``).

    Returns
    -------
    Timeline
        Levels within the increment; ``meta`` records method, pulses, lag compensation
        and control frequency.

    Examples
    --------
    >>> import qcontrol as qc
    >>> p3 = qc.Plant.thesis(order=3)
    >>> tl = qc.pwm_open_loop(p3, "half_triangle", duration_s=0.36, pulses=20)
    >>> tl.meta["pulses"], int(tl.final_level)
    (20, 0)
    >>> part = qc.pwm_open_loop(p3, "ramp", duration_s=0.2, pulses=4, amplitude=0.4)
    >>> [round(float(w), 4) for w in part.times[1::2] - part.times[::2]]  # 10..40 % of 50 ms
    [0.005, 0.01, 0.015, 0.02]
    """
    duration_s = renamed_duration(duration_s, duration, where="pwm_open_loop", stacklevel=4)
    task = make_task(plant, profile, duration_s=duration_s, start_level=start_level,
                     target_level=target_level, pulses=options.pulses, exposure=exposure,
                     amplitude=amplitude, velocity=velocity, units=units)
    return _design(plant, task, options)


pwm_open_loop.__doc__ = pwm_open_loop.__doc__.replace("{shared}", SHARED_PARAMETERS)


OPEN_LOOP_METHOD = Method(
    name="pwm_open_loop",
    summary="open-loop PWM: Algorithm 1's ON grid, pulse width linear in the target (Table 13)",
    tasks=frozenset({"pursuit"}),
    design=_design,
    options_type=OpenLoopOptions,
    model="no dynamics (duty = target fraction of the level)",
)
