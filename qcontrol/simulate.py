"""Exact response of a plant to a switching command (superposition of step responses).

The response is the closed-form superposition of eqs 6 / 43 (second order) and eq 41
(third order), written once for any plant through its modes (:meth:`Plant.modes`):

``y(t) = p0 + Σᵢ Aᵢ [1 + Σₖ Re(cₖ e^{sₖ (t − tᵢ)})] 1(t − tᵢ)``  (level coordinate)

Evaluated naively this costs ``O(len(t) · n_switches)``.  Instead the *modal state*
``wₖ,ⱼ = Σ_{i ≤ j} Aᵢ e^{sₖ (tⱼ − tᵢ)}`` is carried from switch to switch
(``wₖ,ⱼ = wₖ,ⱼ₋₁ e^{sₖ (tⱼ − tⱼ₋₁)} + Aⱼ``, only decaying factors, so it is stable for
any duration) and every sample needs just the state of the last switch before it:
``O(len(t) + n_switches)``.  The plant starts at rest at the initial level.

The same modal state after the last switch *is* the residual vibration (eqs 62–63 with
damping): ``Σ Aᵢ e^{−ζωn(t_N − tᵢ)} e^{−jωd(t_N − tᵢ)}``, so it is computed exactly, not
read off a simulated trace.
"""

from __future__ import annotations

import cmath
import math
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

from qcontrol.plant import Plant, require_plant

__all__ = [
    "Command",
    "Residual",
    "Response",
    "level_response",
    "modal_states",
    "residual",
    "simulate",
    "velocity",
]


@runtime_checkable
class Command(Protocol):
    """Anything with step ``times``, step sizes ``deltas`` and an ``initial_level``.

    :class:`qcontrol.Timeline` is the implementable (integer) command; reference shapers
    with non-integer amplitudes (continuous ZV/ZVD) satisfy the same protocol.
    """

    times: np.ndarray
    deltas: np.ndarray
    initial_level: float


def modal_states(plant: Plant, times: np.ndarray, deltas: np.ndarray) -> np.ndarray:
    """Modal state after every switch, shape ``(n_switches, n_modes)`` (complex).

    Column ``k`` is ``Σ_{i ≤ j} Aᵢ e^{sₖ (tⱼ − tᵢ)}`` for mode ``k`` of
    :meth:`Plant.modes`.

    Examples
    --------
    >>> import numpy as np, qcontrol as qc
    >>> p = qc.Plant.thesis()
    >>> half = np.pi / p.damped_frequency
    >>> from qcontrol.simulate import modal_states
    >>> w = modal_states(p, np.array([0.0, half]), np.array([1.0, 1.0]))
    >>> round(float(abs(w[-1, 0])), 3)  # 1 + e^{-σ·half}·e^{-jπ}: half cancelled
    0.456
    """
    times = np.asarray(times, dtype=float)
    deltas = np.asarray(deltas, dtype=float)
    modes = plant.modes()
    out = np.empty((times.size, len(modes)), dtype=complex)
    if times.size == 0:
        return out
    gaps = np.diff(times).tolist()
    amplitudes = deltas.tolist()
    for k, mode in enumerate(modes):
        decay = np.exp(mode.pole * np.asarray(gaps)).tolist()
        state = complex(amplitudes[0])
        column = [state]
        for factor, amplitude in zip(decay, amplitudes[1:], strict=True):
            state = state * factor + amplitude
            column.append(state)
        out[:, k] = column
    return out


def sample_times(t: object, name: str = "t") -> np.ndarray:
    """``t`` as a float array of sample times, else ``TypeError``/``ValueError`` naming it.

    A time that is not a real number (``None``, a string, an object) or is NaN has no
    response: it is refused rather than answered with NaN.

    Examples
    --------
    >>> from qcontrol.simulate import sample_times
    >>> sample_times([0, 0.5]).tolist()
    [0.0, 0.5]
    >>> sample_times(None)
    Traceback (most recent call last):
    ...
    TypeError: t=None must be a time or an array of times in seconds (real numbers); got NoneType
    """
    if t is None or isinstance(t, (str, bytes)):
        raise TypeError(f"{name}={t!r} must be a time or an array of times in seconds "
                        f"(real numbers); got {type(t).__name__}")
    try:
        times = np.asarray(t, dtype=float)
    except (TypeError, ValueError):
        shown = repr(t)
        shown = shown if len(shown) <= 60 else shown[:57] + "..."
        raise TypeError(f"{name}={shown} must be a time or an array of times in seconds "
                        f"(real numbers); got {type(t).__name__}") from None
    if np.isnan(times).any():
        raise ValueError(f"{name} contains NaN: every sample time must be a number of seconds")
    return times


