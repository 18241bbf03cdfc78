"""Reference input shapers for the comparison tables: ZV, ZVD (continuous) and UM-ZV.

* **ZV / ZVD** (Singer & Seering): impulses of *non-integer* amplitude at multiples of
  half the damped period, ``K = e^{−ζπ/√(1−ζ²)}``:
  ZV ``[1, K]/(1+K)`` at ``[0, π/ωd]``; ZVD ``[1, 2K, K²]/(1+K)²`` at ``[0, π/ωd, 2π/ωd]``
  — the closed forms of eqs 62–63 (and their ``ωn``-derivative) for positive pulses.
  Scaled by the move they are step commands binary units cannot produce, so they are
  returned as :class:`ReferenceCommand` (not a Timeline) and registered as not
  implementable.
* **UM-ZV** (unity magnitude, ``+1 −1 +1`` scaled by the move): integer, so a Timeline;
  its two instants are solved exactly on the damped model (it is also the
  time-optimal command with bounded levels, :mod:`.time_optimal`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from qcontrol.plant import Plant
from qcontrol.synth.saccade.patterns import Structure, level_bounds
from qcontrol.synth.saccade.search import ProblemSet
from qcontrol.synth.saccade.timing import Oscillator, closure_cells, refine
from qcontrol.timeline import Exposure, Timeline

__all__ = ["ReferenceCommand", "um_zv", "zv", "zvd"]


@dataclass(frozen=True, eq=False)
class ReferenceCommand:
    """A step command with real amplitudes (satisfies :class:`qcontrol.Command`).

    Attributes
    ----------
    times : ndarray
        Step instants in seconds.
    deltas : ndarray of float
        Step sizes in levels (not integers: not implementable on binary units).
    initial_level : int
        Level before the first step.
    exposures : tuple of Exposure
        Camera frames to evaluate.
    meta : mapping
        ``method`` and ``implementable: False``.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.synth.saccade.shapers import zv
    >>> cmd = zv(qc.Plant.thesis(), 0, 4)
    >>> from qcontrol.simulate import Command
    >>> isinstance(cmd, Command), [round(float(d), 3) for d in cmd.deltas]
    (True, [2.59, 1.41])
    """

    times: np.ndarray
    deltas: np.ndarray
    initial_level: int = 0
    exposures: tuple[Exposure, ...] = ()
    meta: Any = field(default_factory=lambda: MappingProxyType({}))

    def __post_init__(self) -> None:
        times = np.array(self.times, dtype=float)
        deltas = np.array(self.deltas, dtype=float)
        if times.shape != deltas.shape or times.ndim != 1:
            raise ValueError("times and deltas must be 1-D arrays of the same length")
        if not (np.all(np.isfinite(times)) and np.all(np.isfinite(deltas))):
            raise ValueError("times and deltas must be finite")
        if np.any(np.diff(times) <= 0):
            raise ValueError("times must increase strictly")
        times.setflags(write=False)
        deltas.setflags(write=False)
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "deltas", deltas)
        object.__setattr__(self, "exposures", tuple(self.exposures))
        object.__setattr__(self, "meta", MappingProxyType(dict(self.meta)))

    @property
    def end_time(self) -> float:
        """Instant of the last step (s)."""
        return float(self.times[-1]) if self.times.size else 0.0


def _move_plant(plant: Plant, start_level: int, target_level: int) -> Plant:
    """The move's plant after checking the levels (integers within the actuator range)."""
    level_bounds(plant, start_level, target_level, "actuator")
    if start_level == target_level:
        raise ValueError(f"start_level={start_level} equals target_level: nothing to shape")
    return plant.for_move(start_level, target_level)


def _shaper(name: str, plant: Plant, start_level: int, target_level: int,
            exposures: tuple[Exposure, ...], impulses: int) -> ReferenceCommand:
    design = _move_plant(plant, start_level, target_level)
    osc = Oscillator.of(design)
    k = math.exp(-osc.kappa * math.pi)  # K = e^{−ζπ/√(1−ζ²)}
    # ZV: [1, K]/(1+K); ZVD: [1, 2K, K²]/(1+K)² (binomial coefficients of (1 + K)^n)
    weights = np.array([math.comb(impulses - 1, i) * k**i for i in range(impulses)])
    half = math.pi / osc.damped_frequency
    return ReferenceCommand(half * np.arange(impulses),
                            (target_level - start_level) * weights / weights.sum(),
                            start_level, exposures, {"method": name, "implementable": False})


def zv(plant: Plant, start_level: int, target_level: int,
       exposures: tuple[Exposure, ...] = ()) -> ReferenceCommand:
    """Continuous zero-vibration shaper applied to the move (two impulses, half a period).

    ``start_level`` and ``target_level`` must be different integer levels of the plant's
    range (``ValueError`` otherwise), as for :func:`zvd` and :func:`um_zv`.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.synth.saccade.shapers import zv
    >>> p = qc.Plant.thesis()
    >>> qc.residual(p, zv(p, 0, 4)).amplitude < 1e-12
    True
    """
    return _shaper("zv", plant, start_level, target_level, exposures, 2)


def zvd(plant: Plant, start_level: int, target_level: int,
        exposures: tuple[Exposure, ...] = ()) -> ReferenceCommand:
    """Continuous ZVD shaper (three impulses over one damped period), robust to ``ωn``.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.synth.saccade.shapers import zvd
    >>> p = qc.Plant.thesis()
    >>> cmd = zvd(p, 0, 4)
    >>> round(cmd.end_time * 1e3, 2), qc.residual(p, cmd).amplitude < 1e-12
    (70.73, True)
    """
    return _shaper("zvd", plant, start_level, target_level, exposures, 3)


def um_zv(plant: Plant, start_level: int, target_level: int,
          exposures: tuple[Exposure, ...] = ()) -> Timeline:
    """Unity-magnitude ZV: ``+Δ, −Δ, +Δ`` with instants solved exactly on the damped model.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.synth.saccade.shapers import um_zv
    >>> p = qc.Plant.thesis()
    >>> tl = um_zv(p, 0, 2)
    >>> tl.deltas.tolist(), round(tl.end_time * 1e3, 2), qc.residual(p, tl).amplitude < 1e-12
    ([2, -2, 2], 23.76, True)
    >>> (tl.min_level, tl.max_level)   # the actuator's range (the levels are 2, 0, 2)
    (0, 16)
    """
    design = _move_plant(plant, start_level, target_level)
    move = target_level - start_level
    osc = Oscillator.of(design)
    problems = ProblemSet.empty()
    problems.add(osc, (move, -move, move), Structure("free", (0, 1, 2), (0.0, 0.0, 0.0)), 1e-9)
    batch = problems.batch(2 * math.pi)
    roots = [r for c in closure_cells(osc.kappa, batch) for r in refine(osc.kappa, batch, c)]
    root = min(roots, key=lambda r: r.t)
    times = [0.0, float(osc.time(root.theta)), float(osc.time(root.t))]
    return Timeline(times=times, deltas=[move, -move, move], initial_level=start_level,
                    min_level=design.min_level, max_level=design.max_level,
                    exposures=exposures, plant=design,
                    meta={"method": "um_zv", "pattern": [move, -move, move]})
