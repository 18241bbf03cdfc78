"""The registry entry ``pursuit`` (used by scenarios and ``qcontrol compare``)."""

from __future__ import annotations

from qcontrol.plant import Plant
from qcontrol.synth.base import Method, PursuitTask
from qcontrol.synth.pursuit.design import design_task
from qcontrol.synth.pursuit.options import PursuitOptions
from qcontrol.timeline import Timeline

__all__ = ["METHOD"]


def _design(plant: Plant, task: PursuitTask, options: PursuitOptions) -> Timeline:
    return design_task(plant, task, options).timeline


METHOD = Method(
    name="pursuit",
    summary="Algorithm 1 pulse-primitive tracking (eqs 45-61) + vibration-suppression tail "
            "(eqs 62-71)",
    tasks=frozenset({"pursuit"}),
    design=_design,
    options_type=PursuitOptions,
    model="the 2nd-order part (eq 43); eq 42 lag compensation for a 3rd-order plant",
)
