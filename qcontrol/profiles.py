"""Desired motions for smooth pursuit: angle above the start level as a function of time.

A :class:`Profile` maps time in seconds on ``[0, duration]`` to the desired angle in
degrees *above the start level's angle* (``θ_d`` of §6.3), and knows its derivative
(needed by the lag compensation ``θ_des = θ_d + τ θ̇_d`` of eq 42).  Outside
``[0, duration]`` it holds its end values.

Named shapes (``s = t / duration``, ``A`` the amplitude):

=====================  ================================  ===================================
shape                  θ_d(t)                            thesis use
=====================  ================================  ===================================
``ramp``               ``A s``                           Table 13 test 1, Figs 73/77
``half_triangle``      ``A (1 − |2s − 1|)``              Table 13 test 2 (0 → 1 level → 0)
``half_sine``          ``A sin(π s)``                    Table 13 test 3
``abs_sine``           ``A |sin(2π s)|``                 Table 13 test 4 (one full period)
``constant_velocity``  ``v t`` (``A = v · duration``)    §6.5 (8 °/s)
``smoothstep``         ``A (3s² − 2s³)``                 rest to rest, velocity 0 at ends
``minimum_jerk``       ``A (10s³ − 15s⁴ + 6s⁵)``         rest to rest, acceleration 0 too
``trapezoid``          constant acceleration for a       velocity trapezoid (the "1/3 rule"
                       fraction ``f`` of the duration,   by default: ``f = 1/3``)
                       cruise, constant deceleration
``s_curve``            the trapezoid with the            jerk-limited 7-segment motion
                       acceleration itself ramped
                       (constant jerk) over a fraction
                       ``r`` of each acceleration phase
``samples``            piecewise linear through points   measured trajectories
``expression``         a formula in ``t`` (seconds),     ``"8*t - 2*sin(2*pi*t)"``
                       degrees; parsed, never eval'd
=====================  ================================  ===================================

``trapezoid`` and ``s_curve`` (``f = accel_fraction`` in ``(0, 0.5]``, ``r =
jerk_fraction`` in ``(0, 0.5]``; ``r = 0.5`` leaves no constant-acceleration segment):
the acceleration phase of length ``T_a = f T`` has the normalised velocity ``V(u)``,
``u = τ/T_a``, of an acceleration that ramps up over ``r``, holds, and ramps down over
``r`` (``V(u) = u`` for the trapezoid); the cruise speed is ``A / (T − T_a)``, the
deceleration mirrors the acceleration, so both shapes are symmetric about ``T/2`` and
go from rest to rest.  A formula (:meth:`Profile.from_expression`) is compiled by
:func:`qcontrol.expressions.compile_expression`; its rate is a central difference.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from qcontrol.expressions import compile_expression
from qcontrol.validate import seconds

MAX_SAMPLE_POINTS = 100_000  # points of a ``samples`` profile (a 60 s pursuit at 0.6 ms)

__all__ = ["Profile", "SHAPES"]

SHAPES = ("ramp", "half_triangle", "half_sine", "abs_sine", "constant_velocity", "smoothstep",
          "minimum_jerk", "trapezoid", "s_curve", "samples", "expression")
#: defaults of the trapezoid / S-curve fractions (the "1/3 rule"; a quarter of each
#: acceleration phase ramping the acceleration)
DEFAULT_ACCEL_FRACTION = 1.0 / 3.0
DEFAULT_JERK_FRACTION = 0.25


def _phase(u: np.ndarray, r: float) -> tuple[np.ndarray, np.ndarray]:
    """Normalised position ``P(u)`` and velocity ``V(u)`` over one acceleration phase,
    ``u`` in ``[0, 1]``, ``V(1) = 1``, ``P(1) = 1/2``: the acceleration is a trapezoid
    ramping over ``r`` at each end (``r = 0``: constant acceleration, ``V = u``)."""
    if r == 0.0:
        return 0.5 * u**2, u
    norm = 1.0 - r  # ∫ of the unnormalised acceleration over the phase

    def rise(x):  # the jerk-up start, 0 <= x <= r
        return x**3 / (6.0 * r), x**2 / (2.0 * r)

    p_rise, v_rise = rise(u)
    mid = u - r
    p_mid, v_mid = r**2 / 6.0 + 0.5 * r * mid + 0.5 * mid**2, 0.5 * r + mid
    p_end_mirror, v_end_mirror = rise(1.0 - u)  # V(u) + V(1 − u) = 1 − r, by symmetry
    p_end = norm * u - 0.5 * norm + p_end_mirror
    v_end = norm - v_end_mirror
    position = np.where(u < r, p_rise, np.where(u <= 1.0 - r, p_mid, p_end))
    velocity = np.where(u < r, v_rise, np.where(u <= 1.0 - r, v_mid, v_end))
    return position / norm, velocity / norm


def _accelerate_cruise_decelerate(s: np.ndarray, amplitude: float, duration: float,
                                  f: float, r: float) -> tuple[np.ndarray, np.ndarray]:
    """Trapezoid (``r = 0``) or S-curve: accelerate over ``f``, cruise, mirror."""
    cruise = amplitude / (1.0 - f)  # in units of amplitude per duration: A / (T − T_a) · T
    rising, mirrored = np.clip(s / f, 0.0, 1.0), np.clip((1.0 - s) / f, 0.0, 1.0)
    p_up, v_up = _phase(rising, r)
    p_down, v_down = _phase(mirrored, r)
    value = np.where(s < f, cruise * f * p_up,
                     np.where(s <= 1.0 - f, cruise * (0.5 * f + (s - f)),
                              amplitude - cruise * f * p_down))
    rate = np.where(s < f, v_up, np.where(s <= 1.0 - f, 1.0, v_down)) * cruise / duration
    return value, rate


def _value_and_rate(shape: str, s: np.ndarray, amplitude: float, duration: float,
                    accel_fraction: float = DEFAULT_ACCEL_FRACTION,
                    jerk_fraction: float = DEFAULT_JERK_FRACTION):
    if shape in ("ramp", "constant_velocity"):
        return amplitude * s, np.full_like(s, amplitude / duration)
    if shape == "half_triangle":
        value = amplitude * (1.0 - np.abs(2.0 * s - 1.0))
        return value, np.where(s < 0.5, 2.0, -2.0) * amplitude / duration
    if shape == "half_sine":
        return (
            amplitude * np.sin(np.pi * s),
            amplitude * np.pi / duration * np.cos(np.pi * s),
        )
    if shape == "abs_sine":
        sine = np.sin(2.0 * np.pi * s)
        rate = amplitude * 2.0 * np.pi / duration * np.cos(2.0 * np.pi * s) * np.sign(sine)
        return amplitude * np.abs(sine), rate
    if shape == "smoothstep":
        return amplitude * s**2 * (3.0 - 2.0 * s), amplitude / duration * 6.0 * s * (1.0 - s)
    if shape == "minimum_jerk":  # Flash & Hogan's minimum-jerk rest-to-rest motion
        return (amplitude * s**3 * (10.0 - 15.0 * s + 6.0 * s**2),
                amplitude / duration * 30.0 * s**2 * (1.0 - s) ** 2)
    if shape == "trapezoid":
        return _accelerate_cruise_decelerate(s, amplitude, duration, accel_fraction, 0.0)
    if shape == "s_curve":
        return _accelerate_cruise_decelerate(s, amplitude, duration, accel_fraction,
                                             jerk_fraction)
    raise ValueError(f"shape={shape!r} is not one of {', '.join(SHAPES)}")


@dataclass(frozen=True, eq=False)
class Profile:
    """Desired angle above the start level, degrees, on ``[0, duration]``.

    Build with :meth:`named`, :meth:`from_samples` or :meth:`from_callable`.

    Examples
    --------
    >>> from qcontrol.profiles import Profile
    >>> p = Profile.named("half_sine", duration=0.407, amplitude=1.0, units="levels",
    ...                   degrees_per_level=0.6407)
    >>> round(float(p(0.2035)), 4), round(float(p.derivative(0.0)), 3)
    (0.6407, 4.945)
    """

    shape: str
    duration: float
    amplitude_deg: float = 0.0
    sample_times: tuple[float, ...] = ()
    sample_values_deg: tuple[float, ...] = ()
    function: Callable[[np.ndarray], np.ndarray] | None = field(default=None, repr=False)
    rate_function: Callable[[np.ndarray], np.ndarray] | None = field(default=None, repr=False)
    accel_fraction: float = DEFAULT_ACCEL_FRACTION
    jerk_fraction: float = DEFAULT_JERK_FRACTION
    expression: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "duration", _duration(self.duration))
        if self.shape not in SHAPES + ("callable",):
            raise ValueError(f"shape={self.shape!r} is not one of {', '.join(SHAPES)}")
        if not math.isfinite(self.amplitude_deg):
            raise ValueError(f"amplitude_deg={self.amplitude_deg!r} must be finite")
        for name in ("accel_fraction", "jerk_fraction"):
            value = _real(name, getattr(self, name))
            if not 0.0 < value <= 0.5:
                raise ValueError(f"{name}={value!r} must be in (0, 0.5] (a fraction of the "
                                 f"{'duration' if name == 'accel_fraction' else 'acceleration phase'})")
            object.__setattr__(self, name, value)

    # ------------------------------------------------------------------ constructors
    @classmethod
    def named(
        cls,
        shape: str,
        *,
        duration: float,
        amplitude: float | None = None,
        units: str = "levels",
        degrees_per_level: float = 0.6407,
        velocity: float | None = None,
        direction: int = 1,
        accel_fraction: float | None = None,
        jerk_fraction: float | None = None,
    ) -> Profile:
        """A named shape of :data:`SHAPES` (except ``samples`` and ``expression``).

        Parameters
        ----------
        shape : str
            ``ramp``, ``half_triangle``, ``half_sine``, ``abs_sine`` or
            ``constant_velocity``.
        duration : float
            Length of the motion in seconds.
        amplitude : float, optional
            Peak (or final, for a ramp) displacement, in ``units``, signed; not for
            ``constant_velocity``.  Default: one level in ``direction``.
        units : {"levels", "degrees"}
            Units of ``amplitude`` (and ``velocity``: levels/s or degrees/s).
        degrees_per_level : float
            Degrees of one level, to convert levels (Ψ, or the step of a measured level
            table: :func:`qcontrol.synth.pursuit.targets.level_step_deg`).
        velocity : float, optional
            For ``constant_velocity`` only: the signed speed.  Default: one level over
            ``duration`` in ``direction``.
        direction : {1, -1}
            Sign of the default size (``+1``: up; ``-1`` for a downward increment).  The
            pursuit functions and scenarios pass the sign of ``target_level −
            start_level``, so an omitted size is always one level toward the target.
        accel_fraction : float, optional
            ``trapezoid`` and ``s_curve``: the fraction of ``duration`` spent accelerating
            (and again decelerating), in ``(0, 0.5]``; default 1/3.
        jerk_fraction : float, optional
            ``s_curve``: the fraction of each acceleration phase over which the
            acceleration ramps up (and again down), in ``(0, 0.5]``; default 0.25.

        Examples
        --------
        >>> from qcontrol.profiles import Profile
        >>> ramp = Profile.named("ramp", duration=0.5, amplitude=1.0)  # one level of 0.6407 deg
        >>> float(ramp(0.25)), float(ramp.derivative(0.25))
        (0.32035, 1.2814)
        >>> cv = Profile.named("constant_velocity", duration=0.2, velocity=8.0, units="degrees")
        >>> round(cv.amplitude_deg, 6)  # 8 deg/s for 0.2 s
        1.6
        >>> float(Profile.named("half_sine", duration=0.4, direction=-1)(0.2))  # one level down
        -0.6407
        >>> trap = Profile.named("trapezoid", duration=0.3, amplitude=1.2, units="degrees",
        ...                      accel_fraction=0.25)
        >>> round(float(trap.derivative(0.15)), 6)  # cruise: A / (T − T_a) = 1.2 / 0.225
        5.333333
        """
        scale = _unit_scale(units, degrees_per_level)
        duration = _duration(duration)
        if direction not in (1, -1) or isinstance(direction, bool):
            raise ValueError(f"{direction=} must be 1 or -1 (the sign of the default size)")
        if shape == "samples":
            raise ValueError("shape 'samples' needs Profile.from_samples(times, values)")
        if shape == "expression":
            raise ValueError("shape 'expression' needs Profile.from_expression(text, duration=...)")
        fractions = {name: value for name, value in (("accel_fraction", accel_fraction),
                                                      ("jerk_fraction", jerk_fraction))
                     if value is not None}
        takes = {"trapezoid": ("accel_fraction",), "s_curve": ("accel_fraction", "jerk_fraction")}
        extra = sorted(set(fractions) - set(takes.get(shape, ())))
        if extra:
            raise ValueError(f"{extra[0]}={fractions[extra[0]]!r} does not apply to {shape!r} "
                             f"(only to {' / '.join(s for s, n in takes.items() if extra[0] in n)})")
        if shape == "constant_velocity":
            if amplitude is not None:
                raise ValueError(f"{amplitude=} does not apply to constant_velocity: give "
                                 "velocity= (signed speed in units per second)")
            if velocity is None:  # one level, whatever the units
                return cls(shape, duration, amplitude_deg=direction * float(degrees_per_level))
            return cls(shape, duration, amplitude_deg=_real("velocity", velocity) * scale * duration)
        if velocity is not None:
            raise ValueError(f"{velocity=} only applies to constant_velocity, not {shape!r} "
                             "(give amplitude=)")
        _value_and_rate(shape, np.zeros(1), 1.0, 1.0)  # validates the name
        size = (direction * float(degrees_per_level) if amplitude is None  # one level
                else _real("amplitude", amplitude) * scale)
        return cls(shape, duration, amplitude_deg=size, **fractions)

    @classmethod
    def from_samples(
        cls,
        times: Sequence[float],
        values: Sequence[float],
        *,
        units: str = "degrees",
        degrees_per_level: float = 0.6407,
    ) -> Profile:
        """Piecewise-linear profile through ``(times, values)``; ``times[0]`` must be 0.

        Examples
        --------
        >>> from qcontrol.profiles import Profile
        >>> p = Profile.from_samples([0.0, 0.1, 0.2], [0.0, 0.3, 0.3])
        >>> float(p(0.05)), p.duration
        (0.15, 0.2)
        """
        for name, given in (("times", times), ("values", values)):
            if hasattr(given, "__len__") and len(given) > MAX_SAMPLE_POINTS:
                raise ValueError(f"{name} has {len(given):,} points, over the limit of "
                                 f"{MAX_SAMPLE_POINTS:,}; resample the profile coarser")
        t = _real_array("times", times)
        v = _real_array("values", values) * _unit_scale(units, degrees_per_level)
        if t.ndim != 1 or t.size < 2 or t.shape != v.shape:
            raise ValueError("samples need two equally long lists of at least 2 times and values")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(v))):
            raise ValueError("sample times and values must be finite")
        if t[0] != 0.0 or np.any(np.diff(t) <= 0):
            raise ValueError("sample times must start at 0 and increase strictly")
        return cls("samples", float(t[-1]), float(np.max(np.abs(v))),
                   tuple(t.tolist()), tuple(v.tolist()))

    @classmethod
    def from_callable(
        cls,
        function: Callable[[np.ndarray], np.ndarray],
        *,
        duration: float,
        derivative: Callable[[np.ndarray], np.ndarray] | None = None,
    ) -> Profile:
        """Wrap a callable ``t [s] -> degrees above the start level``.

        A vectorised callable is used as is; one that only takes scalars (e.g. built on
        :func:`math.sin`, or ``min``) fails on an array probe and is then applied element
        by element.  The same holds for ``derivative``.  Without ``derivative`` the rate
        is a central difference (step 1 µs).  What the callable returns is checked on a
        probe and on every evaluation: real numbers (not complex), one per time (an
        array that broadcasts to the times' shape, or a scalar); anything else is a
        ``ValueError`` naming ``profile`` and the shape returned vs expected.

        Examples
        --------
        >>> import math
        >>> from qcontrol.profiles import Profile
        >>> p = Profile.from_callable(lambda t: 2.0 * t, duration=0.5)
        >>> round(float(p.derivative(0.25)), 6)
        2.0
        >>> q = Profile.from_callable(lambda t: math.sin(t), duration=0.5)  # scalar-only
        >>> [round(v, 4) for v in q([0.0, 0.5]).tolist()]
        [0.0, 0.4794]
        >>> Profile.from_callable(lambda t: t[:, None], duration=0.5)  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        ...
        ValueError: profile: the callable returned shape (3, 1) for times of shape (3,); ...
        """
        if not callable(function):
            raise ValueError(f"function={function!r} must be callable")
        if derivative is not None and not callable(derivative):
            raise ValueError(f"derivative={derivative!r} must be callable")
        probe = np.linspace(0.0, float(duration), 3) if isinstance(duration, (int, float)) else None
        function = _elementwise_if_scalar(function, probe, "profile")
        if derivative is not None:
            derivative = _elementwise_if_scalar(derivative, probe, "profile derivative")
        return cls("callable", duration, function=function, rate_function=derivative)

    @classmethod
    def from_expression(cls, text: str, *, duration: float, units: str = "degrees",
                        degrees_per_level: float = 0.6407,
                        where: str = "expression") -> Profile:
        """A formula in ``t`` (seconds) giving the angle above the start level, parsed with
        :func:`qcontrol.expressions.compile_expression` (a whitelist of numbers, ``t``,
        ``pi``, ``e``, ``+ - * / **`` and numpy functions; never ``eval``'d).

        The formula must be finite on ``[0, duration]`` (checked on 1001 points); the
        rate is a central difference (step 1 µs), as for :meth:`from_callable`.

        Examples
        --------
        >>> from qcontrol.profiles import Profile
        >>> p = Profile.from_expression("8*t - 2*sin(2*pi*t)", duration=0.5)
        >>> round(float(p(0.5)), 6), round(float(p.derivative(0.25)), 4)
        (4.0, 8.0)
        >>> Profile.from_expression("open('x')", duration=0.5, where="e")  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        ...
        ValueError: e: 'open' is not allowed (allowed: numbers, t, pi, e, + - * / **, ...)
        """
        scale = _unit_scale(units, degrees_per_level)
        formula = compile_expression(text, where=where)
        duration = _duration(duration)
        probe = np.linspace(0.0, duration, 1001)
        values = formula(probe)
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:
            raise ValueError(f"{where}: {text!r:.60} is not finite at t = {probe[bad[0]]:.6g} s "
                             f"(value {values[bad[0]]})")

        def scaled(t: np.ndarray) -> np.ndarray:
            return scale * formula(t)

        return cls("expression", duration, float(np.max(np.abs(values))) * scale,
                   function=scaled, expression=text)

    @classmethod
    def from_spec(cls, spec: Mapping[str, Any], *, duration: float, degrees_per_level: float,
                  direction: int = 1, where: str = "profile") -> Profile:
        """Build from a scenario's ``profile`` mapping (errors name the field).

        ``degrees_per_level`` and ``direction`` are as for :meth:`named`; scenarios call
        this through :func:`qcontrol.synth.pursuit.targets.profile_from_spec`, which
        passes the increment's own level step and sign (the rule of
        :func:`qcontrol.pursuit`).

        Examples
        --------
        >>> from qcontrol.profiles import Profile
        >>> p = Profile.from_spec({"shape": "half_sine", "amplitude": 0.5}, duration=0.4,
        ...                       degrees_per_level=0.6407)
        >>> p.describe()
        'half_sine, 0.3204 deg over 400 ms'
        >>> Profile.from_spec({"shape": "ramp", "amplitdue": 1}, duration=0.4,
        ...                   degrees_per_level=0.6407)  # doctest: +NORMALIZE_WHITESPACE
        Traceback (most recent call last):
        ...
        ValueError: profile: unknown key(s) amplitdue; allowed: accel_fraction, amplitude,
        expression, jerk_fraction, shape, times, units, values, velocity
        """
        if not isinstance(spec, Mapping):
            raise ValueError(f"{where}: must be a mapping with a 'shape' key, got {spec!r}")
        allowed = {"shape", "amplitude", "units", "velocity", "times", "values",
                   "accel_fraction", "jerk_fraction", "expression"}
        unknown = sorted(set(spec) - allowed)
        if unknown:
            raise ValueError(f"{where}: unknown key(s) {', '.join(unknown)}; allowed: "
                             f"{', '.join(sorted(allowed))}")
        shape = spec.get("shape")
        if shape not in SHAPES:
            raise ValueError(f"{where}.shape: {shape!r} is not one of {', '.join(SHAPES)}")
        units = spec.get("units", "levels" if shape not in ("samples", "expression") else "degrees")
        if (shape == "expression") != ("expression" in spec):
            raise ValueError(f"{where}: the key 'expression' goes with shape: expression (a "
                             "formula in t, seconds, giving degrees)")
        if shape == "expression":
            return cls.from_expression(spec["expression"], duration=duration, units=units,
                                       degrees_per_level=degrees_per_level,
                                       where=f"{where}.expression")
        try:
            if shape == "samples":
                profile = cls.from_samples(spec.get("times", ()), spec.get("values", ()),
                                           units=units, degrees_per_level=degrees_per_level)
                if abs(profile.duration - duration) > 1e-12:
                    raise ValueError(f"the samples span {profile.duration} s but the task's "
                                     f"duration_s is {duration} s")
                return profile
            return cls.named(shape, duration=duration, amplitude=spec.get("amplitude"),
                             units=units, degrees_per_level=degrees_per_level,
                             velocity=spec.get("velocity"), direction=direction,
                             accel_fraction=spec.get("accel_fraction"),
                             jerk_fraction=spec.get("jerk_fraction"))
        except ValueError as error:
            raise ValueError(f"{where}: {error}") from None

    # ------------------------------------------------------------------ evaluation
    def _clamped(self, t: np.ndarray | float) -> np.ndarray:
        return np.clip(np.asarray(t, dtype=float), 0.0, self.duration)

    def __call__(self, t: np.ndarray | float) -> np.ndarray:
        """Desired angle in degrees above the start level at ``t`` (held outside)."""
        tc = self._clamped(t)
        if self.shape in ("callable", "expression"):
            return _angles(self.function(tc), tc.shape, "profile")
        if self.shape == "samples":
            return np.interp(tc, self.sample_times, self.sample_values_deg)
        value, _ = _value_and_rate(self.shape, tc / self.duration, self.amplitude_deg,
                                   self.duration, self.accel_fraction, self.jerk_fraction)
        return value

    def derivative(self, t: np.ndarray | float) -> np.ndarray:
        """Desired angular velocity in degrees/s at ``t`` (0 outside the duration).

        Examples
        --------
        >>> from qcontrol.profiles import Profile
        >>> p = Profile.from_samples([0.0, 0.1, 0.2], [0.0, 0.3, 0.3])
        >>> [round(v, 6) for v in p.derivative([-0.05, 0.05, 0.15, 0.25]).tolist()]  # deg/s
        [0.0, 3.0, 0.0, 0.0]
        """
        t = np.asarray(t, dtype=float)
        tc = self._clamped(t)
        if self.shape in ("callable", "expression"):
            if self.rate_function is not None:
                rate = _angles(self.rate_function(tc), tc.shape, "profile derivative")
            else:
                h = 1e-6
                rate = (self(tc + h) - self(tc - h)) / (
                    np.minimum(tc + h, self.duration) - np.maximum(tc - h, 0.0)
                )
        elif self.shape == "samples":
            slopes = np.diff(self.sample_values_deg) / np.diff(self.sample_times)
            index = np.clip(np.searchsorted(self.sample_times, tc, side="right") - 1,
                            0, slopes.size - 1)
            rate = slopes[index]
        else:
            _, rate = _value_and_rate(self.shape, tc / self.duration, self.amplitude_deg,
                                      self.duration, self.accel_fraction, self.jerk_fraction)
        return np.where((t < 0) | (t > self.duration), 0.0, rate)

    def describe(self) -> str:
        """Short human description.

        Examples
        --------
        >>> from qcontrol.profiles import Profile
        >>> Profile.named("abs_sine", duration=0.407).describe()
        'abs_sine, 0.6407 deg over 407 ms'
        >>> Profile.from_samples([0.0, 0.1], [0.0, 0.2]).describe()
        'samples (2 points) over 100 ms'
        """
        if self.shape == "samples":
            return f"samples ({len(self.sample_times)} points) over {self.duration * 1e3:g} ms"
        if self.shape == "callable":
            return f"callable over {self.duration * 1e3:g} ms"
        if self.shape == "expression":
            return f"expression {self.expression!r} deg over {self.duration * 1e3:g} ms"
        return f"{self.shape}, {self.amplitude_deg:.4g} deg over {self.duration * 1e3:g} ms"


_SCALAR_ONLY = object()  # marker: the callable refused an array argument


def _elementwise_if_scalar(function: Callable[[np.ndarray], np.ndarray],
                           probe: np.ndarray | None, name: str) -> Callable[[np.ndarray], np.ndarray]:
    """``function`` if it maps an array probe to angles, else its element-wise form.

    The output is checked (:func:`_angles`): a wrongly shaped, complex or non-numeric
    result is a ``ValueError`` here instead of numpy's "setting an array element with a
    sequence" or a ``ComplexWarning`` later.
    """
    if probe is None:
        return function
    try:
        out = function(probe)
    except (TypeError, ValueError):  # math.sin(array), min(array, 1.0), float(array), ...
        out = _SCALAR_ONLY
    if out is not _SCALAR_ONLY:
        _angles(out, probe.shape, name)
        return function
    _angles(function(float(probe[0])), (), name)  # a scalar-only callable: a real scalar

    def elementwise(t: np.ndarray) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        values = [float(_angles(function(float(v)), (), name)) for v in t.reshape(-1).tolist()]
        return np.asarray(values, dtype=float).reshape(t.shape)

    return elementwise


def _angles(out: Any, shape: tuple[int, ...], name: str) -> np.ndarray:
    """``out`` as real floats of ``shape`` (broadcast), or a ``ValueError`` naming ``name``."""
    values = np.asarray(out)
    if values.dtype.kind == "c":
        raise ValueError(f"{name}: the callable returned complex values (e.g. "
                         f"{complex(values.reshape(-1)[0])}); it must return real angles in "
                         "degrees")
    if values.dtype.kind not in "biuf":
        try:
            if any(v is None for v in values.reshape(-1).tolist()):
                raise TypeError("None is not a number")
            values = values.astype(float)
        except (TypeError, ValueError):
            raise ValueError(f"{name}: the callable returned {out!r:.60}, not numbers; it "
                             "must return real angles in degrees") from None
    try:
        broadcast = np.broadcast_shapes(values.shape, shape)
    except ValueError:
        broadcast = None
    if broadcast != shape:
        raise ValueError(
            f"{name}: the callable returned shape {values.shape} for times of shape {shape}; "
            f"it must return one angle per time (an array of shape {shape}, or a scalar)")
    return np.broadcast_to(values.astype(float), shape).copy()


def _duration(value: Any) -> float:
    """``value`` as a positive, finite number of seconds, or a ``ValueError``."""
    return seconds("duration", value)


def _unit_scale(units: str, degrees_per_level: float) -> float:
    if units == "levels":
        return float(degrees_per_level)
    if units == "degrees":
        return 1.0
    raise ValueError(f"units={units!r} must be 'levels' or 'degrees'")


def _real(name: str, value: Any) -> float:
    """``value`` as a float, or a ``ValueError`` naming ``name``."""
    if isinstance(value, (str, bytes, bool)):
        raise ValueError(f"{name}={value!r} must be a number")
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name}={value!r} must be a number") from None
    if not math.isfinite(number):
        raise ValueError(f"{name}={value!r} must be a finite number")
    return number


def _real_array(name: str, values: Any) -> np.ndarray:
    """``values`` as a float array, or a ``ValueError`` naming ``name``."""
    if isinstance(values, (str, bytes, Mapping)):
        raise ValueError(f"{name}={values!r} must be a list of numbers")
    try:
        return np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name}={values!r} must be a list of numbers") from None
