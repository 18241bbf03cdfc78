"""The MPC pursuit tracker: constrained MPC on the design model, quantized to whole levels."""

from __future__ import annotations

import time

import numpy as np

from qcontrol.plant import Plant
from qcontrol.synth.base import Method, PursuitTask, SolverError
from qcontrol.synth.mpc.options import MpcOptions
from qcontrol.synth.mpc.problem import MpcProblem
from qcontrol.synth.options import takes_options
from qcontrol.synth.pursuit.targets import (
    ProfileLike,
    desired_motion,
    increment,
    make_task,
    settle_side,
)
from qcontrol.synth.pwm.lqr import level_model, reference_trajectory, sample_instants
from qcontrol.timeline import Exposure, Timeline

__all__ = ["MPC_METHOD", "mpc"]


def _zoh(a: np.ndarray, b: np.ndarray, span: float) -> tuple[np.ndarray, np.ndarray]:
    from scipy.linalg import expm

    n = a.shape[0]
    block = np.zeros((n + 1, n + 1))
    block[:n, :n], block[:n, n:] = a, b
    full = expm(block * span)
    return full[:n, :n], full[:n, n]


def _riccati(phi: np.ndarray, gamma: np.ndarray, q: np.ndarray, r: float) -> np.ndarray:
    from scipy.linalg import solve_discrete_are

    return solve_discrete_are(phi, gamma.reshape(-1, 1), q, np.array([[r]]))


def _design(plant: Plant, task: PursuitTask, options: MpcOptions) -> Timeline:
    """Registry entry of :func:`mpc`.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.synth import get_method
    >>> from qcontrol.synth.pursuit import make_task
    >>> p = qc.Plant.thesis()
    >>> tl = get_method("mpc")(p, make_task(p, "ramp", duration_s=0.05, amplitude=0.5))
    >>> int(tl.levels.min()), int(tl.levels.max()), tl.meta["quantizer"]
    (0, 1, 'nearest')
    """
    direction = increment(task)
    model = plant.for_move(task.start_level, task.target_level)
    rate = options.sample_rate_hz
    step = 1.0 / rate
    system = level_model(model)
    a, b, c = (np.asarray(m, dtype=float) for m in (system.A, system.B, system.C))
    phi, gamma = _zoh(a, b, step)
    q_state = options.weight_position * (c.T @ c)  # the level error squared (as PWM-LQR)
    terminal = _riccati(phi, gamma, q_state, options.weight_input)
    lo, hi = sorted((task.start_level, task.target_level))
    problem = MpcProblem(phi, gamma, q_state, terminal, options.weight_input, options.horizon,
                         (float(lo), float(hi)))
    desired = desired_motion(model, task, lag_compensation=False)  # checks eq 47's range
    final = task.start_level + direction * settle_side(desired, options.settle_level)
    span = float(model.angle_of_level(task.target_level) - model.angle_of_level(task.start_level))
    times, lengths = sample_instants(task.duration, rate)
    horizon = options.horizon
    # references on the samples and the horizon past the end (resting on the final level)
    x_ref, u_ref = reference_trajectory(
        a, b, c, lambda t: task.start_level + direction * desired(np.minimum(t, task.duration)),
        lambda t: np.where(t <= task.duration,
                           direction * task.profile.derivative(np.minimum(t, task.duration)) / span,
                           0.0),
        times, task.duration)
    rest = -np.linalg.solve(a, b).reshape(-1)
    pad = horizon + 1
    x_ref = np.hstack([x_ref, np.outer(rest * final, np.ones(pad))]).T  # (samples + pad, n)
    u_ref = np.concatenate([u_ref, np.full(pad, float(final))])
    x = rest * task.start_level
    accumulated = 0.0  # ΣΔ: quantization error carried to the next sample
    levels: list[int] = []
    solve_times: list[float] = []
    for k, length in enumerate(lengths.tolist()):
        started = time.perf_counter()
        inputs, status = problem.solve(x, x_ref[k + 1:k + 1 + horizon], u_ref[k:k + horizon])
        solve_times.append(time.perf_counter() - started)
        if status != "Solved":
            raise SolverError(f"MPC sample {k} (t = {times[k]:.4f} s) for {task.label!r}: CLARABEL "
                              f"stopped with status {status} (no optimum)", solver="CLARABEL",
                              status=status)
        wanted = float(inputs[0])
        if options.quantizer == "sigma_delta":
            level = int(np.clip(np.rint(wanted + accumulated), lo, hi))
            accumulated += wanted - level
        else:
            level = int(np.clip(np.rint(wanted), lo, hi))
        levels.append(level)
        hold_phi, hold_gamma = (phi, gamma) if abs(length - step) < 1e-12 else _zoh(a, b, length)
        x = hold_phi @ x + hold_gamma * level  # the plant under the quantized level, exactly
    event_times = np.append(times, task.duration)
    event_levels = np.asarray(levels + [final])
    deltas = np.diff(np.concatenate(([task.start_level], event_levels)))
    keep = deltas != 0
    durations = np.asarray(solve_times)
    return Timeline(
        times=event_times[keep], deltas=deltas[keep], initial_level=task.start_level,
        min_level=plant.min_level, max_level=plant.max_level, exposures=(task.window,),
        plant=model,
        meta={"method": "mpc", "sample_rate_hz": rate, "horizon": horizon,
              "weight_position": options.weight_position, "weight_input": options.weight_input,
              "quantizer": options.quantizer, "settle_level": options.settle_level,
              "mpc_model": "level coordinate (Psi = 1), ZOH at the sampling rate",
              "terminal_cost": "discrete Riccati solution of the same weights",
              "solver": "Clarabel (condensed QP, q updated per sample)",
              "samples": int(times.size),
              # measured, so not part of the command's identity (times and deltas are)
              "solve_time_s": {"median": float(np.median(durations)),
                               "p95": float(np.percentile(durations, 95)),
                               "max": float(durations.max())}},
    )


