"""One concept, one implementation; one idea per file; consistent API (issue 8, findings 4-6).

Each test fails on the code before issue 8 (46319b7): the concepts below existed twice
(tick quantization, per-unit bookkeeping, the oscillatory mode, rows -> Timeline, the
validation of exposures and metadata), five files held two ideas each, and the API mixed
unit-less and unit-suffixed names.
"""

from __future__ import annotations

import ast
import inspect
import warnings
from pathlib import Path

import numpy as np
import pytest

import qcontrol as qc
from qcontrol.export import build_table, quantize_timeline
from qcontrol.export.table import SwitchingTable
from qcontrol.hardware.emulator import simulate_executed
from qcontrol.synth.saccade.ticks import round_to_ticks

ROOT = Path(__file__).resolve().parents[1]
PLANT = qc.Plant.thesis()


def _source(relative: str) -> ast.Module:
    return ast.parse((ROOT / relative).read_text(encoding="utf-8"))


# ---------------------------------------------------------------- finding 4: one of each
def test_tick_quantization_is_one_function_with_an_explicit_collision_rule():
    close = qc.Timeline(times=[0.0, 0.0004, 0.0101], deltas=[2, 1, -1], plant=PLANT)
    with pytest.raises(ValueError, match="tick collision"):
        quantize_timeline(close, 1e-3)  # an export never changes the command
    merged = quantize_timeline(close, 1e-3, coinciding="merge")
    assert merged.deltas.tolist() == [3, -1] and merged.times.tolist() == [0.0, 0.01]
    naive = round_to_ticks(close, 1e-3)  # the saccade study rounds with the same function
    assert naive.deltas.tolist() == merged.deltas.tolist()
    np.testing.assert_array_equal(naive.times, merged.times)


def test_unit_bookkeeping_is_the_allocation_the_export_uses():
    tl = qc.pursuit(qc.Plant.thesis(order=3), "ramp", duration_s=0.36, pulses=20,
                    min_on_time_s=0.0009)
    for policy in ("fixed", "fifo", "least_used"):
        table = build_table(tl, policy=policy, min_interval_s=None)
        from_table: dict[tuple[int, int], list[float]] = {}
        for t, side, unit in zip(table.time_s.tolist(), table.actuator.tolist(), table.unit.tolist(),
                                 strict=True):
            from_table.setdefault((side, unit), []).append(t)
        got = tl.unit_switch_times(policy)
        assert got.keys() == from_table.keys()
        for key, times in got.items():  # the table's instants are the tick-snapped ones
            np.testing.assert_allclose(times, from_table[key], atol=table.tick_s / 2)
    fixed = qc.metrics.max_unit_switching_rate(tl, "fixed")
    fifo = qc.metrics.max_unit_switching_rate(tl, "fifo")
    assert fifo <= 1 / 0.0009 + 1e-6 < fixed  # the rate under the allocation the export would use


def test_the_oscillatory_mode_is_picked_out_in_one_place():
    readers = []
    for path in sorted((ROOT / "qcontrol").rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Attribute) and node.attr == "oscillatory":
                readers.append(str(path.relative_to(ROOT)))
    assert set(readers) <= {"qcontrol/plant.py", "qcontrol/simulate.py"}, readers


def test_executed_rows_become_a_timeline_the_way_a_table_does():
    tl = qc.saccade(PLANT, 0, 4)
    table = build_table(tl, tick_s=1e-5)
    rows = list(zip(table.tick.tolist(), table.actuator.tolist(), table.unit.tolist(),
                    table.state.tolist(), table.level.tolist(), strict=True))
    report = simulate_executed(PLANT, rows, tick_s=table.tick_s, initial_level=0)
    assert report["end_time_s"] == table.to_timeline().end_time
    assert report["residual_levels"] == pytest.approx(qc.residual(PLANT, table.to_timeline()).amplitude)


