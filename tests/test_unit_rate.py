"""The unit-rate column is labelled by the allocation, and the export's wear-levelling one is
reported too (issue 9, item 18)."""

from __future__ import annotations

import warnings

import pytest

import qcontrol as qc
from qcontrol.cli import main
from qcontrol.export.table import build_table
from qcontrol.scenario import parse_scenario

PLANT = qc.Plant.thesis(order=3)


@pytest.fixture(scope="module")
def on_time_ramp():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return qc.pursuit(PLANT, "ramp", duration_s=0.36, start_level=0, target_level=1,
                          pulses=20, min_on_time_s=0.0009)


def test_the_fifo_column_shows_the_rate_a_fifo_export_meets(on_time_ramp):
    result = qc.run_scenario(parse_scenario("""
version: 1
plant: {preset: thesis_third_order}
task: {kind: pursuit, duration_s: 0.36, profile: {shape: ramp}, pulses: 20}
methods: [{name: pursuit, min_on_time_s: 0.0009}]
"""))
    header, row = result.rows()
    fixed = float(row[header.index("max unit rate, fixed [Hz]")])
    fifo = float(row[header.index("max unit rate, fifo [Hz]")])
    # the export with fifo accepts the 0.9 ms minimum interval: its own check, independent
    table = build_table(on_time_ramp, tick_s=1e-5, policy="fifo", min_interval_s=0.0009)
    assert table.n_rows == on_time_ramp.n_switches
    assert fifo <= 1 / 0.0009 + 1e-6 < fixed  # the fixed order alone reads thousands of Hz
    with pytest.raises(ValueError):
        build_table(on_time_ramp, tick_s=1e-5, policy="fixed", min_interval_s=0.0009)


def test_simulate_prints_both_allocations(tmp_path, capsys, on_time_ramp):
    path = tmp_path / "ramp.json"
    path.write_text(on_time_ramp.to_json(), encoding="utf-8")
    assert main(["simulate", str(path)]) == 0
    line = [x for x in capsys.readouterr().out.splitlines() if "unit switching rate" in x][0]
    assert "(fixed allocation)" in line and "(fifo allocation)" in line