class Response:
    """Reusable evaluator of one command on one plant (modal states computed once).

    ``Response(plant, command).angle(t)`` equals ``simulate(plant, command, t)``; use the
    object when the same response is sampled many times (root finding, metrics).  The
    plant is first reduced to the command's move (:meth:`Plant.for_command`, §3.2.2);
    :attr:`plant` is the linear model actually evaluated.

    Examples
    --------
    >>> import qcontrol as qc
    >>> r = qc.Response(qc.Plant.thesis(), qc.Timeline(times=[0.0], deltas=[2]))
    >>> float(r.levels(1.0).round(6)), float(r.angle(1.0).round(6))
    (2.0, 1.2814)
    """

    def __init__(self, plant: Plant, command: Command) -> None:
        plant = require_plant(plant).for_command(command)  # the plant-per-move rule (§3.2.2)
        self.plant = plant
        self.command = command
        self._times = np.asarray(command.times, dtype=float)
        deltas = np.asarray(command.deltas, dtype=float)
        self._initial = float(command.initial_level)
        self._levels = self._initial + np.cumsum(deltas)
        self._modes = plant.modes()
        self._states = modal_states(plant, self._times, deltas)

    @property
    def breakpoints(self) -> np.ndarray:
        """Switch instants (where derivatives of order >= order of the plant jump)."""
        return self._times

    def levels(self, t: np.ndarray | float, *, derivative: int = 0) -> np.ndarray:
        """Level coordinate (or its ``derivative``-th time derivative) at ``t``.

        Examples
        --------
        >>> import qcontrol as qc
        >>> r = qc.Response(qc.Plant.thesis(), qc.Timeline(times=[0.0], deltas=[2]))
        >>> r.levels([-0.1, 0.0, 5.0]).round(6).tolist()  # rest at 0, then settled at 2
        [0.0, 0.0, 2.0]
        >>> float(r.levels(0.0, derivative=1)), float(r.levels(0.0, derivative=2)) > 0  # rate 0, kick
        (0.0, True)
        """
        if derivative < 0:
            raise ValueError(f"derivative={derivative!r} must be >= 0")
        t = sample_times(t)
        flat = t.reshape(-1)
        out = np.zeros(flat.size) if derivative else np.full(flat.size, self._initial)
        if self._times.size == 0:
            return out.reshape(t.shape)
        index = np.searchsorted(self._times, flat, side="right") - 1
        active = index >= 0
        idx = index[active]
        since = flat[active] - self._times[idx]
        value = self._levels[idx] - self._initial if derivative == 0 else np.zeros(idx.size)
        for k, mode in enumerate(self._modes):
            gain = mode.coefficient * mode.pole**derivative
            value = value + (gain * self._states[idx, k] * np.exp(mode.pole * since)).real
        out[active] += value
        return out.reshape(t.shape)

    def angle(self, t: np.ndarray | float) -> np.ndarray:
        """Angle in degrees at ``t``.

        Examples
        --------
        >>> import numpy as np, qcontrol as qc
        >>> p = qc.Plant.thesis()
        >>> r = qc.Response(p, qc.Timeline(times=[0.0], deltas=[1]))
        >>> peak = np.pi / p.damped_frequency
        >>> round(float(r.angle(peak)), 4)  # Ψ·(1 + e^{-ζπ/√(1-ζ²)}) degrees
        0.9895
        """
        return self.plant.angle_of_level(self.levels(t))

    def velocity(self, t: np.ndarray | float) -> np.ndarray:
        """Angular velocity in degrees per second at ``t``.

        Examples
        --------
        >>> import numpy as np, qcontrol as qc
        >>> p = qc.Plant.thesis()
        >>> r = qc.Response(p, qc.Timeline(times=[0.0], deltas=[1]))
        >>> float(r.velocity(0.0)), abs(float(r.velocity(np.pi / p.damped_frequency))) < 1e-9  # rest, peak
        (0.0, True)
        >>> round(float(r.velocity(0.005)), 2)  # Ψ ωn/√(1−ζ²) e^{−σt} sin(ωd t), deg/s
        23.28
        """
        rate = self.levels(t, derivative=1)
        if self.plant.level_angles_deg is None:
            return self.plant.degrees_per_level * rate
        return self.plant.angle_slope(self.levels(t)) * rate


def level_response(
    plant: Plant,
    command: Command,
    t: np.ndarray | float,
    *,
    derivative: int = 0,
) -> np.ndarray:
    """Response in *level coordinate* (levels, before the angle map), or a derivative.

    Parameters
    ----------
    plant : Plant
        The model; the command's move picks its linear plant (:meth:`Plant.for_command`).
    command : Command
        Timeline or other step command.
    t : array_like
        Sample times in seconds (any shape, any order).
    derivative : int
        0 for the level coordinate, 1 for its rate (levels/s), 2 for acceleration, ...

    Examples
    --------
    >>> import qcontrol as qc
    >>> p = qc.Plant.thesis()
    >>> tl = qc.Timeline(times=[0.0], deltas=[1])
    >>> from qcontrol.simulate import level_response
    >>> float(level_response(p, tl, 10.0).round(9))
    1.0
    """
    return Response(plant, command).levels(t, derivative=derivative)