def test_tables_validate_exposures_and_metadata_with_the_timelines_rules():
    table = build_table(qc.Timeline(times=[0.0], deltas=[1]))
    with pytest.raises(ValueError, match=r"exposures\[1\] starting at 0.01 s overlaps"):
        SwitchingTable(**{**_fields(table), "exposures": [(0.0, 0.02), (0.01, 0.03)]})
    with pytest.raises(ValueError, match="timeline_meta.bad=nan is not finite"):
        SwitchingTable(**{**_fields(table), "timeline_meta": {"bad": float("nan")}})
    tree = _source("qcontrol/export/table.py")
    built = [n for n in ast.walk(tree) if isinstance(n, ast.Call) and getattr(n.func, "id", "") == "Timeline"]
    assert not built, "SwitchingTable builds throw-away Timelines again"


def _fields(table: SwitchingTable) -> dict:
    names = inspect.signature(SwitchingTable).parameters
    return {name: getattr(table, name) for name in names}


# ---------------------------------------------------------------- finding 5: one idea per file
def test_the_table_value_object_holds_no_wire_format():
    structs = [n for n in ast.walk(_source("qcontrol/export/table.py"))
               if isinstance(n, ast.Attribute) and n.attr == "Struct"]
    assert not structs
    device_imports = {n.module for n in ast.walk(_source("qcontrol/hardware/device.py"))
                      if isinstance(n, ast.ImportFrom)}
    assert "qcontrol.export.wire" in device_imports and "qcontrol.export.table" not in device_imports


@pytest.mark.parametrize("face", ["qcontrol/synth/pursuit/__init__.py", "qcontrol/synth/pwm/__init__.py"])
def test_package_faces_hold_no_design_logic(face):
    definitions = [n.name for n in _source(face).body if isinstance(n, (ast.FunctionDef, ast.ClassDef))]
    assert not definitions, f"{face} defines {definitions}"


@pytest.mark.parametrize(("module", "foreign"), [
    ("qcontrol/synth/pursuit/tracking.py", {"constrained_sides", "on_durations", "on_side"}),
    ("qcontrol/allocation.py", {"interval_conflict", "policies_meeting_interval"}),
    ("qcontrol/synth/pwm/lqr.py", {"lqr_weight_sweep", "pwm_open_loop"}),
])
def test_split_modules_keep_to_their_idea(module, foreign):
    defined = {n.name for n in _source(module).body if isinstance(n, (ast.FunctionDef, ast.ClassDef))}
    assert not defined & foreign


# ---------------------------------------------------------------- finding 6: API consistency
def test_internals_left_the_top_namespace_with_a_warning():
    for name in ("modal_states", "level_response", "Command", "Mode"):
        assert name not in qc.__all__
        with pytest.warns(DeprecationWarning, match=f"qcontrol.{name} is deprecated"):
            getattr(qc, name)
    with pytest.raises(AttributeError):
        qc.no_such_name  # noqa: B018


def test_durations_carry_their_unit_and_old_names_warn():
    for function in (qc.pursuit, qc.design_pursuit, qc.pwm_open_loop, qc.pwm_lqr):
        assert "duration_s" in inspect.signature(function).parameters
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        qc.pwm_open_loop(PLANT, "ramp", duration=0.2, pulses=4)
    assert [w.category for w in caught] == [DeprecationWarning]


def test_user_functions_have_no_baked_in_example_move():
    for function in (qc.saccade, qc.design_saccade):
        parameters = inspect.signature(function).parameters
        assert parameters["start_level"].default is inspect.Parameter.empty
        assert parameters["target_level"].default is inspect.Parameter.empty


def test_pursuit_has_a_design_result_like_saccades():
    design = qc.design_pursuit(qc.Plant.thesis(order=3), "half_sine", duration_s=0.407, pulses=20)
    assert isinstance(design, qc.PursuitDesign)
    assert design.timeline == qc.pursuit(qc.Plant.thesis(order=3), "half_sine", duration_s=0.407, pulses=20)
    assert design.tail.n_switches == design.timeline.meta["tail_switches"]
    assert design.pulses == 20 and design.lag_compensation is True
