"""PWM-LQR (Fig 73): a discrete LQR on the zero-order-hold model whose continuous input is
quantized to whole levels by PWM inside every sample; see :mod:`qcontrol.synth.pwm`."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from scipy.linalg import expm

from qcontrol.plant import Plant
from qcontrol.synth.base import Method, PursuitTask
from qcontrol.synth.options import takes_options
from qcontrol.synth.pursuit.targets import (
    ProfileLike,
    desired_motion,
    increment,
    make_task,
    renamed_duration,
    settle_side,
)
from qcontrol.synth.pwm.options import (
    DUTY_EDGE,
    SHARED_PARAMETERS,
    LqrOptions,
)
from qcontrol.timeline import Exposure, Timeline

__all__ = ["LQR_METHOD", "level_model", "lqr_gain", "pwm_lqr", "reference_trajectory",
           "sample_instants"]


def _observability(a: np.ndarray, c: np.ndarray) -> np.ndarray:
    """``[C; CA; …; CAⁿ⁻¹]``: maps the state to the output and its derivatives."""
    rows = [c]
    for _ in range(a.shape[0] - 1):
        rows.append(rows[-1] @ a)
    return np.vstack(rows)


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


def reference_trajectory(
    a: np.ndarray, b: np.ndarray, c: np.ndarray,
    level: Callable[[np.ndarray], np.ndarray], rate: Callable[[np.ndarray], np.ndarray],
    times: np.ndarray, end: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Reference states at the sample ``times`` and inputs averaged over each sample.

    Model inversion; the last sample ends at ``end`` (it may be a partial one).
    ``level`` and ``rate`` are the reference output (the level coordinate) and its
    first derivative; higher derivatives are finite differences on a 0.1 ms grid.
    Used by PWM-LQR and the MPC peer (:mod:`qcontrol.synth.mpc`).

    Examples
    --------
    >>> import numpy as np, qcontrol as qc
    >>> from qcontrol.synth.pwm.lqr import level_model, reference_trajectory
    >>> s = level_model(qc.Plant.thesis())
    >>> a, b, c = (np.asarray(m, dtype=float) for m in (s.A, s.B, s.C))
    >>> x, u = reference_trajectory(a, b, c, lambda t: 0 * t + 1.0, lambda t: 0 * t,
    ...                             np.arange(3) * 1e-3, 3e-3)
    >>> x[0].round(9).tolist(), u.round(9).tolist()   # resting on level 1: state and input
    ([1.0, 1.0, 1.0], [1.0, 1.0, 1.0])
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


def _design(plant: Plant, task: PursuitTask, options: LqrOptions) -> Timeline:
    """Registry entry of :func:`pwm_lqr`.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.synth import get_method
    >>> from qcontrol.synth.pursuit import make_task
    >>> p = qc.Plant.thesis()
    >>> tl = get_method("pwm_lqr")(p, make_task(p, "ramp", duration_s=0.23))
    >>> bool(tl.n_switches > 100), int(tl.levels.min()), int(tl.levels.max())
    (True, 0, 1)
    """
    direction = increment(task)
    model = plant.for_move(task.start_level, task.target_level)
    rate_hz = options.sample_rate_hz
    step = 1.0 / rate_hz
    tick = options.tick_s
    if not 0 < tick <= step:
        raise ValueError(f"tick_s={tick!r} must be in (0, 1/sample_rate_hz = {step!r}]")
    weight_position = options.weight_position
    weight_input = options.weight_input
    system = level_model(model)
    a, b, c = (np.asarray(m, dtype=float) for m in (system.A, system.B, system.C))
    k_gain = lqr_gain(model, sample_rate_hz=rate_hz, weight_position=weight_position,
                      weight_input=weight_input)
    desired = desired_motion(model, task, lag_compensation=False)  # checks eq 47's range
    span = float(model.angle_of_level(task.target_level) - model.angle_of_level(task.start_level))
    times, lengths = sample_instants(task.duration, rate_hz)
    x_ref, u_ref = reference_trajectory(  # the level p = p_k + direction · x (normalised)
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
        elif ticks * tick > length * (1.0 - DUTY_EDGE):
            base, ticks = base + 1, 0
        if ticks:  # PWM inside the sample: ⌊ũ⌋+1 for `ticks` ticks, then ⌊ũ⌋
            event_times += [t, t + ticks * tick]
            event_levels += [base + 1, base]
            x = hold.apply(length - ticks * tick, hold.apply(ticks * tick, x, base + 1), base)
        else:
            event_times.append(t)
            event_levels.append(base)
            x = hold.apply(length, x, base)
    settle_level = options.settle_level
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


@takes_options(LqrOptions)
def pwm_lqr(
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
    options: LqrOptions,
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
        Table 13 profiles on :data:`~qcontrol.synth.pwm.WEIGHT_GRID`
        (:func:`~qcontrol.synth.pwm.lqr_weight_sweep`); it is used for every profile.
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
    >>> tl = qc.pwm_lqr(p3, "half_sine", duration_s=0.407)
    >>> bool(tl.n_switches > 50)  # high-frequency switching (Fig 73b)
    True
    """
    duration_s = renamed_duration(duration_s, duration, where="pwm_lqr", stacklevel=4)
    task = make_task(plant, profile, duration_s=duration_s, start_level=start_level,
                     target_level=target_level, exposure=exposure, amplitude=amplitude,
                     velocity=velocity, units=units)
    return _design(plant, task, options)


pwm_lqr.__doc__ = pwm_lqr.__doc__.replace("{shared}", SHARED_PARAMETERS)


LQR_METHOD = Method(
    name="pwm_lqr",
    summary="LQR feedback (eq 39, dlqr at 1 kHz) with PWM quantization of the input (Fig 73)",
    tasks=frozenset({"pursuit"}),
    design=_design,
    options_type=LqrOptions,
    model="the plant's state-space model (python-control), ZOH at the sampling rate",
)
