"""The unshaped step: all units switched at once (the thesis's baseline, Figs 7b, 9)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from qcontrol.plant import Plant
from qcontrol.synth.base import Method, SaccadeTask
from qcontrol.timeline import Timeline

__all__ = ["METHOD", "step"]


def step(plant: Plant, task: SaccadeTask, options: Mapping[str, Any]) -> Timeline:
    """Switch ``target − start`` units at t = 0.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.synth.step import step
    >>> from qcontrol.synth.base import SaccadeTask
    >>> step(qc.Plant.thesis(), SaccadeTask(2, 6), {}).deltas.tolist()
    [4]
    """
    return Timeline.step(
        task.start_level,
        task.target_level,
        min_level=plant.min_level,
        max_level=plant.max_level,
        exposures=task.exposures,
        plant=plant,
        meta={"method": "step"},
    )


METHOD = Method(
    name="step",
    summary="unshaped step: every unit switched at t = 0 (baseline)",
    tasks=frozenset({"saccade"}),
    design=step,
)
