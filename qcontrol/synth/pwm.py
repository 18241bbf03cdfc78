"""PWM baselines for smooth pursuit (thesis §6.2, Fig 73, Table 13).

``pwm_open_loop``
    The comparison of Table 13: the same periodic ON grid and number of pulses as
    Algorithm 1 (eq 45), but each pulse's width is *linear in its target*,
    ``Δt_j = (t_k+1 − t_k)/m · x_tar,j`` (duty = the target's fraction of the level,
    eq 48's targets), ignoring the dynamics.  No lag compensation by default (the
    thesis's PWM "does not account for dynamics").
``pwm_lqr``
    The feedback baseline of Fig 73: a discrete LQR (python-control :func:`control.dlqr`
    on the zero-order-hold model, 1 kHz) minimising eq 39's cost on the deviation from a
    reference state trajectory, whose continuous input ``ũ`` is quantized to integer
    levels by PWM inside every sample: level ``⌊ũ⌋ + 1`` for the fraction
    ``ũ − ⌊ũ⌋`` of the sample (leading edge), then ``⌊ũ⌋``.  The quantization error is
    corrected iteratively: the plant state is propagated *exactly* under the quantized
    input (matrix exponentials of the sub-intervals) and fed back at the next sample.
    The infinite-horizon gain is the finite-horizon optimum of eq 39 with the terminal
    weight ``S_opt`` equal to the Riccati solution.  The reference state and input come
    from the desired output and its derivatives (``x = O⁻¹[y, ẏ, …]``,
    ``u = (y⁽ⁿ⁾ − C Aⁿ x)/(C Aⁿ⁻¹ B)``, exact for the linear plant; derivatives beyond
    the profile's analytic first one by finite differences on a 0.1 ms grid).

After the motion both hold a level from ``duration`` on: by default the end of the
increment nearer the profile's final value (``settle_level="nearest"``; the pursuit's
tail lands on ``target_level`` by default, eq 64 — ``settle_level="target"`` gives the
baselines that behaviour, ``"nearest"`` gives it to :func:`qcontrol.pursuit`).

Both work in the normalised level coordinate of the increment, like Algorithm 1
(:func:`~qcontrol.synth.pursuit.targets.desired_motion`): with a measured level table
(``level_angles_deg``, Fig 71) the angle is a static, piecewise-linear map of the level,
linear within the increment, so the reference is the level whose angle is the desired
one and the LQR regulates the level (``Q`` on the level error).  Both check that the
profile stays within the increment and keep the levels within it (eq 47's bounds), and
both return :class:`~qcontrol.Timeline`, so every metric and plot applies.

PWM-LQR weights: ``R_opt = weight_input = 1`` and ``Q_opt = weight_position · CᵀC`` with
``weight_position = 1e3``, chosen by one global rule, stated and reproducible with
:func:`lqr_weight_sweep` (``python benchmarks/bench_pursuit.py --lqr-weights``): on the
decade grid ``1e0 … 1e6``, the weight with the smallest mean RMS error over the four
Table 13 profiles on the third-order plant the comparison is made on.  The baseline is
thus tuned in its own favour, once, and the same default is used on every profile and
plant (the best weight of a single profile differs: 1e2 on test 4, 1e5 on the Fig 73
ramp of the second-order plant; docs/pursuit.md prints the sweep).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.linalg import expm

from qcontrol.metrics import rms_error
from qcontrol.plant import Plant
from qcontrol.synth.base import Method, Option, PursuitTask
from qcontrol.synth.pursuit.targets import (
    SETTLE_LEVELS,
    ProfileLike,
    desired_motion,
    increment,
    make_task,
    on_grid,
    settle_side,
    task_pulses,
)
from qcontrol.timeline import Exposure, Timeline

__all__ = [
    "DEFAULT_WEIGHT_POSITION",
    "LQR_METHOD",
    "OPEN_LOOP_METHOD",
    "WEIGHT_GRID",
    "WeightSweep",
    "design_pwm_lqr",
    "design_pwm_open_loop",
    "level_model",
    "lqr_gain",
    "lqr_weight_sweep",
    "pwm_lqr",
    "pwm_open_loop",
    "sample_instants",
]

_EDGE = 1e-9  # duty fractions closer than this to 0 or 1 are rounded (no sub-ns pulses)
#: ``Q_opt`` weight of the level error (``R_opt = 1``): the smallest mean RMS over the four
#: Table 13 profiles (3rd-order plant) on :data:`WEIGHT_GRID` (:func:`lqr_weight_sweep`)
DEFAULT_WEIGHT_POSITION = 1e3
#: the fixed grid of ``weight_position`` values the default is chosen on
WEIGHT_GRID = (1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6)


def _observability(a: np.ndarray, c: np.ndarray) -> np.ndarray:
    """``[C; CA; …; CAⁿ⁻¹]``: maps the state to the output and its derivatives."""
    rows = [c]
    for _ in range(a.shape[0] - 1):
        rows.append(rows[-1] @ a)
    return np.vstack(rows)


def design_pwm_open_loop(plant: Plant, task: PursuitTask, options: Mapping[str, Any]) -> Timeline:
    """Registry entry of :func:`pwm_open_loop`.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.synth import get_method
    >>> from qcontrol.synth.pursuit import make_task
    >>> p = qc.Plant.thesis()
    >>> task = make_task(p, "ramp", duration=0.2, pulses=4)
    >>> tl = get_method("pwm_open_loop")(p, task)
    >>> [round(float(t), 3) for t in tl.times]  # ON every 50 ms, widths 25 %, 50 %, 75 %
    [0.0, 0.013, 0.05, 0.075, 0.1, 0.138, 0.15]
    """
    direction = increment(task)
    model = plant.for_move(task.start_level, task.target_level)
    lag = bool(options.get("lag_compensation") or False)
    pulses = task_pulses(task, options.get("pulses"))
    desired = desired_motion(model, task, lag_compensation=lag)
    t_on, t_target = on_grid(task.duration, pulses)
    duty = np.clip(desired(t_target), 0.0, 1.0)  # Δt linear in the target (eq 48's samples)
    duty = np.where(duty < _EDGE, 0.0, np.where(duty > 1.0 - _EDGE, 1.0, duty))
    period = task.duration / pulses
    times: list[float] = []
    deltas: list[int] = []
    for start, end, fraction in zip(t_on.tolist(), t_target.tolist(), duty.tolist(), strict=True):
        if fraction > 0.0:  # a full-width pulse ends exactly on the next ON (they merge)
            times += [start, end if fraction == 1.0 else start + fraction * period]
            deltas += [1, -1]
    settle_level = options.get("settle_level", "nearest")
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


def _augmented(a: np.ndarray, b: np.ndarray, span: float) -> np.ndarray:
    """``[[e^{Aτ}, ∫₀^τ e^{As} ds B], [0, 1]]`` by one matrix exponential of ``[[A, B], [0, 0]]``.

    Applied to ``[x; u]`` it gives ``[x(τ); u]`` under the constant input ``u`` (exact ZOH).
    """
    n = a.shape[0]
    block = np.zeros((n + 1, n + 1))
    block[:n, :n] = a
    block[:n, n:] = b
    return expm(block * span)


class _HoldMaps:
    """Exact state maps over the PWM sub-intervals, cached by their length in ticks.

    A sub-interval of ``k`` ticks is the ``k``-th power of the one-tick map (exact; the
    powers are cached), so a sample costs matrix products instead of two matrix
    exponentials; a length that is not a whole number of ticks uses :func:`expm`.
    """

    def __init__(self, a: np.ndarray, b: np.ndarray, step: float, tick: float) -> None:
        self._a, self._b, self._tick = a, b, tick
        self._one_tick = _augmented(a, b, tick)
        self._cache: dict[int | float, np.ndarray] = {}

    def _map(self, span: float) -> np.ndarray:
        ticks = span / self._tick
        key: int | float = int(round(ticks)) if abs(ticks - round(ticks)) < 1e-9 else span
        if key not in self._cache:
            self._cache[key] = (np.linalg.matrix_power(self._one_tick, key)
                                if isinstance(key, int) else _augmented(self._a, self._b, span))
        return self._cache[key]

    def apply(self, span: float, x: np.ndarray, level: int) -> np.ndarray:
        """State after ``span`` seconds at the constant input ``level``."""
        return (self._map(span) @ np.append(x, float(level)))[:-1]


def _reference_trajectory(
    a: np.ndarray, b: np.ndarray, c: np.ndarray,
    level: Callable[[np.ndarray], np.ndarray], rate: Callable[[np.ndarray], np.ndarray],
    times: np.ndarray, end: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Reference states at the sample ``times`` and inputs averaged over each sample.

    Model inversion; the last sample ends at ``end`` (it may be a partial one).
    ``level`` and ``rate`` are the reference output (the level coordinate) and its
    first derivative; higher derivatives are finite differences on a 0.1 ms grid.
    """
    n = a.shape[0]
    fine = np.arange(times[0], end + 1e-12, 1e-4)
    derivatives = [level(fine), rate(fine)]
    while len(derivatives) <= n:
        derivatives.append(np.gradient(derivatives[-1], fine))
    observability = _observability(a, c)
    states = np.linalg.solve(observability, np.vstack(derivatives[:n]))  # x = O^{-1}[y, ẏ, ...]
    last = observability[-1:]  # C A^{n-1}
    top = last @ a  # C A^n
    gain = float((last @ b).item())  # C A^{n-1} B
    inputs = (derivatives[n] - top @ states).reshape(-1) / gain
    index = np.clip(np.searchsorted(fine, times, side="left"), 0, fine.size - 1)
    x_ref = states[:, index]
    bins = np.clip(np.searchsorted(times, fine, side="right") - 1, 0, times.size - 1)
    counts = np.bincount(bins, minlength=times.size)
    u_ref = np.bincount(bins, weights=inputs, minlength=times.size) / np.maximum(counts, 1)
    return x_ref, u_ref


