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

Both return :class:`~qcontrol.Timeline`, so every metric and plot applies.  Both assume
the linear angle map ``Θ = Ψ p`` (eq 36) and keep the levels within the increment
(eq 47's bounds).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from scipy.linalg import expm

from qcontrol.plant import Plant
from qcontrol.synth.base import Method, Option, PursuitTask
from qcontrol.synth.pursuit.targets import (
    ProfileLike,
    desired_motion,
    increment,
    make_task,
    on_grid,
    task_pulses,
)
from qcontrol.timeline import Exposure, Timeline

__all__ = [
    "LQR_METHOD",
    "OPEN_LOOP_METHOD",
    "design_pwm_lqr",
    "design_pwm_open_loop",
    "pwm_lqr",
    "pwm_open_loop",
]

_EDGE = 1e-9  # duty fractions closer than this to 0 or 1 are rounded (no sub-ns pulses)


def _hold_final(x_final: float) -> int:
    """Normalised level held after the motion: the nearer end of the increment."""
    return 1 if x_final >= 0.5 else 0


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
    if _hold_final(float(desired(task.duration))):
        times.append(task.duration)
        deltas.append(1)
    return Timeline.from_steps(
        times, [d * direction for d in deltas], initial_level=task.start_level,
        min_level=plant.min_level, max_level=plant.max_level, exposures=(task.window,),
        plant=model,
        meta={"method": "pwm_open_loop", "pulses": pulses, "lag_compensation": lag,
              "control_frequency_hz": pulses / task.duration},
    )


def _augmented(a: np.ndarray, b: np.ndarray, span: float) -> tuple[np.ndarray, np.ndarray]:
    """``(e^{A τ}, ∫₀^τ e^{A s} ds B)`` by one matrix exponential of ``[[A, B], [0, 0]]``."""
    n = a.shape[0]
    block = np.zeros((n + 1, n + 1))
    block[:n, :n] = a
    block[:n, n:] = b
    full = expm(block * span)
    return full[:n, :n], full[:n, n:]


def _reference_trajectory(a, b, c, angle, rate, times: np.ndarray, step: float):
    """Reference states at ``times`` and inputs averaged over each sample (model inversion)."""
    n = a.shape[0]
    fine = np.arange(times[0], times[-1] + step + 1e-12, 1e-4)
    derivatives = [angle(fine), rate(fine)]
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
    import control

    direction = increment(task)
    model = plant.for_move(task.start_level, task.target_level)
    rate_hz = float(options.get("sample_rate_hz", 1000.0))
    step = 1.0 / rate_hz
    tick = float(options.get("tick_s", 1e-5))
    if not 0 < tick <= step:
        raise ValueError(f"tick_s={tick!r} must be in (0, 1/sample_rate_hz = {step!r}]")
    system = model.to_state_space()
    a, b, c = (np.asarray(m, dtype=float) for m in (system.A, system.B, system.C))
    discrete = control.sample_system(system, step, method="zoh")
    psi = model.degrees_per_level
    q = float(options.get("weight_position", 1e4)) * (c.T @ c) / psi**2  # eq 39: Q_opt (levels²)
    q = q + 1e-9 * np.eye(a.shape[0])
    r = np.array([[float(options.get("weight_input", 1.0))]])  # eq 39: R_opt
    k_gain, _, _ = control.dlqr(discrete, q, r)  # S_opt = Riccati solution (infinite horizon)
    k_gain = np.asarray(k_gain, dtype=float)
    start_angle = float(model.angle_of_level(task.start_level))
    times = np.arange(int(round(task.duration * rate_hz))) * step
    x_ref, u_ref = _reference_trajectory(
        a, b, c, lambda t: start_angle + task.profile(t), task.profile.derivative, times, step)
    lo, hi = sorted((task.start_level, task.target_level))
    phi_full, gamma_full = _augmented(a, b, step)
    rest = np.zeros(a.shape[0])
    rest[0] = start_angle
    x = np.linalg.solve(_observability(a, c), rest)  # at rest on the start level
    event_times: list[float] = []
    event_levels: list[int] = []
    for k, t in enumerate(times.tolist()):
        wanted = float(u_ref[k] - (k_gain @ (x - x_ref[:, k])).item())  # ũ_k = u_ref − K(x − x_ref)
        wanted = min(max(wanted, lo), hi)
        base = int(np.floor(wanted))
        fraction = round((wanted - base) * step / tick) * tick / step  # duty on the tick grid
        if base >= hi or fraction < _EDGE:
            base, fraction = min(base, hi), 0.0
        elif fraction > 1.0 - _EDGE:
            base, fraction = base + 1, 0.0
        if fraction > 0.0:  # PWM inside the sample: ⌊ũ⌋+1 for fraction·T, then ⌊ũ⌋
            event_times += [t, t + fraction * step]
            event_levels += [base + 1, base]
            phi_on, gamma_on = _augmented(a, b, fraction * step)
            phi_off, gamma_off = _augmented(a, b, (1.0 - fraction) * step)
            x = phi_off @ (phi_on @ x + gamma_on[:, 0] * (base + 1)) + gamma_off[:, 0] * base
        else:
            event_times.append(t)
            event_levels.append(base)
            x = phi_full @ x + gamma_full[:, 0] * base
    final = task.start_level + direction * _hold_final(
        float(task.profile(task.duration)) / (direction * psi))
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
              "weight_position": float(options.get("weight_position", 1e4)),
              "weight_input": float(options.get("weight_input", 1.0)),
              "lqr_gain": k_gain.reshape(-1).tolist(), "tick_s": tick,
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
        Option("weight_position", float, 1e4, "Q_opt weight on the position error (levels^2)",
               minimum=0.0),
        Option("weight_input", float, 1.0, "R_opt weight on the input (levels^2)",
               minimum=1e-12),
        Option("tick_s", float, 1e-5, "PWM time resolution (the 100 kHz controller's 10 us tick)",
               minimum=1e-9),
    ),
    model="the plant's state-space model (python-control), ZOH at the sampling rate",
)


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
) -> Timeline:
    """Open-loop PWM with the same pulse grid as :func:`qcontrol.pursuit` (Table 13).

    Examples
    --------
    >>> import qcontrol as qc
    >>> p3 = qc.Plant.thesis(order=3)
    >>> tl = qc.pwm_open_loop(p3, "half_triangle", duration=0.36, pulses=20)
    >>> tl.meta["pulses"], int(tl.final_level)
    (20, 0)
    """
    task = make_task(plant, profile, duration=duration, start_level=start_level,
                     target_level=target_level, pulses=pulses, exposure=exposure)
    return OPEN_LOOP_METHOD(plant, task, lag_compensation=lag_compensation)


def pwm_lqr(
    plant: Plant,
    profile: ProfileLike,
    *,
    duration: float | None = None,
    start_level: int = 0,
    target_level: int = 1,
    exposure: Exposure | tuple[float, float] | None = None,
    sample_rate_hz: float = 1000.0,
    weight_position: float = 1e4,
    weight_input: float = 1.0,
    tick_s: float = 1e-5,
) -> Timeline:
    """LQR feedback with PWM-quantized input at ``sample_rate_hz`` (Fig 73).

    Examples
    --------
    >>> import qcontrol as qc
    >>> p3 = qc.Plant.thesis(order=3)
    >>> tl = qc.pwm_lqr(p3, "half_sine", duration=0.407)
    >>> bool(tl.n_switches > 50)  # high-frequency switching (Fig 73b)
    True
    """
    task = make_task(plant, profile, duration=duration, start_level=start_level,
                     target_level=target_level, exposure=exposure)
    return LQR_METHOD(plant, task, sample_rate_hz=sample_rate_hz,
                      weight_position=weight_position, weight_input=weight_input, tick_s=tick_s)
