"""Linear models of the quantized, compliant camera positioner.

The mechanism is a lightly damped oscillator driven by an integer activation level
``p`` (number of PZT units ON; negative levels are the antagonist actuator).  Two
linear models from the thesis are supported:

* second order (eq 5): ``G(s) = Ψ ωn² / (s² + 2ζωn s + ωn²)``
* third order (eq 40): the same with a first-order lag ``1 / (τ s + 1)``

Both are written with unit static gain from level to *level coordinate*, followed by
the static map from level coordinate to angle: ``Θ = Ψ · p`` (eq 36), or a measured
per-level angle table (Fig 71) interpolated piecewise-linearly (a static output
nonlinearity; the dynamics stay linear in the level coordinate).  The thesis's residue
``K`` (eq 5, 6650.3) is the same gain written as ``K = Ψ ωn²``.

Amplitude-dependent natural frequency (§3.2.2: 14.4 Hz below 77 % of full stroke,
16.1 Hz at full stroke) is not a superposable LTI effect.  Like the thesis, a linear
model is *picked by the move's amplitude*: :meth:`Plant.for_move` returns the plant
that a given move uses, so the choice is explicit and visible in results.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from qcontrol.validate import integer

__all__ = ["DAMPING_RANGE", "DEGREES_PER_LEVEL_RANGE", "FREQUENCY_RANGE_HZ", "Mode", "Plant",
           "TIME_CONSTANT_PERIODS", "TIME_CONSTANT_RANGE_S"]

# Physically meaningful parameter ranges (closed intervals).  A compliant PZT positioner
# is nowhere near either end (the thesis's plants: 11.4-16.1 Hz, zeta 0.19, 0.64 deg/level,
# tau 5 ms); inside them every closed-form response, modal coefficient, level angle and
# metric is a finite float64 number (tests/test_plant.py checks the corners), outside them
# poles, residues or angles overflow / underflow (fn 1e150 Hz, 5e-324 deg/level).
#: natural frequencies (``natural_frequency_hz``, ``large_stroke_frequency_hz``), Hz
FREQUENCY_RANGE_HZ = (1e-3, 1e6)
#: damping ratio: underdamped (eqs 6, 41, 43 need 0 < zeta < 1), kept off both ends (a
#: vibration lasts ~1/zeta periods: 1e-4 keeps the dense metrics' work bounded)
DAMPING_RANGE = (1e-4, 0.999)
#: static gain Psi (eq 36), degrees per level
DEGREES_PER_LEVEL_RANGE = (1e-9, 1e3)
#: lag time constant tau of the third-order model (eq 40), seconds ...
TIME_CONSTANT_RANGE_S = (1e-7, 1e3)
#: ... and in periods of the natural frequency (the metrics step at tau / 4 over many periods)
TIME_CONSTANT_PERIODS = (1e-3, 1e3)


def _within(name: str, value: Any, bounds: tuple[float, float], unit: str, why: str = "") -> float:
    """``value`` as a float if it is a finite number in ``bounds`` (closed), else ``ValueError``
    naming ``name``, the range and the value."""
    number = _finite(name, value)
    low, high = bounds
    if not low <= number <= high:
        raise ValueError(f"{name}={number!r} must be within [{low:g}, {high:g}]{unit}"
                         f"{why or ' (the physically meaningful range qcontrol computes exactly)'}")
    return number


@dataclass(frozen=True)
class Mode:
    """One mode of the normalised unit-step response.

    The unit-step response (in levels, unit static gain) is
    ``h(t) = 1 + Σ_modes Re(coefficient · exp(pole · t))`` for ``t ≥ 0``.
    For a complex-conjugate pair only the pole with positive imaginary part is kept
    and its coefficient already carries the factor 2.

    Attributes
    ----------
    pole : complex
        Pole ``s_k`` in rad/s.
    coefficient : complex
        Coefficient of ``exp(s_k t)`` in the step response (levels per level).
    oscillatory : bool
        True for a complex pair (the vibration mode), False for a real pole (the lag).

    Examples
    --------
    >>> import qcontrol as qc
    >>> (mode,) = qc.Plant.thesis().modes()
    >>> mode.oscillatory, round(abs(mode.coefficient), 4)  # 2·|residue| = 1/√(1−ζ²)
    (True, 1.0186)
    """

    pole: complex
    coefficient: complex
    oscillatory: bool


def _finite(name: str, value: Any) -> float:
    if isinstance(value, (str, bytes, bool)):
        raise ValueError(f"{name}={value!r} must be a real number")
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name}={value!r} must be a real number") from None
    if not math.isfinite(number):
        raise ValueError(f"{name}={value!r} must be finite")
    return number


def _integer(name: str, value: Any) -> int:
    return integer(name, value)  # the shared rule (qcontrol.validate): no bools, no floats


@dataclass(frozen=True)
class Plant:
    """Immutable linear model of the positioner (levels in, degrees out).

    Use :meth:`second_order` or :meth:`third_order` to build one; the constructor
    takes the raw fields and validates them.

    Parameters
    ----------
    natural_frequency_hz : float
        Undamped natural frequency ``fn`` in Hz (``ωn = 2π fn``), within
        :data:`FREQUENCY_RANGE_HZ` = [1e-3, 1e6] Hz.
    damping_ratio : float
        ``ζ`` within :data:`DAMPING_RANGE` = [1e-4, 0.999]: the closed-form responses
        (eqs 6, 41, 43) need underdamping.
    degrees_per_level : float
        ``Ψ`` of eq 36, static gain in degrees per level, within
        :data:`DEGREES_PER_LEVEL_RANGE` = [1e-9, 1e3].
    time_constant_s : float or None
        ``τ`` of eq 40 in seconds, within :data:`TIME_CONSTANT_RANGE_S` = [1e-7, 1e3] s and
        :data:`TIME_CONSTANT_PERIODS` = [1e-3, 1e3] periods of ``fn``; ``None`` for the
        second-order model.
    min_level, max_level : int
        Allowed command levels (``0..16`` for one actuator, ``-16..16`` for the pair).
    units_per_actuator : int
        PZT units per cellular actuator (16); a level's magnitude cannot exceed it.
    level_angles_deg : tuple of float or None
        Optional measured angle of every level ``min_level..max_level`` (Fig 71);
        level 0 must map to 0°, the table must increase strictly, and no angle may exceed
        1e3 deg/level × ``units_per_actuator`` in magnitude.
    large_stroke_frequency_hz : float or None
        Natural frequency used for moves of at least ``large_stroke_fraction`` of the
        full stroke (§3.2.2: 16.1 Hz), within :data:`FREQUENCY_RANGE_HZ`; ``None`` disables
        the amplitude dependence.
    large_stroke_fraction : float
        Fraction of ``units_per_actuator`` from which the large-stroke model is used.
    name : str
        Free label shown in reports.

    Examples
    --------
    >>> import qcontrol as qc
    >>> plant = qc.Plant.second_order(natural_frequency_hz=14.4, damping_ratio=0.19)
    >>> round(plant.natural_frequency, 3), plant.order
    (90.478, 2)
    >>> round(plant.residue, 1)  # K of eq 5 for Ψ = 0.6407 deg/level
    5244.9
    >>> qc.Plant.second_order(natural_frequency_hz=1e150, damping_ratio=0.19)
    Traceback (most recent call last):
    ...
    ValueError: natural_frequency_hz=1e+150 must be within [0.001, 1e+06] Hz (the physically meaningful
    range qcontrol computes exactly)
    """

    natural_frequency_hz: float
    damping_ratio: float
    degrees_per_level: float = 0.6407
    time_constant_s: float | None = None
    min_level: int = 0
    max_level: int = 16
    units_per_actuator: int = 16
    level_angles_deg: tuple[float, ...] | None = None
    large_stroke_frequency_hz: float | None = None
    large_stroke_fraction: float = 0.77
    name: str = ""

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "natural_frequency_hz",
             _within("natural_frequency_hz", self.natural_frequency_hz, FREQUENCY_RANGE_HZ, " Hz"))
        set_(self, "damping_ratio", _within(
            "damping_ratio", self.damping_ratio, DAMPING_RANGE, "",
            ": the closed-form response (eqs 6, 41, 43) needs an underdamped plant, kept off both ends"))
        set_(self, "degrees_per_level",
             _within("degrees_per_level", self.degrees_per_level, DEGREES_PER_LEVEL_RANGE, " deg/level"))
        if self.time_constant_s is not None:
            tau = _within("time_constant_s", self.time_constant_s, TIME_CONSTANT_RANGE_S, " s (or None)")
            period = 1.0 / self.natural_frequency_hz
            low, high = TIME_CONSTANT_PERIODS
            if not low * period <= tau <= high * period:
                raise ValueError(f"time_constant_s={tau!r} must be within [{low:g}, {high:g}] periods of "
                                 f"natural_frequency_hz={self.natural_frequency_hz!r} (here [{low * period:g}, "
                                 f"{high * period:g}] s)")
            set_(self, "time_constant_s", tau)
        units = _integer("units_per_actuator", self.units_per_actuator)
        if units < 1:
            raise ValueError(f"units_per_actuator={units!r} must be >= 1")
        set_(self, "units_per_actuator", units)
        lo = _integer("min_level", self.min_level)
        hi = _integer("max_level", self.max_level)
        if not -units <= lo <= 0 <= hi <= units or lo == hi:
            raise ValueError(
                f"level bounds min_level={lo}, max_level={hi} must satisfy "
                f"-units_per_actuator <= min_level <= 0 <= max_level <= units_per_actuator "
                f"(= {units}) with min_level < max_level"
            )
        set_(self, "min_level", lo)
        set_(self, "max_level", hi)
        if self.level_angles_deg is not None:
            if isinstance(self.level_angles_deg, (str, bytes)) or not isinstance(
                self.level_angles_deg, Iterable
            ):
                raise ValueError(
                    f"level_angles_deg={self.level_angles_deg!r} must be a sequence of angles "
                    "[deg], one per level"
                )
            table = tuple(
                _finite(f"level_angles_deg[{i}]", v) for i, v in enumerate(self.level_angles_deg)
            )
            if len(table) != hi - lo + 1:
                raise ValueError(
                    f"level_angles_deg has {len(table)} entries; it needs one per level "
                    f"{lo}..{hi} ({hi - lo + 1})"
                )
            if table[-lo] != 0.0:
                raise ValueError(
                    f"level_angles_deg[{-lo}] (level 0) is {table[-lo]!r}; level 0 must be 0°"
                )
            if any(b <= a for a, b in zip(table, table[1:], strict=False)):
                raise ValueError("level_angles_deg must increase strictly with the level")
            steepest = DEGREES_PER_LEVEL_RANGE[1] * units
            extreme = max(abs(table[0]), abs(table[-1]))
            if extreme > steepest:
                raise ValueError(f"level_angles_deg reaches {extreme!r} deg; at most {steepest:g} deg "
                                 f"({DEGREES_PER_LEVEL_RANGE[1]:g} deg/level x {units} units)")
            set_(self, "level_angles_deg", table)
        if self.large_stroke_frequency_hz is not None:
            set_(self, "large_stroke_frequency_hz", _within(
                "large_stroke_frequency_hz", self.large_stroke_frequency_hz, FREQUENCY_RANGE_HZ, " Hz"))
        frac = _finite("large_stroke_fraction", self.large_stroke_fraction)
        if not 0 < frac <= 1:
            raise ValueError(f"large_stroke_fraction={frac!r} must be in (0, 1]")
        set_(self, "large_stroke_fraction", frac)
        if not isinstance(self.name, str):
            raise ValueError(f"name={self.name!r} must be a string")

    # ------------------------------------------------------------------ constructors
    @classmethod
    def second_order(
        cls,
        natural_frequency_hz: float,
        damping_ratio: float,
        *,
        degrees_per_level: float | None = None,
        residue: float | None = None,
        min_level: int = 0,
        max_level: int = 16,
        **fields: Any,
    ) -> Plant:
        """Second-order model of eq 5.

        Give the gain as ``degrees_per_level`` (Ψ, eq 36; default 0.6407°) *or* as the
        thesis's ``residue`` K (eq 5), which is converted with ``Ψ = K / ωn²``.

        Examples
        --------
        >>> import qcontrol as qc
        >>> p = qc.Plant.second_order(14.4, 0.19, residue=6650.3)
        >>> round(p.degrees_per_level, 4)
        0.8124
        """
        psi = _gain(natural_frequency_hz, degrees_per_level, residue)
        return cls(
            natural_frequency_hz=natural_frequency_hz,
            damping_ratio=damping_ratio,
            degrees_per_level=psi,
            min_level=min_level,
            max_level=max_level,
            **fields,
        )

    @classmethod
    def third_order(
        cls,
        natural_frequency_hz: float,
        damping_ratio: float,
        time_constant_s: float,
        *,
        degrees_per_level: float | None = None,
        residue: float | None = None,
        min_level: int = 0,
        max_level: int = 16,
        **fields: Any,
    ) -> Plant:
        """Third-order model of eq 40 (second order times ``1/(τs+1)``).

        Examples
        --------
        >>> import qcontrol as qc
        >>> p = qc.Plant.third_order(11.4, 0.19, 0.005)
        >>> p.order, p.time_constant_s
        (3, 0.005)
        """
        psi = _gain(natural_frequency_hz, degrees_per_level, residue)
        return cls(
            natural_frequency_hz=natural_frequency_hz,
            damping_ratio=damping_ratio,
            degrees_per_level=psi,
            time_constant_s=time_constant_s,
            min_level=min_level,
            max_level=max_level,
            **fields,
        )

    @classmethod
    def thesis(cls, *, order: int = 2, pair: bool = False) -> Plant:
        """The thesis's identified models.

        ``order=2``: 14.4 Hz, ζ 0.19, Ψ 0.6407°/level, 16.1 Hz for moves ≥ 77 % of full
        stroke (§3.1, §3.2.2).  ``order=3``: 11.4 Hz, ζ 0.19, τ 5 ms (§6.3.1).
        ``pair=True`` allows levels −16..16 (both actuators of the antagonistic pair).

        Examples
        --------
        >>> import qcontrol as qc
        >>> qc.Plant.thesis().natural_frequency_hz, qc.Plant.thesis(order=3).natural_frequency_hz
        (14.4, 11.4)
        """
        lo = -16 if pair else 0
        if order == 2:
            return cls.second_order(
                14.4,
                0.19,
                degrees_per_level=0.6407,
                min_level=lo,
                large_stroke_frequency_hz=16.1,
                name="thesis 2nd order (14.4 Hz, zeta 0.19)",
            )
        if order == 3:
            return cls.third_order(
                11.4,
                0.19,
                0.005,
                degrees_per_level=0.6407,
                min_level=lo,
                name="thesis 3rd order (11.4 Hz, zeta 0.19, tau 5 ms)",
            )
        raise ValueError(f"order={order!r} must be 2 or 3")

    def replace(self, **changes: Any) -> Plant:
        """Copy with some fields changed (validated again).

        Examples
        --------
        >>> import qcontrol as qc
        >>> qc.Plant.thesis().replace(damping_ratio=0.2).damping_ratio
        0.2
        """
        return dataclasses.replace(self, **changes)

    # ------------------------------------------------------------------ derived values
    @property
    def order(self) -> int:
        """2 for eq 5, 3 for eq 40."""
        return 2 if self.time_constant_s is None else 3

    @property
    def natural_frequency(self) -> float:
        """``ωn`` in rad/s."""
        return 2.0 * math.pi * self.natural_frequency_hz

    @property
    def damped_frequency(self) -> float:
        """``ωd = ωn √(1 − ζ²)`` in rad/s."""
        return self.natural_frequency * math.sqrt(1.0 - self.damping_ratio**2)

    @property
    def decay_rate(self) -> float:
        """``σ = ζ ωn`` in 1/s (envelope ``exp(−σ t)``)."""
        return self.damping_ratio * self.natural_frequency

    @property
    def residue(self) -> float:
        """The thesis's ``K`` of eq 5: ``Ψ ωn²`` (degrees per level · rad²/s²)."""
        return self.degrees_per_level * self.natural_frequency**2

    @property
    def period(self) -> float:
        """Damped period ``2π / ωd`` in seconds."""
        return 2.0 * math.pi / self.damped_frequency

    def poles(self) -> tuple[complex, ...]:
        """All poles in rad/s (the complex pair, then the lag pole if third order).

        Examples
        --------
        >>> import qcontrol as qc
        >>> [complex(round(s.real, 2), round(s.imag, 2)) for s in qc.Plant.thesis(order=3).poles()]
        [(-13.61+70.32j), (-13.61-70.32j), (-200+0j)]
        """
        s1 = complex(-self.decay_rate, self.damped_frequency)
        poles: tuple[complex, ...] = (s1, s1.conjugate())
        if self.time_constant_s is not None:
            poles += (complex(-1.0 / self.time_constant_s, 0.0),)
        return poles

    def modes(self) -> tuple[Mode, ...]:
        """Modes of the unit-step response (partial fractions of ``G(s)/s``).

        For the second order this is eq 6 / eq 43:
        ``h(t) = 1 − e^{−ζωn t}(cos ωd t + ζ/√(1−ζ²) sin ωd t)``; for the third
        order it is eq 41 (with the lag mode ``e^{−t/τ}``).

        Examples
        --------
        >>> import qcontrol as qc
        >>> [m.oscillatory for m in qc.Plant.thesis(order=3).modes()]
        [True, False]
        """
        poles = self.poles()
        dc = np.prod([-p for p in poles])  # unit static gain numerator
        modes = []
        for k, pk in enumerate(poles):
            if pk.imag < 0:
                continue
            others = np.prod([pk - p for i, p in enumerate(poles) if i != k])
            residue = complex(dc / (pk * others))  # residue of G(s)/s at s = p_k
            if pk.imag > 0:
                modes.append(Mode(pk, 2.0 * residue, True))
            else:
                modes.append(Mode(pk, complex(residue.real, 0.0), False))
        return tuple(modes)

    def oscillatory_mode(self) -> tuple[int, Mode]:
        """The complex pole pair ``−ζωn + jωd`` every design nulls: its index in
        :meth:`modes` and the :class:`Mode` (the one place the mode is picked out).

        Examples
        --------
        >>> import qcontrol as qc
        >>> k, mode = qc.Plant.thesis(order=3).oscillatory_mode()
        >>> k, round(-mode.pole.real, 3), round(mode.pole.imag, 3)   # ζωn, ωd at 11.4 Hz
        (0, 13.609, 70.324)
        """
        for k, mode in enumerate(self.modes()):
            if mode.oscillatory:
                return k, mode
        raise ValueError("the plant has no oscillatory mode")  # pragma: no cover - 0 < ζ < 1

    def step_response(self, t: np.ndarray | Sequence[float] | float) -> np.ndarray:
        """Unit-step response in levels (one level at ``t = 0`` from rest).

        Examples
        --------
        >>> import qcontrol as qc
        >>> p = qc.Plant.thesis()
        >>> tp = 3.141592653589793 / p.damped_frequency  # peak time of eq 6
        >>> round(float(p.step_response(tp)), 4)  # 1 + exp(-ζπ/√(1-ζ²))
        1.5444
        """
        t = np.asarray(t, dtype=float)
        out = np.where(t >= 0, 1.0, 0.0)
        for mode in self.modes():
            out = out + np.where(
                t >= 0, (mode.coefficient * np.exp(mode.pole * np.maximum(t, 0))).real, 0.0
            )
        return out

    # ------------------------------------------------------------------ angles
    def angle_of_level(self, level: np.ndarray | float) -> np.ndarray:
        """Angle in degrees of a (possibly fractional) level coordinate.

        Linear ``Θ = Ψ p`` (eq 36), or piecewise-linear interpolation of the measured
        table with the end slopes extended beyond ``min_level..max_level``.

        Examples
        --------
        >>> import qcontrol as qc
        >>> float(qc.Plant.thesis().angle_of_level(4))
        2.5628
        """
        level = np.asarray(level, dtype=float)
        if self.level_angles_deg is None:
            return self.degrees_per_level * level
        table = np.asarray(self.level_angles_deg)
        grid = np.arange(self.min_level, self.max_level + 1, dtype=float)
        inner = np.interp(level, grid, table)
        low_slope = table[1] - table[0]
        high_slope = table[-1] - table[-2]
        below = table[0] + (level - grid[0]) * low_slope
        above = table[-1] + (level - grid[-1]) * high_slope
        return np.where(level < grid[0], below, np.where(level > grid[-1], above, inner))

    def angle_slope(self, level: np.ndarray | float) -> np.ndarray:
        """``dΘ/dp`` in degrees per level at a level coordinate (for velocities).

        Examples
        --------
        >>> import qcontrol as qc
        >>> float(qc.Plant.thesis().angle_slope(3.0))  # linear model: Ψ everywhere
        0.6407
        >>> table = qc.Plant.second_order(14.4, 0.19, max_level=2, level_angles_deg=(0.0, 0.6, 1.4))
        >>> table.angle_slope([0.5, 1.5]).round(9).tolist()  # slope of each measured segment
        [0.6, 0.8]
        """
        level = np.asarray(level, dtype=float)
        if self.level_angles_deg is None:
            return np.full_like(level, self.degrees_per_level)
        table = np.asarray(self.level_angles_deg)
        slopes = np.diff(table)
        index = np.clip(np.floor(level - self.min_level).astype(int), 0, len(slopes) - 1)
        return slopes[index]

    @property
    def max_angle_slope(self) -> float:
        """Largest ``dΘ/dp`` (degrees per level), a bound used by envelope estimates."""
        if self.level_angles_deg is None:
            return self.degrees_per_level
        return float(np.max(np.diff(self.level_angles_deg)))

    # ------------------------------------------------------------------ model choice
    def frequency_for_move(self, start_level: int, target_level: int) -> float:
        """Natural frequency (Hz) the thesis's rule picks for a move (§3.2.2).

        Moves of at least ``large_stroke_fraction · units_per_actuator`` levels use
        ``large_stroke_frequency_hz``; the rest use ``natural_frequency_hz``.

        Examples
        --------
        >>> import qcontrol as qc
        >>> p = qc.Plant.thesis()
        >>> p.frequency_for_move(0, 12), p.frequency_for_move(0, 13)
        (14.4, 16.1)
        """
        amplitude = abs(int(target_level) - int(start_level))
        if (
            self.large_stroke_frequency_hz is not None
            and amplitude >= self.large_stroke_fraction * self.units_per_actuator
        ):
            return self.large_stroke_frequency_hz
        return self.natural_frequency_hz

    def for_move(self, start_level: int, target_level: int) -> Plant:
        """The linear plant used for one move (amplitude-dependent frequency applied).

        The returned plant has no amplitude dependence left, so it is a plain LTI model.

        Examples
        --------
        >>> import qcontrol as qc
        >>> qc.Plant.thesis().for_move(0, 16).natural_frequency_hz
        16.1
        >>> qc.Plant.thesis().for_move(0, 16).name
        'thesis 2nd order (14.4 Hz, zeta 0.19), 16.1 Hz for a 16-level move'
        """
        frequency = self.frequency_for_move(start_level, target_level)
        name = self.name
        if name and frequency != self.natural_frequency_hz:
            name = f"{name}, {frequency:g} Hz for a {abs(target_level - start_level)}-level move"
        return self.replace(natural_frequency_hz=frequency, large_stroke_frequency_hz=None,
                            name=name)

    @property
    def is_linear(self) -> bool:
        """True when no amplitude rule is left (``for_move`` has nothing to choose).

        Examples
        --------
        >>> import qcontrol as qc
        >>> qc.Plant.thesis().is_linear, qc.Plant.thesis().for_move(0, 4).is_linear
        (False, True)
        """
        return self.large_stroke_frequency_hz is None

    def for_command(self, command: Any) -> Plant:
        """The linear plant a command is evaluated on: **the one plant-per-move rule**.

        The amplitude rule of §3.2.2 (:meth:`for_move`) applied to the command's net move,
        from its ``initial_level`` to ``initial_level + Σ deltas``.  Every consumer of a
        (plant, command) pair — :class:`qcontrol.Response` and so :func:`qcontrol.simulate`,
        :func:`qcontrol.residual` and :mod:`qcontrol.metrics`, the sensitivity curves, the
        export and hardware checks, and ``eye_vision`` — goes through this method, so the
        same command sees the same plant everywhere.  It is idempotent: a linear plant
        (:attr:`is_linear`) is returned unchanged.  A scan of several moves is designed on
        the plant of its largest move and carries that linear plant.

        Examples
        --------
        >>> import qcontrol as qc
        >>> p = qc.Plant.thesis()
        >>> p.for_command(qc.Timeline.step(0, 16)).natural_frequency_hz
        16.1
        >>> p.for_command(qc.Timeline.step(16, 4)).natural_frequency_hz
        14.4
        >>> moved = p.for_command(qc.Timeline.step(0, 16))
        >>> moved.for_command(qc.Timeline.step(0, 1)) is moved   # idempotent on a linear plant
        True
        """
        if not all(hasattr(command, name) for name in ("times", "deltas", "initial_level")):
            raise TypeError(
                f"command={_shown(command)} must be a qcontrol.Timeline (or an object with "
                f"times, deltas and initial_level); got {type(command).__name__}"
            )
        if self.is_linear:
            return self
        initial = float(command.initial_level)
        final = initial + float(np.sum(np.asarray(command.deltas, dtype=float)))
        return self.for_move(round(initial), round(final))

    def second_order_part(self) -> Plant:
        """The plant without its lag (what eq 42 designs on for a third-order plant).

        Examples
        --------
        >>> import qcontrol as qc
        >>> p = qc.Plant.thesis(order=3).second_order_part()
        >>> p.order, p.natural_frequency_hz, p.time_constant_s
        (2, 11.4, None)
        """
        return self.replace(time_constant_s=None)

    # ------------------------------------------------------------------ python-control
    def to_transfer_function(self):
        """``control.TransferFunction`` from level to degrees (linear gain Ψ).

        Examples
        --------
        >>> import qcontrol as qc
        >>> import control
        >>> g = qc.Plant.thesis(order=3).to_transfer_function()
        >>> round(float(control.dcgain(g)), 4)
        0.6407
        """
        import control

        wn = self.natural_frequency
        num = [self.degrees_per_level * wn**2]
        den = [1.0, 2.0 * self.damping_ratio * wn, wn**2]
        if self.time_constant_s is not None:
            den = list(np.polymul(den, [self.time_constant_s, 1.0]))
        return control.tf(num, den)

    def to_state_space(self):
        """``control.StateSpace`` from level to degrees (linear gain Ψ).

        States: angle and angular rate (in degrees and degrees/s) for the second
        order; the third order prepends the lag state.  A level table
        (``level_angles_deg``) is a static output map and is not part of this model.

        Examples
        --------
        >>> import qcontrol as qc
        >>> qc.Plant.thesis().to_state_space().nstates
        2
        """
        import control

        wn, zeta, psi = self.natural_frequency, self.damping_ratio, self.degrees_per_level
        a = [[0.0, 1.0], [-(wn**2), -2.0 * zeta * wn]]
        b = [[0.0], [psi * wn**2]]
        c = [[1.0, 0.0]]
        if self.time_constant_s is None:
            return control.ss(a, b, c, [[0.0]])
        tau = self.time_constant_s
        # x0: lagged level u_f with τ u_f' = u − u_f; then the oscillator driven by u_f
        a3 = [[-1.0 / tau, 0.0, 0.0], [0.0, 0.0, 1.0], [psi * wn**2, -(wn**2), -2.0 * zeta * wn]]
        b3 = [[1.0 / tau], [0.0], [0.0]]
        c3 = [[0.0, 1.0, 0.0]]
        return control.ss(a3, b3, c3, [[0.0]])

    # ------------------------------------------------------------------ serialisation
    def to_dict(self) -> dict[str, Any]:
        """Plain-data form (the ``plant`` block of Timeline JSON and scenarios).

        Examples
        --------
        >>> import qcontrol as qc
        >>> p = qc.Plant.thesis(order=3)
        >>> qc.Plant.from_dict(p.to_dict()) == p
        True
        """
        data: dict[str, Any] = {
            "order": self.order,
            "natural_frequency_hz": self.natural_frequency_hz,
            "damping_ratio": self.damping_ratio,
            "degrees_per_level": self.degrees_per_level,
        }
        if self.time_constant_s is not None:
            data["time_constant_s"] = self.time_constant_s
        data.update(
            min_level=self.min_level,
            max_level=self.max_level,
            units_per_actuator=self.units_per_actuator,
        )
        if self.level_angles_deg is not None:
            data["level_angles_deg"] = list(self.level_angles_deg)
        if self.large_stroke_frequency_hz is not None:
            data["large_stroke_frequency_hz"] = self.large_stroke_frequency_hz
            data["large_stroke_fraction"] = self.large_stroke_fraction
        if self.name:
            data["name"] = self.name
        return data

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], *, where: str = "plant") -> Plant:
        """Build from the plain-data form; errors name the offending key.

        Accepts ``degrees_per_level`` or ``residue`` (K of eq 5), and ``preset``
        (``thesis`` / ``thesis_third_order`` / ``thesis_pair``) with overrides.

        Examples
        --------
        >>> import qcontrol as qc
        >>> qc.Plant.from_dict({"preset": "thesis", "damping_ratio": 0.2}).damping_ratio
        0.2
        >>> p = qc.Plant.from_dict({"natural_frequency_hz": 14.4, "damping_ratio": 0.19, "residue": 6650.3})
        >>> round(p.degrees_per_level, 4)  # Ψ = K / ωn²
        0.8124
        >>> qc.Plant.from_dict({"natural_frequency_hz": 14.4, "dampnig_ratio": 0.19})  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        ...
        ValueError: plant: unknown key(s) dampnig_ratio; allowed: ...
        """
        if not isinstance(data, Mapping):
            raise ValueError(f"{where}: must be a mapping of plant fields, got {data!r}")
        allowed = {f.name for f in dataclasses.fields(cls)} | {"order", "residue", "preset"}
        unknown = sorted(set(data) - allowed)
        if unknown:
            raise ValueError(
                f"{where}: unknown key(s) {', '.join(unknown)}; allowed: {', '.join(sorted(allowed))}"
            )
        fields = dict(data)
        preset = fields.pop("preset", None)
        if preset is not None:
            presets = {
                "thesis": {"order": 2, "pair": False},
                "thesis_pair": {"order": 2, "pair": True},
                "thesis_third_order": {"order": 3, "pair": False},
            }
            if not isinstance(preset, str) or preset not in presets:
                raise ValueError(
                    f"{where}.preset: {preset!r} is not one of {', '.join(presets)}"
                )
            base = cls.thesis(**presets[preset]).to_dict()
            if "residue" in fields:
                base.pop("degrees_per_level")
            if fields.get("order", base["order"]) == 2:
                base.pop("time_constant_s", None)
            base.update(fields)
            fields = base
        order = fields.pop("order", 3 if fields.get("time_constant_s") is not None else 2)
        if order not in (2, 3):
            raise ValueError(f"{where}.order: {order!r} must be 2 or 3")
        if order == 2 and fields.get("time_constant_s") is not None:
            raise ValueError(f"{where}.time_constant_s: only a third-order plant has a lag")
        if order == 3 and fields.get("time_constant_s") is None:
            raise ValueError(f"{where}.time_constant_s: a third-order plant needs it")
        residue = fields.pop("residue", None)
        try:
            fn = fields.pop("natural_frequency_hz")
            zeta = fields.pop("damping_ratio")
        except KeyError as missing:
            raise ValueError(f"{where}: missing required key {missing.args[0]}"
                             f"{'' if preset is not None else ' (no preset given)'}") from None
        angles = fields.get("level_angles_deg")
        if angles is not None:
            if not isinstance(angles, (list, tuple)):
                raise ValueError(f"{where}.level_angles_deg: {angles!r} must be a list of "
                                 "angles [deg], one per level")
            fields["level_angles_deg"] = tuple(angles)
        psi = fields.pop("degrees_per_level", None)
        try:
            fields["degrees_per_level"] = _gain(fn, psi, residue)
            return cls(natural_frequency_hz=fn, damping_ratio=zeta, **fields)
        except ValueError as error:
            raise ValueError(f"{where}: {error}") from None

    def describe(self) -> str:
        """One-line human description of the model (used in reports).

        Examples
        --------
        >>> import qcontrol as qc
        >>> qc.Plant.thesis(order=3).describe()
        'order 3, fn 11.4 Hz, zeta 0.19, 0.6407 deg/level, tau 5 ms, levels 0..16'
        """
        text = (
            f"order {self.order}, fn {self.natural_frequency_hz:g} Hz, "
            f"zeta {self.damping_ratio:g}, {self.degrees_per_level:g} deg/level"
        )
        if self.time_constant_s is not None:
            text += f", tau {self.time_constant_s * 1e3:g} ms"
        text += f", levels {self.min_level}..{self.max_level}"
        if self.large_stroke_frequency_hz is not None:
            text += (
                f", {self.large_stroke_frequency_hz:g} Hz for moves >= "
                f"{self.large_stroke_fraction:.0%} of {self.units_per_actuator} levels"
            )
        return text