def level_model(plant: Plant):
    """State-space model from the command level to the *level coordinate* of the output.

    ``plant.to_state_space()`` with ``Ψ = 1`` and no level table: the angle is the
    static map :meth:`Plant.angle_of_level` of this output, linear within an increment.
    This is the model ``pwm_lqr`` samples (ZOH) and designs its LQR gain on.

    Examples
    --------
    >>> import control, qcontrol as qc
    >>> from qcontrol.synth.pwm import level_model
    >>> round(float(control.dcgain(level_model(qc.Plant.thesis(order=3)))), 12)
    1.0
    """
    return plant.replace(degrees_per_level=1.0, level_angles_deg=None).to_state_space()


def lqr_gain(plant: Plant, *, sample_rate_hz: float = 1000.0, weight_position: float = 1e3,
             weight_input: float = 1.0) -> np.ndarray:
    """The PWM-LQR gain: :func:`control.dlqr` on the ZOH :func:`level_model` (eq 39).

    ``Q_opt = weight_position · CᵀC`` (the level error squared), ``R_opt =
    weight_input``; ``S_opt`` is the Riccati solution, so the infinite-horizon gain is
    the finite-horizon optimum of eq 39.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.synth.pwm import lqr_gain
    >>> lqr_gain(qc.Plant.thesis()).shape
    (1, 2)
    """
    import control

    system = level_model(plant)
    c = np.asarray(system.C, dtype=float)
    discrete = control.sample_system(system, 1.0 / sample_rate_hz, method="zoh")
    q = weight_position * (c.T @ c)  # eq 39: Q_opt on the level error
    r = np.array([[weight_input]])  # eq 39: R_opt
    k_gain, _, _ = control.dlqr(discrete, q, r)  # S_opt = Riccati solution (infinite horizon)
    return np.asarray(k_gain, dtype=float)


