"""Registry entries of the saccade methods (used by scenarios, ``qcontrol compare``, CLI).

=========  ====================================================================
``msdsvs``  :func:`qcontrol.saccade` with every option (objective, levels, robust,
            minimum interval, cap, tick grid)
``um_zv``   unity-magnitude ZV ``+Δ −Δ +Δ`` (integer)
``zv``      continuous ZV shaper (reference only: non-integer amplitudes)
``zvd``     continuous ZVD shaper (reference only)
=========  ====================================================================
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from qcontrol.plant import Plant
from qcontrol.simulate import Command
from qcontrol.synth.base import Method, Option, SaccadeTask
from qcontrol.synth.saccade.design import design_saccade
from qcontrol.synth.saccade.patterns import LEVEL_MODES
from qcontrol.synth.saccade.request import OBJECTIVES, ROBUSTNESS
from qcontrol.synth.saccade.shapers import um_zv, zv, zvd
from qcontrol.synth.saccade.ticks import round_to_ticks

__all__ = ["METHODS", "design_msdsvs"]

_OPTIONS = (
    Option("objective", str, "min_switches", "fewest toggles then earliest last switch, or "
           "the reverse", choices=OBJECTIVES),
    Option("levels", str, "bounded", "running level within [p0, p1] (eq 47), the plant's "
           "range, or +-units (antagonistic pair)", choices=LEVEL_MODES),
    Option("robust", str, "none", "zvd: also zero d(residual)/d(omega_n)", choices=ROBUSTNESS),
    Option("min_interval_s", float, 0.0, "smallest time between switches (s)", minimum=0.0),
    Option("max_units_per_instant", int, None, "cap on units switched at one instant",
           minimum=1, optional=True),
    Option("tick_s", float, None, "controller tick (s): design on the grid k*tick",
           minimum=1e-9, optional=True),
    Option("tick_rounding", str, "aware", "aware: design on the tick grid; naive: round the "
           "continuous design (for comparison)", choices=("aware", "naive")),
    Option("tolerance", float, 1e-6, "largest residual vibration accepted (levels)",
           minimum=1e-15),
    Option("horizon_s", float, None, "latest last switch searched (s)", minimum=1e-6,
           optional=True),
    Option("max_switches", int, None, "largest number of unit toggles searched", minimum=1,
           optional=True),
)


def design_msdsvs(plant: Plant, task: SaccadeTask, options: Mapping[str, Any]) -> Command:
    """``Method.design`` of ``msdsvs``: :func:`qcontrol.design_saccade` with the options.

    Raises ``ValueError`` with the design's message when no command exists.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.synth import get_method
    >>> from qcontrol.synth.base import SaccadeTask
    >>> tl = get_method("msdsvs")(qc.Plant.thesis(), SaccadeTask(0, 4), objective="min_time")
    >>> tl.deltas.tolist()
    [4, -4, 4]
    """
    tick = options.get("tick_s")
    naive = tick is not None and options.get("tick_rounding", "aware") == "naive"
    design = design_saccade(
        plant, task.start_level, task.target_level,
        objective=options.get("objective", "min_switches"),
        levels=options.get("levels", "bounded"),
        robust=options.get("robust", "none"),
        min_interval_s=options.get("min_interval_s", 0.0),
        max_units_per_instant=options.get("max_units_per_instant"),
        tick_s=None if naive else tick,
        tolerance=options.get("tolerance", 1e-6),
        horizon_s=options.get("horizon_s"),
        max_switches=options.get("max_switches"),
        exposures=task.exposures,
    )
    if not design.success:
        raise ValueError(design.message)
    return round_to_ticks(design.timeline, tick) if naive else design.timeline


def _um_zv(plant: Plant, task: SaccadeTask, options: Mapping[str, Any]) -> Command:
    return um_zv(plant, task.start_level, task.target_level, task.exposures)


def _zv(plant: Plant, task: SaccadeTask, options: Mapping[str, Any]) -> Command:
    return zv(plant, task.start_level, task.target_level, task.exposures)


def _zvd(plant: Plant, task: SaccadeTask, options: Mapping[str, Any]) -> Command:
    return zvd(plant, task.start_level, task.target_level, task.exposures)


_SACCADE = frozenset({"saccade"})
_MODEL = "the move's plant (for_move), oscillatory mode only"
METHODS = (
    Method("msdsvs", "MSDSVS saccade: zero residual vibration, fewest switches or minimum "
           "time, optionally robust or on a tick grid (§3.1)", _SACCADE, design_msdsvs,
           _OPTIONS, model=_MODEL),
    Method("um_zv", "unity-magnitude ZV shaper +D -D +D (integer, exact damped instants)",
           _SACCADE, _um_zv, model=_MODEL),
    Method("zv", "continuous ZV shaper (non-integer amplitudes)", _SACCADE, _zv,
           implementable=False, model=_MODEL),
    Method("zvd", "continuous ZVD shaper (non-integer amplitudes, robust to omega_n)",
           _SACCADE, _zvd, implementable=False, model=_MODEL),
)