def _gain(natural_frequency_hz: float, degrees_per_level: float | None, residue: float | None):
    if degrees_per_level is not None and residue is not None:
        raise ValueError("give degrees_per_level or residue, not both")
    if residue is None:
        return 0.6407 if degrees_per_level is None else degrees_per_level
    fn = _within("natural_frequency_hz", natural_frequency_hz, FREQUENCY_RANGE_HZ, " Hz")
    k = _finite("residue", residue)
    psi = k / (2.0 * math.pi * fn) ** 2  # fn in range: no overflow, no division by zero
    low, high = DEGREES_PER_LEVEL_RANGE
    if not low <= psi <= high:
        raise ValueError(f"residue={residue!r} with natural_frequency_hz={fn!r} gives degrees_per_level="
                         f"{psi!r}, which must be within [{low:g}, {high:g}] deg/level")
    return psi


def _shown(value: Any, limit: int = 60) -> str:
    """``repr(value)`` cut to ``limit`` characters, for messages."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def require_plant(plant: Any, name: str = "plant") -> Plant:
    """``plant`` if it is a :class:`Plant`, else ``TypeError`` naming the argument.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.plant import require_plant
    >>> require_plant(None)
    Traceback (most recent call last):
    ...
    TypeError: plant=None must be a qcontrol.Plant (e.g. qc.Plant.thesis()); got NoneType
    """
    if not isinstance(plant, Plant):
        raise TypeError(f"{name}={_shown(plant)} must be a qcontrol.Plant (e.g. qc.Plant.thesis()); "
                        f"got {type(plant).__name__}")
    return plant