def sample_instants(duration: float, sample_rate_hz: float) -> tuple[np.ndarray, np.ndarray]:
    """Start instants and lengths of the controller's samples over ``[0, duration]``.

    Samples are ``1/sample_rate_hz`` long; when ``duration`` is not a whole number of
    them the last one is the partial sample that ends exactly at ``duration`` (the
    motion's end, where the final level is held).  A duration shorter than one sample
    is refused.

    Examples
    --------
    >>> from qcontrol.synth.pwm import sample_instants
    >>> starts, lengths = sample_instants(0.0035, 1000.0)
    >>> starts.round(6).tolist(), lengths.round(6).tolist()
    ([0.0, 0.001, 0.002, 0.003], [0.001, 0.001, 0.001, 0.0005])
    >>> sample_instants(0.0005, 1000.0)
    Traceback (most recent call last):
    ...
    ValueError: duration=0.0005 s is shorter than one controller sample (1/sample_rate_hz = 0.001 s)
    """
    step = 1.0 / sample_rate_hz
    if duration < step * (1.0 - 1e-9):
        raise ValueError(f"{duration=} s is shorter than one controller sample "
                         f"(1/sample_rate_hz = {step:g} s)")
    count = max(1, math.ceil(duration * sample_rate_hz - 1e-9))  # the last may be partial
    starts = np.arange(count) * step
    lengths = np.minimum(step, duration - starts)
    lengths[-1] = duration - starts[-1]  # ends exactly at the motion's end
    return starts, lengths


