"""Transmissibility of the mount (§5.5, eq 35, Fig 61): how much of a base motion reaches the camera.

The camera on its compliant actuators is a base-excited 2nd-order oscillator: the frame
turns by ``y``, the camera by ``θ``, and ``θ̈ + 2ζωₙθ̇ + ωₙ²θ = 2ζωₙẏ + ωₙ²y``, so
``Θ(s)/Y(s) = (2ζωₙs + ωₙ²)/(s² + 2ζωₙs + ωₙ²)``; its gain is eq 35.  Pure math: the
model is the plant's oscillatory mode (the 2nd-order model, or the 2nd-order part of a
3rd-order plant; the lag ``τ`` belongs to the drive, not to the mount).
"""

from __future__ import annotations

import math

import numpy as np

from qcontrol.plant import Plant

__all__ = ["isolation_frequency_hz", "transmissibility", "transmissibility_peak"]


def _check(plant: Plant) -> tuple[float, float]:
    if not isinstance(plant, Plant):
        raise TypeError(f"plant={type(plant).__name__} must be a qcontrol.Plant")
    return float(plant.natural_frequency_hz), float(plant.damping_ratio)


def transmissibility(plant: Plant, frequency_hz) -> np.ndarray:
    """``|Θ(jω)/Y(jω)|`` at ``frequency_hz`` (eq 35), γ = ω/ωₙ.

    Parameters
    ----------
    plant : Plant
        Its natural frequency and damping ratio (the oscillatory mode).
    frequency_hz : float or array_like
        Non-negative frequencies of the base motion in Hz.

    Returns
    -------
    ndarray of float, the shape of ``frequency_hz``: 1 at 0 Hz, 1 again at √2·fₙ, falling
    as ``2ζ/γ`` far above.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.transmissibility import transmissibility
    >>> p = qc.Plant.thesis()                                    # 14.4 Hz, zeta 0.19
    >>> transmissibility(p, [0.0, 14.4, 14.4 * 2 ** 0.5]).round(4).tolist()
    [1.0, 2.8152, 1.0]
    """
    fn, zeta = _check(plant)
    f = np.asarray(frequency_hz, dtype=float)
    if not np.all(np.isfinite(f)) or np.any(f < 0):
        raise ValueError(f"frequency_hz={frequency_hz!r} must be finite and non-negative")
    gamma = f / fn
    # eq 35: T = sqrt(1 + (2ζγ)²) / sqrt((1 − γ²)² + (2ζγ)²)
    return np.sqrt(1.0 + (2 * zeta * gamma) ** 2) / np.sqrt((1.0 - gamma**2) ** 2 + (2 * zeta * gamma) ** 2)


def transmissibility_peak(plant: Plant) -> tuple[float, float]:
    """``(frequency_hz, gain)`` of the resonance peak of eq 35.

    Setting d|T|²/dγ² = 0 gives ``γₚ² = (√(1 + 8ζ²) − 1) / (4ζ²)`` (just below ωₙ).

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.transmissibility import transmissibility_peak
    >>> [round(v, 3) for v in transmissibility_peak(qc.Plant.thesis())]
    [13.936, 2.855]
    """
    fn, zeta = _check(plant)
    gamma = math.sqrt((math.sqrt(1.0 + 8.0 * zeta**2) - 1.0) / (4.0 * zeta**2))
    frequency = gamma * fn
    return frequency, float(transmissibility(plant, frequency))


def isolation_frequency_hz(plant: Plant) -> float:
    """Above ``√2·fₙ`` the mount attenuates base motion (``|T| < 1``), whatever the damping.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.transmissibility import isolation_frequency_hz
    >>> round(isolation_frequency_hz(qc.Plant.thesis()), 3)
    20.365
    """
    fn, _ = _check(plant)
    return math.sqrt(2.0) * fn
