"""Scans composed from saccades: one designed move per pair of consecutive levels."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from qcontrol.plant import Plant
from qcontrol.synth.base import Method, SaccadeTask, ScanTask
from qcontrol.timeline import Timeline

__all__ = ["scan_plant", "compose_scan"]


def scan_plant(plant: Plant, task: ScanTask) -> Plant:
    """The single linear plant a scan is simulated on: the one its largest move picks.

    Superposition needs one LTI model, so every move of the scan must pick the same one
    under the amplitude rule of §3.2.2 (:meth:`Plant.for_move`); a scan mixing small and
    large moves is refused with ``ValueError``.  Give the plant *with* its amplitude rule
    (the scenario's plant, not a model already chosen for one move), or the check
    compares a model with itself.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.synth.base import ScanTask
    >>> scan_plant(qc.Plant.thesis(), ScanTask((0, 16, 0), 0.033, 0.06)).natural_frequency_hz
    16.1
    >>> scan_plant(qc.Plant.thesis(), ScanTask((0, 2, 16), 0.033, 0.06))  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: scan move 0 (0->2) picks a different linear model (14.4 Hz) than the largest...
    """
    pairs = list(zip(task.levels, task.levels[1:], strict=False))
    largest = max(pairs, key=lambda pair: abs(pair[1] - pair[0]))
    model = plant.for_move(*largest)
    for j, (start, target) in enumerate(pairs):
        picked = plant.for_move(start, target)
        if picked != model:
            raise ValueError(
                f"scan move {j} ({start}->{target}) picks a different linear model "
                f"({picked.natural_frequency_hz:g} Hz) than the largest move "
                f"{largest[0]}->{largest[1]} ({model.natural_frequency_hz:g} Hz) under the "
                f"amplitude-dependent frequency (§3.2.2); split the scan into scans of small "
                f"and of large moves"
            )
    return model


def compose_scan(
    method: Method, plant: Plant, task: ScanTask, options: Mapping[str, Any]
) -> Timeline:
    """Design each move with ``method`` and place it at its slot of the scan timeline.

    Raises ``ValueError`` if a move's command outlasts ``move_time_s`` (it would collide
    with the next exposure) or if moves would need different linear models
    (:func:`scan_plant`: pass the plant with its amplitude rule).

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.synth import get_method
    >>> from qcontrol.synth.base import ScanTask
    >>> from qcontrol.synth.scan import compose_scan
    >>> task = ScanTask(levels=(0, 4, 8), exposure_s=0.033, move_time_s=0.06)
    >>> tl = compose_scan(get_method("step"), qc.Plant.thesis(), task, {})
    >>> tl.times.tolist(), len(tl.exposures)
    ([0.033, 0.126], 3)
    """
    resolved = method.resolve_options(options, where=method.name)  # a mapping or an options object
    model = scan_plant(plant, task)
    timeline = Timeline.step(task.levels[0], task.levels[0], min_level=model.min_level,
                             max_level=model.max_level)
    for j, (start, target) in enumerate(zip(task.levels, task.levels[1:], strict=False)):
        move = method.design(model, SaccadeTask(start, target), resolved)
        if move.times.size and move.end_time - move.start_time > task.move_time_s:
            raise ValueError(
                f"scan move {j} ({start}->{target}): the {method.name} command lasts "
                f"{(move.end_time - move.start_time) * 1e3:.2f} ms, longer than "
                f"move_time_s = {task.move_time_s * 1e3:g} ms"
            )
        shifted = move.shifted(task.move_starts[j]).replace(exposures=())
        timeline = timeline.then(shifted)
    return timeline.replace(
        exposures=task.exposures,
        plant=model,
        meta={"method": method.name, "task": "scan"},
    )
