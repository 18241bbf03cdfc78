"""No designed command leaves the plant's declared level range (issue 9, item 3)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import qcontrol as qc
from qcontrol.scenario import parse_scenario
from qcontrol.synth import get_method
from qcontrol.synth.base import SaccadeTask
from qcontrol.synth.saccade.patterns import pair_range

TWELVE = qc.Plant.thesis().replace(max_level=12)


def running(tl: qc.Timeline) -> np.ndarray:
    return np.concatenate(([tl.initial_level], tl.levels))


def test_pair_follows_the_plants_max_level():
    tl = qc.saccade(TWELVE, 0, 12, objective="min_time", levels="pair")
    assert running(tl).max() <= 12 and running(tl).min() >= -12
    assert (tl.min_level, tl.max_level) == (-12, 12)
    assert tl.levels.tolist() == [12, -12, 12]  # bang-bang between the pair's ends


def test_pair_range_comes_from_the_plant():
    assert pair_range(qc.Plant.thesis()) == (-16, 16)
    assert pair_range(TWELVE) == (-12, 12)
    declared = qc.Plant.thesis(pair=True).replace(min_level=-8, max_level=10)
    assert pair_range(declared) == (-8, 10)
    tl = qc.saccade(declared, 0, 10, objective="min_time", levels="pair")
    assert running(tl).min() >= -8 and running(tl).max() <= 10
    with pytest.raises(ValueError, match=r"target_level=-9 is outside the antagonistic pair's "
                                         r"level range \[-8, 10\]"):
        qc.saccade(declared, 0, -9, levels="pair")


def test_scenario_pair_on_a_twelve_level_plant():
    scenario = parse_scenario("""
version: 1
plant: {preset: thesis, max_level: 12}
task: {kind: saccade, start_level: 0, target_level: 12}
methods: [{name: msdsvs, objective: min_time, levels: pair}]
""")
    (result,) = qc.run_scenario(scenario).results
    assert result.success
    assert running(result.command).max() <= 12 and running(result.command).min() >= -12


SACCADE_METHODS = [("step", {}), ("um_zv", {})] + [
    ("msdsvs", {"objective": objective, "levels": levels})
    for objective in ("min_switches", "min_time") for levels in ("bounded", "actuator", "pair")]


@pytest.mark.parametrize("plant", [TWELVE, qc.Plant.thesis(pair=True).replace(min_level=-5),
                                   qc.Plant.thesis(order=3).replace(max_level=9)],
                         ids=["0..12", "-5..16", "3rd 0..9"])
@pytest.mark.parametrize(("name", "given"), SACCADE_METHODS,
                         ids=[f"{n}-{'-'.join(g.values())}" for n, g in SACCADE_METHODS])
def test_every_saccade_design_path_stays_in_the_declared_range(plant, name, given):
    method = get_method(name)
    options = method.resolve_options(given, where="test")
    lo, hi = pair_range(plant) if given.get("levels") == "pair" else (plant.min_level,
                                                                      plant.max_level)
    for start, target in [(plant.min_level, plant.max_level), (plant.max_level, plant.min_level),
                          (0, plant.max_level), (plant.max_level, 1), (2, 3)]:
        tl = method.design(plant.for_move(start, target), SaccadeTask(start, target), options)
        assert lo <= running(tl).min() and running(tl).max() <= hi, (start, target, tl.levels)
        assert lo <= tl.min_level and tl.max_level <= hi


@pytest.mark.parametrize("design", [qc.pursuit, qc.pwm_open_loop, qc.pwm_lqr],
                         ids=["pursuit", "pwm_open_loop", "pwm_lqr"])
@pytest.mark.parametrize("settle_level", ["target", "nearest"])
def test_pursuit_paths_stay_in_the_declared_range_at_its_ends(design, settle_level):
    plant = TWELVE
    pulses = {} if design is qc.pwm_lqr else {"pulses": 20}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for shape in ("ramp", "half_triangle"):
            for start, target in [(11, 12), (12, 11), (0, 1), (1, 0)]:
                tl = design(plant, shape, duration_s=0.3, start_level=start, target_level=target,
                            settle_level=settle_level, **pulses)
                assert 0 <= running(tl).min() and running(tl).max() <= 12
                assert 0 <= tl.min_level and tl.max_level <= 12
