"""Algorithm 1 of the thesis: pulse-primitive tracking commands (§6.3.2, eqs 45–61).

Model: the *second-order* plant of eq 43 (a third-order plant is designed on its
second-order part with the lag compensation of eq 42, see :mod:`.targets`).  Work is
done in the normalised level coordinate of one increment (0 at ``Θ_k``, 1 at
``Θ_k+1``), so eq 59 reads

``x_j(τ) = x_ref + B_eqv/√(1−ζ²) · e^{−ζωn(τ − t_off,j)} · sin(ωd(τ − t_off,j) + Φ_eqv)``

(the thesis's ``Ψ/ωn²`` factor is its gain normalisation ``K = Ψωn²``; with unit static
gain per level it is 1).  Every primitive ``j`` switches ON at the periodic instant of
eq 45 with ``|A| = 1`` (eq 46) and OFF at ``t_off,j``, the root of eq 59 at
``τ = t_on,j+1`` equal to the target of eq 48, searched by :func:`scipy.optimize.brentq`
in the bracket of eq 60.  The vibration left by all earlier switches is carried as one
equivalent impulse ``(B_eqv, Φ_eqv)`` from primitive to primitive (eqs 49–58).

Midpoint reference switch (Figs 79–80): when the target crosses ``(Θ_k + Θ_k+1)/2`` the
reference becomes the other level, that primitive has no ON command and its OFF sign is
inverted, and every later primitive has inverted signs (pulses *dip* from the upper
level) until the target crosses back.  The running level therefore always stays within
``[Θ_k, Θ_k+1]`` (eq 47).

Bracketing guarantee: with the Nyquist rule of §6.3.2 (``ω_c ≥ 2ωn``) a pulse lasts less
than half a damped period, so eq 59 at ``τ = t_on,j+1`` is monotone in ``t_off,j`` over
eq 60's interval; a root exists iff the residual ``F`` changes sign between the ends, and
then it is unique.  If it does not, the target is out of reach (eq 61) and
:class:`InfeasiblePrimitiveError` says which primitive failed and by how much.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from qcontrol.plant import Plant
from qcontrol.synth.options import Options, option, takes_options
from qcontrol.synth.pursuit.on_time import INTERVAL_TOLERANCE, constrained_sides, limit_off_instant
from qcontrol.synth.pursuit.targets import DesiredMotion

__all__ = [
    "InfeasiblePrimitiveError",
    "Primitive",
    "Tracking",
    "TrackingOptions",
    "equivalent_impulse",
    "iter_track",
    "max_displacement",
    "primitive_response",
    "track",
]

_XTOL = 1e-14  # s, root tolerance of the OFF instants
_SNAP = 1e-12  # s, an OFF this close to a bracket end is put on it (cancels exactly)
@dataclass(frozen=True)
class _Oscillator:
    """``σ = ζωn``, ``ωd``, ``√(1−ζ²)`` and ``ψ`` of eq 44 of a second-order plant."""

    sigma: float
    wd: float
    root: float
    psi: float

    @classmethod
    def of(cls, plant: Plant) -> _Oscillator:
        _, mode = plant.oscillatory_mode()
        zeta = plant.damping_ratio
        root = math.sqrt(1.0 - zeta**2)
        return cls(-mode.pole.real, mode.pole.imag, root, math.atan2(root, zeta))  # eq 44


def equivalent_impulse(
    plant: Plant,
    residual: tuple[float, float, float],
    a_on: float,
    t_on: float,
    a_off: float,
    t_off: float,
) -> tuple[float, float]:
    """``(B_eqv, Φ_eqv)`` at ``t_off`` of a residual plus an ON and an OFF step (eqs 49–58).

    Parameters
    ----------
    plant : Plant
        Second-order model (its ``ζ``, ``ωn``).
    residual : (A_r, φ_r, t_r)
        Vibration carried from earlier primitives: amplitude, phase and the instant
        they refer to.
    a_on, t_on : float
        ON step (``a_on = 0`` for the midpoint primitive that omits it).
    a_off, t_off : float
        OFF step; ``t_off`` is where the result refers to.

    Returns
    -------
    (float, float)
        Amplitude and phase: the oscillation for ``τ ≥ t_off`` is
        ``B_eqv/√(1−ζ²) e^{−ζωn(τ−t_off)} sin(ωd(τ−t_off) + Φ_eqv)`` (levels).

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.synth.pursuit.tracking import equivalent_impulse
    >>> p = qc.Plant.thesis()
    >>> b, phi = equivalent_impulse(p, (0.0, 0.0, 0.0), 1.0, 0.0, -1.0, 0.0)
    >>> abs(b) < 1e-15  # a zero-width pulse leaves nothing
    True
    """
    osc = _Oscillator.of(plant)
    a_r, phi_r, t_r = residual
    b_r = a_r * math.exp(-osc.sigma * (t_off - t_r))  # eq 49
    b_on = -a_on * math.exp(-osc.sigma * (t_off - t_on))  # eq 50
    b_off = -a_off  # eq 51
    ph_r = osc.wd * (t_off - t_r) + phi_r  # eq 52
    ph_on = osc.wd * (t_off - t_on) + osc.psi  # eq 53
    ph_off = osc.psi  # eq 54
    b1 = b_r * math.cos(ph_r) + b_on * math.cos(ph_on) + b_off * math.cos(ph_off)  # eq 57
    b2 = b_r * math.sin(ph_r) + b_on * math.sin(ph_on) + b_off * math.sin(ph_off)  # eq 58
    return math.hypot(b1, b2), math.atan2(b2, b1)  # eqs 55, 56 (atan2: the right quadrant)


def primitive_response(
    plant: Plant, reference: float, b_eqv: float, phi_eqv: float, t_off: float, tau: float
) -> float:
    """Eq 59: normalised position at ``τ ≥ t_off`` after primitive ``j``.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.synth.pursuit.tracking import equivalent_impulse, primitive_response
    >>> p = qc.Plant.thesis()
    >>> b, phi = equivalent_impulse(p, (0.0, 0.0, 0.0), 1.0, 0.0, -1.0, 0.01)
    >>> ref = float(p.step_response(0.02) - p.step_response(0.01))  # two steps, exact
    >>> abs(primitive_response(p, 0.0, b, phi, 0.01, 0.02) - ref) < 1e-12
    True
    """
    osc = _Oscillator.of(plant)
    lag = tau - t_off
    return reference + b_eqv / osc.root * math.exp(-osc.sigma * lag) * math.sin(
        osc.wd * lag + phi_eqv
    )  # eq 59


def max_displacement(plant: Plant, period: float) -> float:
    """Eq 61: largest displacement one primitive of length ``period`` can add (levels).

    It is the unit-step response at ``period``:
    ``1 − e^{−ζωn T}/√(1−ζ²) · sin(ωd T + ψ)``.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.synth.pursuit.tracking import max_displacement
    >>> p = qc.Plant.thesis(order=3).second_order_part()
    >>> dmax = max_displacement(p, 0.36 / 20)  # one 18 ms primitive at 11.4 Hz
    >>> round(dmax, 4), bool(abs(dmax - float(p.step_response(0.018))) < 1e-12)
    (0.6205, True)
    """
    osc = _Oscillator.of(plant)
    return 1.0 - math.exp(-osc.sigma * period) / osc.root * math.sin(osc.wd * period + osc.psi)


class InfeasiblePrimitiveError(ValueError):
    """Eq 61: primitive ``j`` cannot reach its target from where the residual leaves it.

    Attributes
    ----------
    primitive : int
        ``j`` (1-based).
    time : float
        The target instant ``t_on,j+1`` (s).
    required : float
        Displacement the primitive would have to add, ``θ_tar,j − θ_j−1(t_on,j+1)``, in
        levels (signed, in the increment's direction).
    achievable : tuple of float
        The displacements it can add, ``(low, high)`` in levels (one end is 0: no pulse;
        the other ``±Δθ_max`` of eq 61).
    degrees_per_level : float
        Ψ, to read the numbers in degrees.
    target : float or None
        The normalised target ``x_tar,j`` (0 at ``Θ_k``, 1 at ``Θ_k+1``), if known.
    profile_target : float or None
        The same target without eq 42's lag term (the profile itself, normalised), if
        known; equal to ``target`` when no lag compensation is applied.

    The message ends with advice that depends on the case: a target beyond the
    increment — put there by the eq 42 lag term ``τ θ̇_d`` (the profile itself is
    inside: a profile slower at that end, or ``lag_compensation=False``), or by the
    profile itself (it may overshoot a level by :data:`~.targets.RANGE_SLACK`: a
    smaller amplitude) — a target further than one pulse reaches (eq 61: a longer
    primitive reaches further, so *fewer* pulses or a slower profile), or a response
    that the carried vibration already takes past the target.  Every case also gives
    the ``tolerance`` that would accept the miss.
    """

    def __init__(self, primitive: int, time: float, required: float,
                 achievable: tuple[float, float], degrees_per_level: float,
                 target: float | None = None, profile_target: float | None = None) -> None:
        self.primitive = primitive
        self.time = time
        self.required = required
        self.achievable = achievable
        self.degrees_per_level = degrees_per_level
        self.target = target
        self.profile_target = profile_target
        low, high = achievable
        psi = degrees_per_level
        accept = f"tolerance >= {_shortfall(required, achievable):.4g} (levels) to accept the miss"
        if target is not None and not 0.0 <= target <= 1.0:
            where = f"its target x = {target:.4f} of the level lies outside the increment [0, 1]"
            if profile_target is None:
                advice = (f"{where}: bring the desired motion within the level there, or "
                          f"{accept}")
            elif 0.0 <= profile_target <= 1.0:
                advice = (f"{where}, the profile itself does not (x = {profile_target:.4f}): "
                          "the eq 42 lag term tau*d(theta_d)/dt pushes this fast end of the "
                          "profile past the level; use a profile that is slower there, "
                          f"lag_compensation=False, or {accept}")
            else:
                lag = ("" if profile_target == target else
                       f" (x = {profile_target:.4f} without the eq 42 lag term)")
                advice = (f"{where} because the profile itself does{lag}: it overshoots the "
                          "level (allowed up to RANGE_SLACK = 0.1 level) and pulses within "
                          "the increment cannot reach it; use an amplitude of at most one "
                          f"level, or {accept}")
        elif (high > 0 and required > high) or (low < 0 and required < low):
            advice = ("the target is further than one pulse reaches (eq 61: a longer "
                      "primitive reaches further): use fewer pulses (down to the Nyquist "
                      "limit) or a slower profile")
        else:
            advice = ("the vibration carried from earlier primitives already takes the "
                      "response past the target, and a pulse only pushes further: use a "
                      "smoother or slower profile, or another number of pulses")
        if "tolerance" not in advice:
            advice += f"; {accept}"
        super().__init__(
            f"primitive j={primitive} (target at t={time * 1e3:.3f} ms) is infeasible (eq 61): "
            f"it must add {required:+.4f} level ({required * psi:+.4f} deg) but can only add "
            f"between {low:+.4f} and {high:+.4f} level ({low * psi:+.4f} to {high * psi:+.4f} "
            f"deg); short by {_shortfall(required, achievable) * psi:.4f} deg; {advice}"
        )

    @property
    def shortfall(self) -> float:
        """Distance (levels) from the required displacement to the achievable range."""
        return _shortfall(self.required, self.achievable)


def _shortfall(required: float, achievable: tuple[float, float]) -> float:
    low, high = achievable
    return max(low - required, required - high, 0.0)


@dataclass(frozen=True)
class Primitive:
    """One primitive of Algorithm 1 (normalised amplitudes: +1 toward ``Θ_k+1``).

    ``a_on = 0`` marks the midpoint primitive (no ON command, ``midpoint_switch``).
    ``reference`` is ``x_ref`` after the primitive (0 or 1); ``b_eqv, phi_eqv`` the
    equivalent impulse at ``t_off`` (eqs 55–56); ``miss`` the accepted target error
    (levels, 0 when eq 59 was solved exactly); ``interval_limited`` is True when the
    root of eq 59 was moved to respect the drivers' minimum switching interval.

    Examples
    --------
    >>> import numpy as np, qcontrol as qc
    >>> from qcontrol.synth.pursuit.tracking import track
    >>> p = qc.Plant.thesis(order=3).second_order_part()
    >>> t_on = np.arange(20) * 0.018
    >>> first = track(p, lambda t: np.minimum(t / 0.36, 1.0), t_on, t_on + 0.018).primitives[0]
    >>> first.a_on, first.a_off, round(first.t_off * 1e3, 3), round(first.target, 3)  # ON for 0.92 ms
    (1, -1, 0.922, 0.05)
    """

    index: int
    t_on: float
    t_target: float
    a_on: int
    a_off: int
    t_off: float
    target: float
    reference: int
    b_eqv: float
    phi_eqv: float
    midpoint_switch: bool
    miss: float = 0.0
    interval_limited: bool = False


@dataclass(frozen=True)
class Tracking:
    """The primitives of a tracking command and their switches in real levels.

    Examples
    --------
    >>> import numpy as np, qcontrol as qc
    >>> from qcontrol.synth.pursuit.tracking import track
    >>> p = qc.Plant.thesis(order=3).second_order_part()
    >>> t_on = np.arange(20) * 0.018
    >>> res = track(p, lambda t: np.minimum(t / 0.36, 1.0), t_on, t_on + 0.018)
    >>> res.n_midpoint_switches, res.final_reference
    (1, 1)
    """

    primitives: tuple[Primitive, ...]
    start_level: int
    direction: int

    @property
    def final_reference(self) -> int:
        """``x_ref`` after the last primitive: 1 if tracking ends on ``Θ_k+1``."""
        return self.primitives[-1].reference if self.primitives else 0

    @property
    def n_midpoint_switches(self) -> int:
        """Primitives where the reference changed level (Figs 79–80)."""
        return sum(p.midpoint_switch for p in self.primitives)

    @property
    def misses(self) -> tuple[tuple[int, float], ...]:
        """``(j, achieved − target)`` of primitives accepted within the tolerance."""
        return tuple((p.index, p.miss) for p in self.primitives if p.miss != 0.0)

    def steps(self) -> tuple[np.ndarray, np.ndarray]:
        """Switch instants and level changes (unmerged; zero-width pulses included).

        Examples
        --------
        >>> import numpy as np, qcontrol as qc
        >>> from qcontrol.synth.pursuit.tracking import track
        >>> p = qc.Plant.thesis(order=3).second_order_part()
        >>> t_on = np.arange(20) * 0.018
        >>> times, deltas = track(p, lambda t: np.minimum(t / 0.36, 1.0), t_on, t_on + 0.018).steps()
        >>> times[:4].round(5).tolist(), deltas[:4].tolist()     # ON/OFF pulses of the first primitives
        ([0.0, 0.00092, 0.018, 0.01939], [1, -1, 1, -1])
        >>> int(deltas.sum())                                    # ends one level up
        1
        """
        times: list[float] = []
        deltas: list[int] = []
        for p in self.primitives:
            if p.a_on:
                times.append(p.t_on)
                deltas.append(p.a_on * self.direction)
            times.append(p.t_off)
            deltas.append(p.a_off * self.direction)
        return np.asarray(times, dtype=float), np.asarray(deltas, dtype=np.int64)


@dataclass(frozen=True)
class TrackingOptions(Options):
    """The settings of one Algorithm 1 run, declared once for :func:`track` and
    :func:`iter_track` (see :func:`track` for each).

    Examples
    --------
    >>> from qcontrol.synth.pursuit.tracking import TrackingOptions
    >>> TrackingOptions(direction=-1, min_interval=0.0009).settle
    1
    >>> TrackingOptions(direction=2)
    Traceback (most recent call last):
    ...
    ValueError: TrackingOptions.direction: 2 is not allowed; choose one of 1, -1
    """

    start_level: int = option(0, "p_k, to express the switches in levels", kind=int)
    direction: int = option(1, "sign of the increment", kind=int, choices=(1, -1))
    tolerance: float = option(0.0, "largest accepted target shortfall (levels)", kind=float,
                              minimum=0.0)
    min_interval: float = option(0.0, "shortest time between two switches of one unit (s)",
                                 kind=float, minimum=0.0)
    closing_on: bool = option(False, "a step onto the side settle follows the last target",
                              kind=bool)
    interval_tolerance: float = option(INTERVAL_TOLERANCE, "largest target miss accepted from "
                                       "min_interval (levels)", kind=float, minimum=0.0)
    settle: int = option(1, "side the tail lands on (1 = Θ_k+1, 0 = Θ_k)", kind=int,
                         choices=(1, 0))


@takes_options(TrackingOptions)
def track(
    plant: Plant,
    desired: Callable[[np.ndarray], np.ndarray],
    t_on: np.ndarray,
    t_target: np.ndarray,
    *,
    options: TrackingOptions,
) -> Tracking:
    """Run Algorithm 1 over the primitives ``t_on[j] -> t_target[j]``.

    Parameters
    ----------
    plant : Plant
        Second-order design model (eq 43).
    desired : callable
        Normalised desired motion ``x_des(t)`` (0 at ``Θ_k``, 1 at ``Θ_k+1``).
    t_on, t_target : ndarray
        ON instants (eq 45) and target instants ``t_on,j+1`` (eq 48).
    start_level, direction : int
        ``p_k`` and the sign of the increment, to express the switches in levels.
    tolerance : float
        Largest shortfall (levels) accepted when a target is out of reach: the nearest
        end of eq 60's bracket is taken and the miss recorded in :attr:`Primitive.miss`
        (e.g. a target exactly on ``Θ_k+1`` that the free response undershoots by
        1e-4 level).  0 (default) raises on any infeasible primitive.
    min_interval : float
        Shortest time (s) between two switches of one unit (the drivers' fastest
        switching, 0.9 ms in §4.1.2).  Every stay on a side of :func:`constrained_sides`
        (the levels from which only one unit of the actuator can leave: the one that
        just switched) lasts at least this long; the other side is served by a
        different, rested unit each time under a wear-levelling allocation.  When the
        root of eq 59 would violate it, the OFF instant moves to the admissible instant
        with the smallest target error (a zero-width or a long-enough pulse or gap); the
        miss is recorded (``interval_limited``) if it is at most ``interval_tolerance``,
        else :class:`IntervalLimitError` is raised.  It must be shorter than every
        primitive.  0 (default) is Algorithm 1 exactly as in the thesis.
    closing_on : bool
        A step onto the side ``settle`` follows at the last target instant when tracking
        ends on the other side (the tail's first switch in the eq 64 parity case): with
        ``min_interval`` the last stay is then a closed stay and is constrained too.
    interval_tolerance : float
        Largest target miss (levels) accepted from moving an OFF instant for
        ``min_interval`` (default :data:`INTERVAL_TOLERANCE`, 0.05 level).
    settle : {1, 0}
        The side the tail lands on (normalised; 1 = ``Θ_k+1``, the thesis's eq 64), for
        ``closing_on``.

    Raises
    ------
    InfeasiblePrimitiveError
        Eq 61: a target is out of a primitive's reach (no sign change over eq 60).
    IntervalLimitError
        ``min_interval`` moves an OFF instant so far that its target is missed by more
        than ``interval_tolerance``.
    ValueError
        ``min_interval`` not shorter than a primitive.

    Examples
    --------
    >>> import numpy as np, qcontrol as qc
    >>> from qcontrol.synth.pursuit.tracking import track
    >>> p = qc.Plant.thesis(order=3).second_order_part()
    >>> t_on = np.arange(20) * 0.018
    >>> res = track(p, lambda t: np.sin(np.pi * t / 0.36), t_on, t_on + 0.018)
    >>> times, deltas = res.steps()
    >>> from qcontrol.simulate import level_response
    >>> y = level_response(p, qc.Timeline.from_steps(times, deltas), t_on + 0.018)
    >>> bool(np.allclose(y, np.sin(np.pi * (t_on + 0.018) / 0.36), atol=1e-12))  # eq 48 hit
    True
    """
    primitives = tuple(iter_track(plant, desired, t_on, t_target, options=options))
    return Tracking(primitives, options.start_level, options.direction)


@takes_options(TrackingOptions)
def iter_track(
    plant: Plant,
    desired: Callable[[np.ndarray], np.ndarray],
    t_on: np.ndarray,
    t_target: np.ndarray,
    *,
    options: TrackingOptions,
) -> Iterator[Primitive]:
    """Algorithm 1 one primitive at a time (the real-time form of :func:`track`).

    Same parameters as :func:`track`; each ``next()`` solves one OFF instant (eq 59 in
    eq 60's bracket) from the carried equivalent impulse, so the time one call takes is
    the controller's latency per primitive (``benchmarks/bench_pursuit.py``).

    Examples
    --------
    >>> import numpy as np, qcontrol as qc
    >>> from qcontrol.synth.pursuit.tracking import iter_track
    >>> p = qc.Plant.thesis(order=3).second_order_part()
    >>> t_on = np.arange(20) * 0.018
    >>> steps = iter_track(p, lambda t: np.sin(np.pi * t / 0.36), t_on, t_on + 0.018)
    >>> first = next(steps)
    >>> first.index, first.a_on, bool(first.t_on <= first.t_off <= first.t_target)
    (1, 1, True)
    """
    if plant.order != 2:
        raise ValueError(f"plant.order={plant.order} must be 2: Algorithm 1 designs on eq 43")
    min_interval = options.min_interval
    t_on, t_target = np.asarray(t_on, dtype=float), np.asarray(t_target, dtype=float)
    if min_interval > 0 and t_on.size and min_interval >= float(np.min(t_target - t_on)):
        raise ValueError(
            f"min_on_time_s = {min_interval:g} s must be shorter than a primitive "
            f"({float(np.min(t_target - t_on)):g} s = duration / pulses): a pulse could only "
            "be empty or last the whole primitive; use fewer pulses or a smaller limit")
    return _iter_track(plant, desired, t_on, t_target, options)


def _iter_track(plant: Plant, desired: Callable[[np.ndarray], np.ndarray], t_on: np.ndarray,
                t_target: np.ndarray, options: TrackingOptions) -> Iterator[Primitive]:
    """The loop of Algorithm 1 (lines 1-10); see :func:`track`."""
    start_level, direction, tolerance = options.start_level, options.direction, options.tolerance
    min_interval, closing_on, settle = options.min_interval, options.closing_on, options.settle
    interval_tolerance = options.interval_tolerance
    targets = np.asarray(desired(np.asarray(t_target, dtype=float)), dtype=float)  # eq 48
    # the same targets without eq 42's term, to word an eq 61 failure (DesiredMotion only)
    lag_free = (np.asarray(desired.lag_free(t_target), dtype=float)
                if isinstance(desired, DesiredMotion) else None)
    plan = _sign_plan(targets)
    sides = constrained_sides(start_level, direction, plant.units_per_actuator)
    residual = (0.0, 0.0, float(t_on[0]))  # at rest at Θ_k: A_r,1 = 0
    switches: dict[float, int] = {}  # the command so far, simultaneous steps merged
    for j, (start, end, target) in enumerate(zip(t_on.tolist(), t_target.tolist(),
                                                 targets.tolist(), strict=True), 1):
        a_on, a_off, reference, crossing = plan[j - 1]
        if j < len(plan):
            next_on = plan[j][0]  # the next primitive's ON step at `end`
        else:  # the tail's first step (parity case of eq 64) closes the last stay
            next_on = settle - reference if closing_on else 0

        def miss(t_off: float, a_on: int = a_on, a_off: int = a_off, start: float = start,
                 end: float = end, target: float = target, ref: int = reference,
                 residual: tuple[float, float, float] = residual) -> float:
            b, phi = equivalent_impulse(plant, residual, a_on, start, a_off, t_off)
            return primitive_response(plant, ref, b, phi, t_off, end) - target  # eq 59

        low, high = miss(start), miss(end)  # eq 60's bracket
        missed = 0.0
        if abs(low) <= 1e-13:
            t_off = start
        elif abs(high) <= 1e-13:
            t_off = end
        elif (low < 0) == (high < 0):  # eq 61: no root in the bracket
            free = _free_position(plant, residual, reference - a_on - a_off, end)
            reach = sorted((low + target - free, high + target - free))
            error = InfeasiblePrimitiveError(
                j, end, target - free, (reach[0], reach[1]), plant.degrees_per_level, target,
                None if lag_free is None else float(lag_free[j - 1]))
            if error.shortfall > tolerance:
                raise error
            t_off, missed = (start, low) if abs(low) < abs(high) else (end, high)
        else:
            t_off = brentq(miss, start, end, xtol=_XTOL)
            if t_off - start < _SNAP:
                t_off = start
            elif end - t_off < _SNAP:
                t_off = end
        limited = False
        if min_interval > 0:
            moved = limit_off_instant(t_off, miss, switches, primitive=j, start=start, end=end,
                                      steps=(a_on, a_off, next_on), min_interval=min_interval,
                                      sides=sides, interval_tolerance=interval_tolerance,
                                      degrees_per_level=plant.degrees_per_level)
            if moved is not None:
                t_off, missed, limited = moved, miss(moved), True
        if a_on:
            switches[start] = switches.get(start, 0) + a_on
        switches[t_off] = switches.get(t_off, 0) + a_off
        b_eqv, phi_eqv = equivalent_impulse(plant, residual, a_on, start, a_off, t_off)
        yield Primitive(j, start, end, a_on, a_off, t_off, target, reference, b_eqv, phi_eqv,
                        crossing, missed, limited)
        residual = (b_eqv, phi_eqv, t_off)  # Algorithm 1 line 10


def _sign_plan(targets: np.ndarray) -> list[tuple[int, int, int, bool]]:
    """``(a_on, a_off, reference after, midpoint crossing)`` of every primitive.

    They depend on the targets only (eq 46 and the midpoint rule of Figs 79–80).
    """
    plan = []
    reference, polarity = 0, 1  # +1: pulses rise from Θ_k; −1: they dip from Θ_k+1
    for target in targets.tolist():
        crossing = (reference == 0 and target > 0.5) or (reference == 1 and target < 0.5)
        if crossing:  # invert signs from here on, omit this ON command
            polarity = -polarity
            plan.append((0, -polarity, 1 - reference, True))  # OFF inverted: onto the new ref
            reference = 1 - reference
        else:
            plan.append((polarity, -polarity, reference, False))  # eq 46
    return plan


def _free_position(plant: Plant, residual: tuple[float, float, float], reference: int,
                   tau: float) -> float:
    """Position at ``τ`` from the carried residual alone (no new switch)."""
    a_r, phi_r, t_r = residual
    return primitive_response(plant, reference, a_r, phi_r, t_r, tau)
