"""A scan is one LTI simulation, so its moves must pick one linear model (§3.2.2)."""

from __future__ import annotations

import pytest

import qcontrol as qc
from qcontrol.scenario import parse_scenario
from qcontrol.synth import get_method
from qcontrol.synth.base import ScanTask
from qcontrol.synth.scan import compose_scan, scan_plant

MIXED = """
version: 1
plant: {preset: thesis}
task: {kind: scan, levels: %s, exposure_s: 0.033, move_time_s: 0.1}
methods: [step, msdsvs]
"""


@pytest.mark.parametrize("levels", [[0, 2, 16], [16, 0, 3], [4, 0, 16, 15]])
def test_scenario_scan_mixing_small_and_large_moves_is_refused(levels):
    result = qc.run_scenario(parse_scenario(MIXED % levels))
    assert result.results and all(not r.success for r in result.results)
    assert all("different linear model" in r.error for r in result.results)


def test_scenario_scan_of_equal_models_still_runs():
    result = qc.run_scenario(parse_scenario(MIXED % [0, 4, 8, 12]))
    assert all(r.success for r in result.results)
    assert all(r.design_plant.natural_frequency_hz == 14.4 for r in result.results)


def test_compose_scan_and_scan_plant_refuse_mixed_models():
    task = ScanTask(levels=(0, 2, 16), exposure_s=0.033, move_time_s=0.1)
    with pytest.raises(ValueError, match=r"move 0 \(0->2\).*14.4 Hz.*2->16 \(16.1 Hz\)"):
        scan_plant(qc.Plant.thesis(), task)
    with pytest.raises(ValueError, match="different linear model"):
        compose_scan(get_method("step"), qc.Plant.thesis(), task, {})
    # a plant without the amplitude rule is one model for every move
    fixed = qc.Plant.thesis().for_move(0, 16)
    assert compose_scan(get_method("step"), fixed, task, {}).final_level == 16
