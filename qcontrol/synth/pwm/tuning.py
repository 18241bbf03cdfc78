"""The PWM-LQR weight rule, reproducible: :func:`lqr_weight_sweep` over :data:`WEIGHT_GRID`
(``python benchmarks/bench_pursuit.py --lqr-weights`` prints it)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from qcontrol.metrics import rms_error
from qcontrol.plant import Plant
from qcontrol.synth.base import PursuitTask
from qcontrol.synth.pwm.lqr import LQR_METHOD
from qcontrol.synth.pwm.options import WEIGHT_GRID

__all__ = ["WeightSweep", "lqr_weight_sweep"]


@dataclass(frozen=True)
class WeightSweep:
    """RMS error and switch count of :func:`qcontrol.pwm_lqr` per ``weight_position``.

    Attributes
    ----------
    weights : tuple of float
        The grid.
    rms_deg : tuple of float
        RMS error over the task's window on the plant (degrees), per weight.
    switches : tuple of int
        ``Timeline.n_switches`` per weight.

    Examples
    --------
    >>> from qcontrol.synth.pwm import WeightSweep
    >>> sweep = WeightSweep(weights=(1e2, 1e3, 1e4), rms_deg=(0.05, 0.03, 0.04), switches=(40, 52, 61))
    >>> sweep.best
    1000.0
    """

    weights: tuple[float, ...]
    rms_deg: tuple[float, ...]
    switches: tuple[int, ...]

    @property
    def best(self) -> float:
        """The weight with the smallest RMS error (the first one on a tie)."""
        return self.weights[int(np.argmin(self.rms_deg))]


def lqr_weight_sweep(plant: Plant, task: PursuitTask,
                     weights: tuple[float, ...] = WEIGHT_GRID, **options: Any) -> WeightSweep:
    """Run :func:`qcontrol.pwm_lqr` for every ``weight_position`` of ``weights`` on ``task``.

    The documented default :data:`DEFAULT_WEIGHT_POSITION` is the weight of
    :data:`WEIGHT_GRID` with the smallest mean of ``rms_deg`` over the sweeps of the four
    Table 13 tasks (``scenarios/table13_test*.yaml``, 3rd-order plant);
    ``python benchmarks/bench_pursuit.py --lqr-weights`` prints them and the Fig 73 ramp.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.synth.pursuit import make_task
    >>> from qcontrol.synth.pwm import lqr_weight_sweep
    >>> p = qc.Plant.thesis()
    >>> sweep = lqr_weight_sweep(p, make_task(p, "ramp", duration_s=0.229), (1e2, 1e4))
    >>> len(sweep.rms_deg), sweep.best in (1e2, 1e4)
    (2, True)
    """
    start_angle = float(plant.angle_of_level(task.start_level))
    window = (task.window.start, task.window.end)
    rms: list[float] = []
    switches: list[int] = []
    for weight in weights:
        command = LQR_METHOD(plant, task, weight_position=weight, **options)
        rms.append(float(rms_error(plant, command, lambda t: start_angle + task.profile(t),
                                   window)))
        switches.append(int(command.n_switches))
    return WeightSweep(tuple(float(w) for w in weights), tuple(rms), tuple(switches))