def design_pwm_lqr(plant: Plant, task: PursuitTask, options: Mapping[str, Any]) -> Timeline:
    """Registry entry of :func:`pwm_lqr`.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.synth import get_method
    >>> from qcontrol.synth.pursuit import make_task
    >>> p = qc.Plant.thesis()
    >>> tl = get_method("pwm_lqr")(p, make_task(p, "ramp", duration=0.23))
    >>> bool(tl.n_switches > 100), int(tl.levels.min()), int(tl.levels.max())
    (True, 0, 1)
    """
    direction = increment(task)
    model = plant.for_move(task.start_level, task.target_level)
    rate_hz = float(options.get("sample_rate_hz", 1000.0))
    step = 1.0 / rate_hz
    tick = float(options.get("tick_s", 1e-5))
    if not 0 < tick <= step:
        raise ValueError(f"tick_s={tick!r} must be in (0, 1/sample_rate_hz = {step!r}]")
    weight_position = float(options.get("weight_position", DEFAULT_WEIGHT_POSITION))
    weight_input = float(options.get("weight_input", 1.0))
    system = level_model(model)
    a, b, c = (np.asarray(m, dtype=float) for m in (system.A, system.B, system.C))
    k_gain = lqr_gain(model, sample_rate_hz=rate_hz, weight_position=weight_position,
                      weight_input=weight_input)
    desired = desired_motion(model, task, lag_compensation=False)  # checks eq 47's range
    span = float(model.angle_of_level(task.target_level) - model.angle_of_level(task.start_level))
    times, lengths = sample_instants(task.duration, rate_hz)
    x_ref, u_ref = _reference_trajectory(  # the level p = p_k + direction · x (normalised)
        a, b, c, lambda t: task.start_level + direction * desired(t),
        lambda t: direction * task.profile.derivative(t) / span, times, task.duration)
    lo, hi = sorted((task.start_level, task.target_level))
    hold = _HoldMaps(a, b, step, tick)
    rest = np.zeros(a.shape[0])
    rest[0] = task.start_level
    x = np.linalg.solve(_observability(a, c), rest)  # at rest on the start level
    event_times: list[float] = []
    event_levels: list[int] = []
    for k, (t, length) in enumerate(zip(times.tolist(), lengths.tolist(), strict=True)):
        wanted = float(u_ref[k] - (k_gain @ (x - x_ref[:, k])).item())  # ũ_k = u_ref − K(x − x_ref)
        wanted = min(max(wanted, lo), hi)
        base = int(np.floor(wanted))
        # duty on the tick grid; the ON part stays inside the sample (a partial last one too)
        ticks = min(round((wanted - base) * length / tick), math.floor(length / tick + 1e-9))
        if base >= hi or ticks == 0:
            base, ticks = min(base, hi), 0
        elif ticks * tick > length * (1.0 - _EDGE):
            base, ticks = base + 1, 0
        if ticks:  # PWM inside the sample: ⌊ũ⌋+1 for `ticks` ticks, then ⌊ũ⌋
            event_times += [t, t + ticks * tick]
            event_levels += [base + 1, base]
            x = hold.apply(length - ticks * tick, hold.apply(ticks * tick, x, base + 1), base)
        else:
            event_times.append(t)
            event_levels.append(base)
            x = hold.apply(length, x, base)
    settle_level = options.get("settle_level", "nearest")
    final = task.start_level + direction * settle_side(desired, settle_level)
    event_times.append(task.duration)
    event_levels.append(final)
    levels = np.asarray(event_levels)
    deltas = np.diff(np.concatenate(([task.start_level], levels)))
    keep = deltas != 0
    return Timeline(
        times=np.asarray(event_times)[keep], deltas=deltas[keep], initial_level=task.start_level,
        min_level=plant.min_level, max_level=plant.max_level, exposures=(task.window,),
        plant=model,
        meta={"method": "pwm_lqr", "sample_rate_hz": rate_hz,
              "weight_position": weight_position, "weight_input": weight_input,
              "lqr_gain": k_gain.reshape(-1).tolist(), "lqr_model": "level coordinate (Psi = 1)",
              "tick_s": tick, "samples": int(times.size), "settle_level": settle_level,
              "last_sample_s": float(lengths[-1]),
              "quantizer": "leading-edge PWM per sample, duty on the tick grid"},
    )