@takes_options(MpcOptions)
def mpc(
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
    options: MpcOptions,
) -> Timeline:
    """Constrained linear MPC with the level bounds as hard input constraints, quantized.

    Each sample solves the box-constrained QP of :class:`MpcProblem` on the ZOH
    :func:`~qcontrol.synth.pwm.level_model` of ``plant`` (the model it is evaluated
    on, as PWM-LQR), applies the first input rounded to a whole level (``quantizer``:
    nearest, or first-order ΣΔ error feedback) for the whole sample, propagates the
    plant state exactly under that level and feeds it back at the next sample.  After
    the motion it holds the level of ``settle_level``.

    Parameters
    ----------
    plant : Plant
        Second- or third-order model (design and evaluation).
    profile : Profile, callable or str
        Desired angle above the start level, as for :func:`qcontrol.pursuit`.
    duration_s, start_level, target_level, exposure, amplitude, velocity, units
        As for :func:`qcontrol.pwm_lqr`.

    Returns
    -------
    Timeline
        Levels within the increment, at most one switch per sample; ``meta`` records the
        settings and the measured solve time per sample (``solve_time_s``).

    Raises
    ------
    SolverError
        Clarabel did not solve a sample's QP (names the task, the sample and the status).

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.synth.mpc import mpc
    >>> tl = mpc(qc.Plant.thesis(order=3), "half_sine", duration_s=0.1, amplitude=0.5)
    >>> tl.meta["horizon"], int(tl.levels.max()) <= 1
    (30, True)
    """
    task = make_task(plant, profile, duration_s=duration_s, start_level=start_level,
                     target_level=target_level, exposure=exposure, amplitude=amplitude,
                     velocity=velocity, units=units)
    return _design(plant, task, options)


MPC_METHOD = Method(
    name="mpc",
    summary="constrained linear MPC (Clarabel, level bounds as hard input limits) quantized to "
            "whole levels per sample (nearest or sigma-delta)",
    tasks=frozenset({"pursuit"}),
    design=_design,
    options_type=MpcOptions,
    model="the plant's level model, ZOH at the sampling rate (as PWM-LQR)",
)