def simulate(plant: Plant, command: Command, t: np.ndarray | float) -> np.ndarray:
    """Angle in degrees at times ``t`` (exact closed form, from rest at the initial level).

    Parameters
    ----------
    plant : Plant
        The model; the command's move picks its linear plant (:meth:`Plant.for_command`,
        the amplitude rule of §3.2.2), and its angle map (Ψ or level table) converts
        levels to degrees.
    command : Command
        A :class:`Timeline` (or any step command).
    t : array_like
        Sample times in seconds.

    Returns
    -------
    ndarray
        Angle in degrees, same shape as ``t``.

    Examples
    --------
    >>> import numpy as np, qcontrol as qc
    >>> p = qc.Plant.thesis()
    >>> tl = qc.Timeline(times=[0.0], deltas=[1])
    >>> y = qc.simulate(p, tl, [0.0, np.pi / p.damped_frequency])
    >>> np.round(y / p.degrees_per_level, 4).tolist()  # rest, then peak 1 + e^{-ζπ/√(1-ζ²)}
    [0.0, 1.5444]
    """
    return Response(plant, command).angle(t)


def velocity(plant: Plant, command: Command, t: np.ndarray | float) -> np.ndarray:
    """Angular velocity in degrees per second at times ``t``.

    Examples
    --------
    >>> import qcontrol as qc
    >>> p = qc.Plant.thesis()
    >>> float(qc.velocity(p, qc.Timeline(times=[0.0], deltas=[1]), 0.0))
    0.0
    """
    return Response(plant, command).velocity(t)


@dataclass(frozen=True)
class Residual:
    """Free vibration left after the last switch of a command.

    For ``t ≥ time`` the deviation from the final level (in levels) is
    ``amplitude · e^{−σ(t − time)} cos(ωd (t − time) + phase)`` plus, for a third-order
    plant, the non-oscillatory lag term ``lag_amplitude · e^{−(t − time)/τ}``.

    Attributes
    ----------
    time : float
        Last switch instant (s); 0 for an empty command.
    amplitude : float
        Envelope of the oscillation at ``time`` in levels (≥ 0).
    phase : float
        Phase in radians of the oscillation at ``time``.
    lag_amplitude : float
        Signed amplitude of the lag mode at ``time`` (0 for a second-order plant).
    relative : float
        ``amplitude`` divided by that of an unshaped step of the same net move (the
        classical "percent residual vibration", 1.0 for a step); NaN for a zero move.
    plant : Plant or None
        The linear plant the residual was computed on (the command's move applied,
        :meth:`Plant.for_command`).
    """

    time: float
    amplitude: float
    phase: float
    lag_amplitude: float
    relative: float
    plant: Plant | None = field(default=None, compare=False, repr=False)

    def deviation(self, plant: Plant, t: np.ndarray | float) -> np.ndarray:
        """Deviation from the final level (levels) at ``t ≥ time``.

        ``plant`` is the plant given to :func:`residual`; when it still has an amplitude
        rule, the linear plant the residual was computed on (:attr:`plant`) is used.

        Examples
        --------
        >>> import qcontrol as qc
        >>> p = qc.Plant.thesis()
        >>> tl = qc.Timeline(times=[0.0], deltas=[1])
        >>> r = qc.residual(p, tl)
        >>> t = 0.05
        >>> simulated = float(qc.simulate(p, tl, t)) / p.degrees_per_level - 1.0   # levels
        >>> round(float(r.deviation(p, t)), 9) == round(simulated, 9)
        True
        """
        if not plant.is_linear and self.plant is not None:
            plant = self.plant
        dt = sample_times(t) - self.time
        out = (
            self.amplitude
            * np.exp(-plant.decay_rate * dt)
            * np.cos(plant.damped_frequency * dt + self.phase)
        )
        if plant.time_constant_s is not None:
            out = out + self.lag_amplitude * np.exp(-dt / plant.time_constant_s)
        return out


def residual(plant: Plant, command: Command) -> Residual:
    """Residual vibration after the last switch, computed analytically.

    Examples
    --------
    >>> import numpy as np, qcontrol as qc
    >>> p = qc.Plant.thesis()
    >>> r = qc.residual(p, qc.Timeline(times=[0.0], deltas=[1]))
    >>> round(r.amplitude, 4), r.relative  # 1/√(1−ζ²) for a unit step
    (1.0187, 1.0)
    >>> zv = qc.Timeline(times=[0.0], deltas=[1])  # a one-switch move always rings
    >>> qc.residual(p, zv).amplitude > 0.5
    True
    """
    plant = require_plant(plant).for_command(command)  # the plant-per-move rule (§3.2.2)
    times = np.asarray(command.times, dtype=float)
    deltas = np.asarray(command.deltas, dtype=float)
    if times.size == 0:
        return Residual(0.0, 0.0, 0.0, 0.0, math.nan, plant)
    states = modal_states(plant, times, deltas)[-1]
    amplitude = 0.0
    phase = 0.0
    lag = 0.0
    step_amplitude = 0.0
    for k, mode in enumerate(plant.modes()):
        z = mode.coefficient * states[k]
        if mode.oscillatory:
            amplitude = abs(z)
            phase = cmath.phase(z)
            step_amplitude = abs(mode.coefficient)
        else:
            lag += z.real
    move = abs(float(deltas.sum()))
    relative = amplitude / (step_amplitude * move) if move > 0 else math.nan
    return Residual(float(times[-1]), float(amplitude), float(phase), float(lag), float(relative),
                    plant)
