"""Registry entries of the saccade methods (used by scenarios, ``qcontrol compare``, CLI).

=========  ====================================================================
``msdsvs``  :func:`qcontrol.saccade` with every option (objective, levels, robust,
            minimum interval, cap, tick grid)
``um_zv``   unity-magnitude ZV ``+Δ −Δ +Δ`` (integer)
``zv``      continuous ZV shaper (reference only: non-integer amplitudes)
``zvd``     continuous ZVD shaper (reference only)
``settle_optimal``  MSDSVS's pattern, instants minimising the 2 % settling time on the
            evaluation model (all modes; CasADi/IPOPT, :mod:`.settle`)
``band_robust``  earliest last switch with the residual bounded over a frequency band,
            under a switch budget (CasADi/IPOPT, :mod:`.band`)
=========  ====================================================================
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from qcontrol.plant import Plant
from qcontrol.simulate import Command
from qcontrol.synth.base import Method, SaccadeTask
from qcontrol.synth.saccade.band import design_band_robust
from qcontrol.synth.saccade.design import design_saccade
from qcontrol.synth.saccade.options import BandRobustOptions, MsdsvsOptions, SettleOptions
from qcontrol.synth.saccade.settle import design_settle_saccade
from qcontrol.synth.saccade.shapers import um_zv, zv, zvd
from qcontrol.synth.saccade.ticks import round_to_ticks

__all__ = ["METHODS"]

def _design_msdsvs(plant: Plant, task: SaccadeTask, options: MsdsvsOptions) -> Command:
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
    tick = options.tick_s
    naive = tick is not None and options.tick_rounding == "naive"
    design_options = options.design_options()
    design = design_saccade(plant, task.start_level, task.target_level, exposures=task.exposures,
                            options=design_options.replace(tick_s=None) if naive else design_options)
    if not design.success:
        raise ValueError(design.message)
    return round_to_ticks(design.timeline, tick) if naive else design.timeline


def _design_settle(plant: Plant, task: SaccadeTask, options: SettleOptions,
                   evaluation_plant: Plant | None = None) -> Command:
    """``Method.design`` of ``settle_optimal``: the seed on ``plant``, the settling time
    minimised on ``evaluation_plant`` (the scenario's evaluation plant; default ``plant``).

    Examples
    --------
    >>> from qcontrol.synth import get_method
    >>> method = get_method("settle_optimal")
    >>> method.evaluation_aware, method.options[-2].name, method.options[-2].default
    (True, 'band', 0.02)
    """
    return design_settle_saccade(plant, task.start_level, task.target_level,
                                 evaluation_plant=evaluation_plant, exposures=task.exposures,
                                 options=options).timeline


def _design_band(plant: Plant, task: SaccadeTask, options: BandRobustOptions) -> Command:
    return design_band_robust(plant, task.start_level, task.target_level,
                              exposures=task.exposures, options=options).timeline


def _um_zv(plant: Plant, task: SaccadeTask, options: Mapping[str, Any]) -> Command:
    return um_zv(plant, task.start_level, task.target_level, task.exposures)


def _zv(plant: Plant, task: SaccadeTask, options: Mapping[str, Any]) -> Command:
    return zv(plant, task.start_level, task.target_level, task.exposures)


def _zvd(plant: Plant, task: SaccadeTask, options: Mapping[str, Any]) -> Command:
    return zvd(plant, task.start_level, task.target_level, task.exposures)


_SACCADE = frozenset({"saccade"})
_MODEL = "the move's plant (Plant.for_move), oscillatory mode only"
METHODS = (
    Method("msdsvs", "MSDSVS saccade: zero residual vibration, fewest switches or minimum "
           "time, optionally robust or on a tick grid (§3.1)", _SACCADE, _design_msdsvs,
           MsdsvsOptions, model=_MODEL),
    Method("settle_optimal", "MSDSVS's switch pattern with the instants that minimise the 2 % "
           "settling time on the evaluation model, lag mode included (CasADi/IPOPT)", _SACCADE,
           _design_settle, SettleOptions, evaluation_aware=True,
           model="seed: the design plant's oscillatory mode; instants: the evaluation plant, "
                 "all modes"),
    Method("band_robust", "earliest last switch whose residual stays under limit_pct over "
           "+-frequency_error of omega_n, at most max_switches toggles (CasADi/IPOPT)",
           _SACCADE, _design_band, BandRobustOptions,
           model="the move's plant, oscillatory mode over a sampled frequency band"),
    Method("um_zv", "unity-magnitude ZV shaper +D -D +D (integer, exact damped instants)",
           _SACCADE, _um_zv, model=_MODEL),
    Method("zv", "continuous ZV shaper (non-integer amplitudes)", _SACCADE, _zv,
           implementable=False, model=_MODEL),
    Method("zvd", "continuous ZVD shaper (non-integer amplitudes, robust to omega_n)",
           _SACCADE, _zvd, implementable=False, model=_MODEL),
)
