"""Sensitivity of a command's residual vibration to model errors (Fig 12, §3.3).

The command is kept fixed and evaluated on plants whose natural frequency or damping
ratio is off by a relative error ``e`` (``fn(1 + e)`` or ``ζ(1 + e)``); the residual
vibration after the last switch is computed exactly (:func:`qcontrol.residual`), as a
fraction of an unshaped step's of the same move (``Residual.relative``).  The thesis's
Fig 12 plots RMS position error against the parameter; the residual vibration used
here is the quantity a vibration-suppressing command is judged by (DESIGN.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize_scalar

from qcontrol.plant import Plant
from qcontrol.simulate import Command, residual

__all__ = ["PARAMETERS", "SensitivityCurve", "max_residual", "sensitivity"]

PARAMETERS = ("frequency", "damping")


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
    """

    parameter: str
    errors: np.ndarray
    relative: np.ndarray
    amplitude: np.ndarray

    def within(self, limit: float) -> tuple[float, float] | None:
        """The widest error interval around 0 on which ``relative ≤ limit`` (sampled)."""
        ok = self.relative <= limit
        centre = int(np.argmin(np.abs(self.errors)))
        if not ok[centre]:
            return None
        lo = hi = centre
        while lo > 0 and ok[lo - 1]:
            lo -= 1
        while hi < ok.size - 1 and ok[hi + 1]:
            hi += 1
        return float(self.errors[lo]), float(self.errors[hi])


def _perturbed(plant: Plant, parameter: str, error: float) -> Plant:
    if parameter == "frequency":
        return plant.replace(natural_frequency_hz=plant.natural_frequency_hz * (1 + error),
                             large_stroke_frequency_hz=None)
    return plant.replace(damping_ratio=plant.damping_ratio * (1 + error),
                         large_stroke_frequency_hz=None)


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
        Nominal (design) model; pass ``plant.for_move(...)`` for amplitude dependence.
    command : Command
        Timeline or reference shaper.
    parameter : {"frequency", "damping"}
        Which parameter is in error.
    errors : array_like, optional
        Relative errors (default ``−0.3 … 0.3`` in 121 steps).

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.synth.saccade.sensitivity import sensitivity
    >>> p = qc.Plant.thesis()
    >>> curve = sensitivity(p, qc.saccade(p, 0, 4), errors=[-0.1, 0.0, 0.1])
    >>> [round(float(x), 3) for x in curve.relative]
    [0.096, 0.0, 0.083]
    """
    values = np.linspace(-0.3, 0.3, 121) if errors is None else np.asarray(errors, dtype=float)
    _check(parameter, values)
    results = [residual(_perturbed(plant, parameter, float(e)), command) for e in values]
    return SensitivityCurve(
        parameter,
        values,
        np.array([r.relative for r in results]),
        np.array([r.amplitude for r in results]),
    )


def max_residual(plant: Plant, command: Command, *, band: float = 0.1,
                 parameter: str = "frequency", samples: int = 201) -> float:
    """Largest relative residual vibration over the error band ``[−band, +band]``.

    Sampled on ``samples`` points, then the largest sample is refined by a bounded
    scalar maximisation between its neighbours.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.synth.saccade.sensitivity import max_residual
    >>> p = qc.Plant.thesis()
    >>> round(max_residual(p, qc.Timeline.step(0, 4), band=0.1), 3)  # a step: 1 everywhere
    1.0
    """
    if not (np.isfinite(band) and 0 < band < 1):
        raise ValueError(f"{band=} must be a relative error in (0, 1)")
    if samples < 3:
        raise ValueError(f"{samples=} must be >= 3")
    curve = sensitivity(plant, command, parameter=parameter,
                        errors=np.linspace(-band, band, samples))
    i = int(np.argmax(curve.relative))
    lo = curve.errors[max(i - 1, 0)]
    hi = curve.errors[min(i + 1, samples - 1)]
    if hi <= lo:
        return float(curve.relative[i])
    best = minimize_scalar(
        lambda e: -residual(_perturbed(plant, parameter, float(e)), command).relative,
        bounds=(float(lo), float(hi)), method="bounded", options={"xatol": 1e-7})
    return float(max(curve.relative[i], -best.fun))