OPEN_LOOP_METHOD = Method(
    name="pwm_open_loop",
    summary="open-loop PWM: Algorithm 1's ON grid, pulse width linear in the target (Table 13)",
    tasks=frozenset({"pursuit"}),
    design=design_pwm_open_loop,
    options=(
        Option("pulses", int, None, "pulses over the duration (default: the task's pulses)",
               minimum=1, optional=True),
        Option("lag_compensation", bool, False, "apply eq 42 to the targets (the thesis's "
               "PWM does not)"),
        Option("settle_level", str, "nearest", "level held after the motion: 'nearest' end "
               "of the increment to the profile's end (default), or 'target' (as the "
               "pursuit's tail, eq 64)", choices=SETTLE_LEVELS),
    ),
    model="no dynamics (duty = target fraction of the level)",
)

LQR_METHOD = Method(
    name="pwm_lqr",
    summary="LQR feedback (eq 39, dlqr at 1 kHz) with PWM quantization of the input (Fig 73)",
    tasks=frozenset({"pursuit"}),
    design=design_pwm_lqr,
    options=(
        Option("sample_rate_hz", float, 1000.0, "controller sampling rate", minimum=50.0),
        Option("weight_position", float, DEFAULT_WEIGHT_POSITION, "Q_opt weight on the level "
               "error (levels^2; default: best mean RMS on Table 13 over 1e0..1e6)",
               minimum=0.0),
        Option("weight_input", float, 1.0, "R_opt weight on the input (levels^2)",
               minimum=1e-12),
        Option("tick_s", float, 1e-5, "PWM time resolution (the 100 kHz controller's 10 us tick)",
               minimum=1e-9),
        Option("settle_level", str, "nearest", "level held after the motion: 'nearest' end "
               "of the increment to the profile's end (default), or 'target' (as the "
               "pursuit's tail, eq 64)", choices=SETTLE_LEVELS),
    ),
    model="the plant's state-space model (python-control), ZOH at the sampling rate",
)


