"""Sensitivity of a command's residual vibration to model errors (Fig 12, §3.3).

The command is kept fixed and evaluated on plants whose natural frequency or damping
ratio is off by a relative error ``e`` (``fn(1 + e)`` or ``ζ(1 + e)``); the residual
vibration after the last switch is computed exactly (:func:`qcontrol.residual`).  The
nominal plant is first reduced to the command's move with ``plant.for_move(p0, p1)``
(amplitude-dependent frequency, §3.2.2), so the base plant and the design plant give the
same curve.  Two normalisations are reported: the issue's *fraction of the move*
(envelope at the last switch in levels divided by ``|p1 − p0|``) and the classical
*fraction of an unshaped step's* residual (``Residual.relative``); they differ by the
step's overshoot envelope ``1/√(1−ζ²)`` (1.019 for ζ = 0.19).  The thesis's Fig 12 plots
RMS position error against the parameter; the residual vibration used here is the
quantity a vibration-suppressing command is judged by (DESIGN.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize_scalar

from qcontrol.plant import Plant
from qcontrol.simulate import Command, residual

__all__ = ["PARAMETERS", "REFERENCES", "SensitivityCurve", "max_residual",
           "sensitivity"]

PARAMETERS = ("frequency", "damping")
REFERENCES = ("move", "step")


@dataclass(frozen=True)
class SensitivityCurve:
    """Residual vibration of one command against a relative parameter error.

    Attributes
    ----------
    parameter : str
        ``"frequency"`` (``fn``) or ``"damping"`` (``ζ``).
    errors : ndarray
        Relative errors ``e`` (0 is the nominal model).
    relative : ndarray
        Residual amplitude as a fraction of an unshaped step's (1.0 = no suppression).
    amplitude : ndarray
        Residual amplitude in levels.
    of_move : ndarray
        Residual amplitude as a fraction of the move ``|p1 − p0|`` (the issue's measure).
    """

    parameter: str
    errors: np.ndarray
    relative: np.ndarray
    amplitude: np.ndarray
    of_move: np.ndarray

    def values(self, reference: str = "move") -> np.ndarray:
        """``of_move`` (``reference="move"``) or ``relative`` (``"step"``).

        Examples
        --------
        >>> import numpy as np, qcontrol as qc
        >>> from qcontrol.synth.saccade.sensitivity import sensitivity
        >>> p = qc.Plant.thesis()
        >>> curve = sensitivity(p, qc.saccade(p, 0, 4), errors=np.array([-0.1, 0.0, 0.1]))
        >>> curve.values("move").round(4).tolist(), curve.values("step").round(4).tolist()  # ratio 1/√(1−ζ²)
        ([0.0976, 0.0, 0.0845], [0.0958, 0.0, 0.0829])
        """
        if reference not in REFERENCES:
            raise ValueError(f"{reference=} must be one of {', '.join(REFERENCES)}")
        return self.of_move if reference == "move" else self.relative

    def within(self, limit: float, reference: str = "move") -> tuple[float, float] | None:
        """The widest error interval around 0 on which the residual is ``≤ limit`` (sampled).

        The errors are taken in increasing order and must include 0 (the nominal model);
        ``None`` if the residual at 0 already exceeds ``limit``.

        Examples
        --------
        >>> import numpy as np, qcontrol as qc
        >>> from qcontrol.synth.saccade.sensitivity import sensitivity
        >>> p = qc.Plant.thesis()
        >>> errors = np.linspace(-0.2, 0.2, 9)                       # 5 % steps of fn
        >>> zv = sensitivity(p, qc.saccade(p, 0, 4), errors=errors)
        >>> [round(e, 2) for e in zv.within(0.05)], [round(e, 2) for e in zv.within(0.1)]  # 5 %, 10 %
        ([-0.05, 0.05], [-0.1, 0.1])
        >>> sensitivity(p, qc.Timeline.step(0, 4), errors=errors).within(0.05) is None   # a step always rings
        True
        """
        order = np.argsort(self.errors, kind="stable")
        errors = np.asarray(self.errors, dtype=float)[order]
        ok = self.values(reference)[order] <= limit
        zero = np.flatnonzero(np.abs(errors) <= 1e-12)  # 0 up to round-off (linspace)
        if zero.size == 0:
            raise ValueError(f"errors={errors.tolist()} must include 0 (the nominal model) for "
                             "an interval around it")
        centre = int(zero[0])
        if not ok[centre]:
            return None
        lo = hi = centre
        while lo > 0 and ok[lo - 1]:
            lo -= 1
        while hi < ok.size - 1 and ok[hi + 1]:
            hi += 1
        return float(errors[lo]), float(errors[hi])


def _perturbed(plant: Plant, parameter: str, error: float) -> Plant:
    if parameter == "frequency":
        return plant.replace(natural_frequency_hz=plant.natural_frequency_hz * (1 + error),
                             large_stroke_frequency_hz=None)
    return plant.replace(damping_ratio=plant.damping_ratio * (1 + error),
                         large_stroke_frequency_hz=None)


def _move_size(command: Command) -> float:
    move = abs(float(np.sum(np.asarray(command.deltas, dtype=float))))
    if not move > 0:
        raise ValueError("the command's net move is zero: a residual relative to the move is "
                         "undefined")
    return move


def _errors(errors) -> np.ndarray:
    """Relative errors as a sorted 1-D float array (``ValueError`` naming the parameter)."""
    try:
        values = np.asarray(errors, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"errors={errors!r} must be a 1-D sequence of relative errors") from None
    if values.ndim != 1:
        raise ValueError(f"errors={errors!r} must be a 1-D sequence of relative errors "
                         f"(got {values.ndim} dimensions)")
    return np.sort(values, kind="stable")


def _check(parameter: str, errors: np.ndarray) -> None:
    if parameter not in PARAMETERS:
        raise ValueError(f"{parameter=} must be one of {', '.join(PARAMETERS)}")
    if errors.size == 0 or not np.all(np.isfinite(errors)) or np.any(errors <= -1):
        raise ValueError("errors must be finite relative errors greater than -1")


def sensitivity(
    plant: Plant,
    command: Command,
    *,
    parameter: str = "frequency",
    errors: np.ndarray | None = None,
) -> SensitivityCurve:
    """Residual vibration of ``command`` on plants with a wrong ``fn`` or ``ζ``.

    Parameters
    ----------
    plant : Plant
        Nominal model; reduced to the command's move (:meth:`Plant.for_command`, so the
        base plant and the design plant give the same curve).
    command : Command
        Timeline or reference shaper.
    parameter : {"frequency", "damping"}
        Which parameter is in error.
    errors : array_like, optional
        Relative errors, a 1-D sequence (default ``−0.3 … 0.3`` in 121 steps); the curve
        holds them in increasing order.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.synth.saccade.sensitivity import sensitivity
    >>> p = qc.Plant.thesis()
    >>> curve = sensitivity(p, qc.saccade(p, 0, 4), errors=[-0.1, 0.0, 0.1])
    >>> [round(float(x), 3) for x in curve.of_move]       # fraction of the 4-level move
    [0.098, 0.0, 0.084]
    >>> [round(float(x), 3) for x in curve.relative]      # fraction of a step's residual
    [0.096, 0.0, 0.083]
    """
    values = np.linspace(-0.3, 0.3, 121) if errors is None else _errors(errors)
    _check(parameter, values)
    move = _move_size(command)
    nominal = plant.for_command(command)
    results = [residual(_perturbed(nominal, parameter, float(e)), command) for e in values]
    amplitude = np.array([r.amplitude for r in results])
    return SensitivityCurve(
        parameter,
        values,
        np.array([r.relative for r in results]),
        amplitude,
        amplitude / move,
    )


def max_residual(plant: Plant, command: Command, *, band: float = 0.1,
                 parameter: str = "frequency", samples: int = 201,
                 reference: str = "move") -> float:
    """Largest residual vibration over the error band ``[−band, +band]``.

    As a fraction of the move (``reference="move"``, the issue's measure) or of an
    unshaped step's residual (``"step"``).  Sampled on ``samples`` points, then the
    largest sample is refined by a bounded scalar maximisation between its neighbours.
    ``plant`` is reduced to the command's move first (:meth:`Plant.for_command`).

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.synth.saccade.sensitivity import max_residual
    >>> p = qc.Plant.thesis()
    >>> round(max_residual(p, qc.Timeline.step(0, 4), band=0.1, reference="step"), 3)
    1.0
    >>> round(max_residual(p, qc.Timeline.step(0, 4), band=0.1), 4)  # 1/sqrt(1 - 0.19**2)
    1.0185
    """
    if not (np.isfinite(band) and 0 < band < 1):
        raise ValueError(f"{band=} must be a relative error in (0, 1)")
    if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or samples < 3:
        raise ValueError(f"{samples=} must be an integer >= 3")
    samples = int(samples)
    curve = sensitivity(plant, command, parameter=parameter,
                        errors=np.linspace(-band, band, samples))
    values = curve.values(reference)
    nominal = plant.for_command(command)
    scale = _move_size(command) if reference == "move" else None

    def value(error: float) -> float:
        r = residual(_perturbed(nominal, parameter, error), command)
        return r.amplitude / scale if scale is not None else r.relative

    i = int(np.argmax(values))
    lo = curve.errors[max(i - 1, 0)]
    hi = curve.errors[min(i + 1, samples - 1)]
    if hi <= lo:
        return float(values[i])
    best = minimize_scalar(lambda e: -value(float(e)), bounds=(float(lo), float(hi)),
                           method="bounded", options={"xatol": 1e-7})
    return float(max(values[i], -best.fun))