_SHARED_PARAMETERS = """plant : Plant
        Second- or third-order model; the command is evaluated on it (no design model).
    profile : Profile, callable or str
        Desired angle in degrees above the start level on ``[0, duration]`` (a callable
        may be vectorised or scalar), or a shape name of
        :data:`qcontrol.profiles.SHAPES`; it must stay within the increment (eq 47).
    duration : float, optional
        Desired-motion time in seconds (required unless ``profile`` is a Profile).
    start_level, target_level : int
        The increment ``Θ_k -> Θ_k+1`` (one level apart).
    settle_level : {"nearest", "target"}
        Level held from ``duration`` on: ``"nearest"`` (default) the end of the increment
        nearer the profile's final value (a half sine holds ``start_level``);
        ``"target"`` always ``target_level``, like the default of
        :func:`qcontrol.pursuit` (whose tail lands there by the thesis's eq 64)."""


def pwm_open_loop(
    plant: Plant,
    profile: ProfileLike,
    *,
    duration: float | None = None,
    start_level: int = 0,
    target_level: int = 1,
    pulses: int | None = None,
    exposure: Exposure | tuple[float, float] | None = None,
    lag_compensation: bool = False,
    settle_level: str = "nearest",
    amplitude: float | None = None,
    velocity: float | None = None,
    units: str | None = None,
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
    >>> tl = qc.pwm_open_loop(p3, "half_triangle", duration=0.36, pulses=20)
    >>> tl.meta["pulses"], int(tl.final_level)
    (20, 0)
    >>> part = qc.pwm_open_loop(p3, "ramp", duration=0.2, pulses=4, amplitude=0.4)
    >>> [round(float(w), 4) for w in part.times[1::2] - part.times[::2]]  # 10..40 % of 50 ms
    [0.005, 0.01, 0.015, 0.02]
    """
    task = make_task(plant, profile, duration=duration, start_level=start_level,
                     target_level=target_level, pulses=pulses, exposure=exposure,
                     amplitude=amplitude, velocity=velocity, units=units)
    return OPEN_LOOP_METHOD(plant, task, lag_compensation=lag_compensation,
                            settle_level=settle_level)


def pwm_lqr(
    plant: Plant,
    profile: ProfileLike,
    *,
    duration: float | None = None,
    start_level: int = 0,
    target_level: int = 1,
    exposure: Exposure | tuple[float, float] | None = None,
    sample_rate_hz: float = 1000.0,
    weight_position: float = DEFAULT_WEIGHT_POSITION,
    weight_input: float = 1.0,
    tick_s: float = 1e-5,
    settle_level: str = "nearest",
    amplitude: float | None = None,
    velocity: float | None = None,
    units: str | None = None,
) -> Timeline:
    """LQR feedback with PWM-quantized input at ``sample_rate_hz`` (Fig 73).

    :func:`lqr_gain` on the :func:`level_model` sampled at ``sample_rate_hz``; the
    feedback ``ũ_k = u_ref,k − K (x_k − x_ref,k)`` is quantized by leading-edge PWM
    within each sample and the plant state is propagated exactly under the quantized
    input (see the module docstring).

    Parameters
    ----------
    {shared}
    exposure : Exposure or (start, end), optional
        Image-acquisition window recorded in the timeline (default the whole duration).
    sample_rate_hz : float
        Controller sampling rate (default 1 kHz, Fig 73).  A ``duration`` that is not a
        whole number of samples ends with a partial sample (PWM within it as in the
        others), so the command covers exactly ``[0, duration]``; a duration shorter
        than one sample is a ``ValueError`` (:func:`sample_instants`).
    weight_position : float
        ``Q_opt`` weight of the squared level error (eq 39).  The default
        (:data:`DEFAULT_WEIGHT_POSITION`, 1e3) has the smallest mean RMS over the four
        Table 13 profiles on :data:`WEIGHT_GRID` (:func:`lqr_weight_sweep`); it is used
        for every profile.
    weight_input : float
        ``R_opt`` weight of the squared input (levels²).
    tick_s : float
        PWM time resolution (the 100 kHz controller's 10 µs tick).
    amplitude, velocity, units
        Size of a named shape, as for :func:`qcontrol.pursuit`.

    Returns
    -------
    Timeline
        High-frequency switching within the increment; ``meta`` records the rate,
        weights, gain (level coordinate) and quantizer.

    Examples
    --------
    >>> import qcontrol as qc
    >>> p3 = qc.Plant.thesis(order=3)
    >>> tl = qc.pwm_lqr(p3, "half_sine", duration=0.407)
    >>> bool(tl.n_switches > 50)  # high-frequency switching (Fig 73b)
    True
    """
    task = make_task(plant, profile, duration=duration, start_level=start_level,
                     target_level=target_level, exposure=exposure, amplitude=amplitude,
                     velocity=velocity, units=units)
    return LQR_METHOD(plant, task, sample_rate_hz=sample_rate_hz,
                      weight_position=weight_position, weight_input=weight_input, tick_s=tick_s,
                      settle_level=settle_level)


pwm_open_loop.__doc__ = pwm_open_loop.__doc__.replace("{shared}", _SHARED_PARAMETERS)
pwm_lqr.__doc__ = pwm_lqr.__doc__.replace("{shared}", _SHARED_PARAMETERS)


@dataclass(frozen=True)
class WeightSweep:
    """RMS error and switch count of :func:`pwm_lqr` per ``weight_position``.

    Attributes
    ----------
    weights : tuple of float
        The grid.
    rms_deg : tuple of float
        RMS error over the task's window on the plant (degrees), per weight.
    switches : tuple of int
        ``Timeline.n_switches`` per weight.

    Examples
    --------
    >>> from qcontrol.synth.pwm import WeightSweep
    >>> sweep = WeightSweep(weights=(1e2, 1e3, 1e4), rms_deg=(0.05, 0.03, 0.04), switches=(40, 52, 61))
    >>> sweep.best
    1000.0
    """

    weights: tuple[float, ...]
    rms_deg: tuple[float, ...]
    switches: tuple[int, ...]

    @property
    def best(self) -> float:
        """The weight with the smallest RMS error (the first one on a tie)."""
        return self.weights[int(np.argmin(self.rms_deg))]


def lqr_weight_sweep(plant: Plant, task: PursuitTask,
                     weights: tuple[float, ...] = WEIGHT_GRID, **options: Any) -> WeightSweep:
    """Run :func:`pwm_lqr` for every ``weight_position`` of ``weights`` on ``task``.

    The documented default :data:`DEFAULT_WEIGHT_POSITION` is the weight of
    :data:`WEIGHT_GRID` with the smallest mean of ``rms_deg`` over the sweeps of the four
    Table 13 tasks (``scenarios/table13_test*.yaml``, 3rd-order plant);
    ``python benchmarks/bench_pursuit.py --lqr-weights`` prints them and the Fig 73 ramp.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.synth.pursuit import make_task
    >>> from qcontrol.synth.pwm import lqr_weight_sweep
    >>> p = qc.Plant.thesis()
    >>> sweep = lqr_weight_sweep(p, make_task(p, "ramp", duration=0.229), (1e2, 1e4))
    >>> len(sweep.rms_deg), sweep.best in (1e2, 1e4)
    (2, True)
    """
    start_angle = float(plant.angle_of_level(task.start_level))
    window = (task.window.start, task.window.end)
    rms: list[float] = []
    switches: list[int] = []
    for weight in weights:
        command = LQR_METHOD(plant, task, weight_position=weight, **options)
        rms.append(float(rms_error(plant, command, lambda t: start_angle + task.profile(t),
                                   window)))
        switches.append(int(command.n_switches))
    return WeightSweep(tuple(float(w) for w in weights), tuple(rms), tuple(switches))
