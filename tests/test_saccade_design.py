"""``qc.saccade`` / ``qc.design_saccade``: results, bounds, errors, models, scenarios, CLI."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import qcontrol as qc
from qcontrol.cli import main
from qcontrol.scenario import load_scenario, run_scenario, shipped_scenarios
from qcontrol.synth import get_method
from qcontrol.synth.base import SaccadeTask

PLANT = qc.Plant.thesis()


def superposed_levels(plant, timeline, t):
    """Σ Aᵢ h(t − tᵢ) with the plant's unit-step response (independent of the modal code)."""
    out = np.full_like(t, float(timeline.initial_level))
    for ti, a in zip(timeline.times, timeline.deltas, strict=True):
        out += a * plant.step_response(t - ti)
    return out


# ---------------------------------------------------------------------- basic results
def test_thesis_move_is_zero_vibration_and_carries_its_design():
    tl = qc.saccade(PLANT, start_level=0, target_level=4)
    assert tl.deltas.tolist() == [2, 1, 1]
    assert tl.plant == PLANT.for_move(0, 4)
    assert tl.meta["objective"] == "min_switches" and tl.meta["levels"] == "bounded"
    assert tl.meta["optimality"] == "proven"
    assert "fewest switches" in tl.meta["certificate"]
    assert tl.meta["search"]["level_bounds"] == (0, 4)
    # after the last switch the response sits exactly at the target (superposition of eq 6)
    t = tl.end_time + np.linspace(0.0, 0.3, 200)
    assert np.max(np.abs(superposed_levels(tl.plant, tl, t) - 4)) < 1e-9


def test_large_moves_use_the_large_stroke_frequency():
    tl = qc.saccade(PLANT, 0, 16)
    assert tl.plant.natural_frequency_hz == 16.1
    assert qc.residual(tl.plant, tl).amplitude < 1e-12
    assert qc.residual(PLANT.replace(large_stroke_frequency_hz=None), tl).amplitude > 0.1


def test_downward_moves_mirror_upward_ones():
    up = qc.saccade(PLANT, 2, 7)
    down = qc.saccade(PLANT, 7, 2)
    assert down.deltas.tolist() == [-a for a in up.deltas.tolist()]
    np.testing.assert_allclose(down.times, up.times, atol=1e-12)


def test_zero_move_gives_an_empty_command():
    design = qc.design_saccade(PLANT, 5, 5)
    assert design.success and design.timeline.n_events == 0


@settings(max_examples=25, deadline=None)
@given(start=st.integers(0, 16), target=st.integers(0, 16),
       objective=st.sampled_from(["min_switches", "min_time"]),
       levels=st.sampled_from(["bounded", "actuator", "pair"]))
def test_every_design_meets_its_contract(start, target, objective, levels):
    design = qc.design_saccade(PLANT, start, target, objective=objective, levels=levels)
    assert design.success, design.message
    tl = design.timeline
    lo, hi = {"bounded": (min(start, target), max(start, target)), "actuator": (0, 16),
              "pair": (-16, 16)}[levels]
    running = np.concatenate(([start], tl.levels))
    assert running.min() >= lo and running.max() <= hi  # eq 47 / actuator / pair range
    assert tl.final_level == target
    if tl.n_events:
        assert tl.times[0] == 0.0 and np.all(np.diff(tl.times) > 0)
        assert qc.residual(tl.plant, tl).amplitude <= 1e-9
        assert tl.meta["optimality"] == "proven"


# ---------------------------------------------------------------------- acceptance sweep
def test_sweep_targets_of_the_issue():
    result = run_scenario(load_scenario(shipped_scenarios()["saccade_sweep"]))
    assert result.success
    for n in range(1, 17):
        case = f"0->{n}"
        step = result.get(case, "step").metrics
        assert step["settling_time_ms"] > 190  # the step rings for ~200 ms
        for label in ("min_switches bounded", "min_switches actuator", "min_time bounded",
                      "min_time actuator", "min_time pair"):
            values = result.get(case, label).metrics
            assert values["residual_vibration"] <= 1e-6
        assert result.get(case, "min_switches bounded").metrics["settling_time_ms"] <= 40.0
        assert result.get(case, "min_time actuator").metrics["settling_time_ms"] <= 25.0
        fewest = result.get(case, "min_switches bounded").metrics["n_switches"]
        assert fewest == (n if n > 2 else n + 2)  # Σ|A| >= |Δ|; Δ = 1, 2 need two more


def test_fig6_7_frames_vibration_suppression_is_still_earlier_than_the_step():
    result = run_scenario(load_scenario(shipped_scenarios()["saccade_fig6_7"]))
    for case in ("0->4", "0->8"):
        step = result.get(case, "step").metrics["first_still_frame"]
        shaped = result.get(case, "MSDSVS bounded").metrics["first_still_frame"]
        assert shaped < step


# ---------------------------------------------------------------------- third order
def test_third_order_plant_nulls_its_own_oscillation():
    p3 = qc.Plant.thesis(order=3)
    tl = qc.saccade(p3, 0, 6)
    res = qc.residual(p3, tl)
    assert res.amplitude < 1e-12
    # after the last switch only the lag creep e^{-t/τ} remains (eq 41)
    t = tl.end_time + np.linspace(0.0, 0.2, 300)
    creep = res.lag_amplitude * np.exp(-(t - tl.end_time) / p3.time_constant_s)
    np.testing.assert_allclose(superposed_levels(p3, tl, t) - 6, creep, atol=1e-9)
    assert tl.meta["lag_residual_levels"] == pytest.approx(res.lag_amplitude)
    # the oscillatory condition is that of the complex pair: same command as the 2nd-order part
    assert qc.saccade(p3.second_order_part(), 0, 6).times.tolist() == pytest.approx(
        tl.times.tolist(), abs=1e-12)


def test_second_order_design_on_the_third_order_plant_rings():
    tl = qc.saccade(PLANT, 0, 4)
    mismatch = qc.residual(qc.Plant.thesis(order=3), tl)
    assert mismatch.relative > 0.1  # 14.4 Hz design on the 11.4 Hz plant


# ---------------------------------------------------------------------- constraints
def test_min_interval_and_cap_are_respected():
    design = qc.design_saccade(PLANT, 0, 4, objective="min_time", levels="actuator",
                               min_interval_s=0.005, max_units_per_instant=10)
    tl = design.timeline
    assert np.min(np.diff(tl.times)) >= 0.005 - 1e-12
    assert np.max(np.abs(tl.deltas)) <= 10
    assert qc.residual(tl.plant, tl).amplitude < 1e-9
    assert design.optimality == "best_found"
    free = qc.saccade(PLANT, 0, 4, objective="min_time", levels="actuator")
    assert tl.end_time >= free.end_time  # the unconstrained optimum is a lower bound
    assert "lower bound" in design.certificate


def test_a_binding_cap_changes_the_command_and_the_claim():
    free = qc.saccade(PLANT, 0, 6)
    assert free.deltas.tolist() == [3, 1, 2]
    capped = qc.design_saccade(PLANT, 0, 6, max_units_per_instant=2)
    assert max(abs(capped.timeline.deltas)) <= 2
    assert capped.timeline.end_time > free.end_time
    assert capped.optimality == "best_found" and "cap" in capped.certificate
    assert qc.residual(capped.timeline.plant, capped.timeline).amplitude < 1e-9


@pytest.mark.parametrize(("target", "options", "reviewer_end_ms"), [
    (2, {}, 28.17), (4, {}, 43.41), (2, {"levels": "actuator"}, 28.17),
    pytest.param(2, {"levels": "actuator", "objective": "min_time"}, 28.17, marks=pytest.mark.slow),
])
def test_a_cap_alone_serves_moves_that_exist(target, options, reviewer_end_ms):
    """Defect 1: with max_units_per_instant=1 and no interval these failed although valid
    commands exist (the reviewer's, e.g. (1, 1, -1, 1) at 0 / 0.1 / 10.69 / 28.17 ms)."""
    design = qc.design_saccade(PLANT, 0, target, max_units_per_instant=1, **options)
    assert design.success, design.message
    tl = design.timeline
    assert np.max(np.abs(tl.deltas)) <= 1
    assert qc.residual(tl.plant, tl).amplitude < 1e-9
    assert 1e3 * tl.end_time <= reviewer_end_ms + 0.01
    assert design.optimality == "best_found"  # the infimum (merged switches) is not attained
    assert "not attained" in design.certificate
    assert design.search["complete"] is False
    # adding a constraint can only cost time: the driver interval gives a later command
    slower = qc.design_saccade(PLANT, 0, target, max_units_per_instant=1, min_interval_s=0.9e-3,
                               **options)
    assert slower.timeline.end_time >= tl.end_time - 1e-12


def test_near_merge_commands_approach_the_unattained_infimum():
    """The cap-1 command for 0 -> 2 is the uncapped (2, -1, 1) optimum with its 2 split
    0.1 ms apart: its last switch is later, but by less than the spacing."""
    free = qc.saccade(PLANT, 0, 2)
    capped = qc.saccade(PLANT, 0, 2, max_units_per_instant=1)
    assert free.deltas.tolist() == [2, -1, 1] and capped.deltas.tolist() == [1, 1, -1, 1]
    assert capped.times[1] == pytest.approx(1e-4, abs=1e-12)  # MERGE_SPACING_S
    assert 0 < capped.end_time - free.end_time < 1e-4


def test_cap_completeness_is_claimed_only_when_no_merge_can_break_it():
    """Defect 1: ``complete_for(4)`` was True with a cap of 1 (merges of 4-event patterns)."""
    from qcontrol.synth.saccade.search import SearchLimits

    capped = SearchLimits(0, 4, 1, 0.0, 2 * math.pi, 10, merge_spacing=0.01)
    assert not capped.complete_for(4) and "not attained" in capped.incomplete_note()
    assert SearchLimits(0, 4, 8, 0.0, 2 * math.pi, 10).complete_for(10)  # 8 >= 10 - 2
    assert not SearchLimits(0, 4, 7, 0.0, 2 * math.pi, 10).complete_for(10)
    # a slack cap keeps the proof: the unconstrained optimum meets it
    assert qc.design_saccade(PLANT, 0, 4, max_units_per_instant=8).optimality == "proven"


@pytest.mark.slow
def test_incomplete_min_time_failure_says_in_the_searched_space():
    """Defect 5: the min_time fallback claimed non-existence after an incomplete search."""
    design = qc.design_saccade(PLANT, 0, 2, objective="min_time", levels="actuator",
                               max_units_per_instant=1, horizon_s=0.017)
    assert not design.success and design.search["complete"] is False
    assert "in the searched space (" in design.message
    assert "(16.439 ms) is a lower bound" in design.message
    # below the unconstrained optimum (16.44 ms) non-existence is proven, and said so
    early = qc.design_saccade(PLANT, 0, 2, objective="min_time", levels="actuator",
                              max_units_per_instant=1, horizon_s=0.012)
    assert not early.success and "(integer or not)" in early.message
    assert "a proven lower bound" in early.message


def test_min_time_certificate_does_not_claim_sufficiency():
    """Defect 8: Pontryagin's principle is used as a necessary condition only."""
    from qcontrol.synth.saccade import time_optimal

    tl = qc.saccade(PLANT, 0, 4, objective="min_time", levels="actuator")
    assert "necessary condition" in tl.meta["certificate"]
    assert "sufficient" not in tl.meta["certificate"]
    assert "necessary and sufficient" not in (time_optimal.__doc__ or "")


def test_options_use_the_seconds_suffix():
    """Defect 9: tick_s / min_interval_s / horizon_s like the scenarios and qc.pursuit."""
    tl = qc.saccade(PLANT, 0, 4, min_interval_s=0.9e-3, horizon_s=0.05)
    assert tl.meta["search"]["min_interval_ms"] == pytest.approx(0.9)
    assert tl.meta["search"]["horizon_ms"] == pytest.approx(50.0)
    with pytest.raises(TypeError):
        qc.saccade(PLANT, 0, 4, tick=1e-3)


def test_package_modules_import_no_private_names_and_document_public_functions():
    """Defect 9: grid/robust imported _nominal and _search_meta; finish/finish_times looked
    public without examples."""
    import ast
    import importlib
    import inspect
    import pkgutil

    import qcontrol.synth.saccade as package

    for info in pkgutil.iter_modules(package.__path__):
        module = importlib.import_module(f"{package.__name__}.{info.name}")
        tree = ast.parse(inspect.getsource(module))
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("qcontrol"):
                private = [a.name for a in node.names if a.name.startswith("_")]
                assert not private, f"{info.name} imports {private} from {node.module}"
        for node in tree.body:
            if isinstance(node, ast.FunctionDef) and not node.name.startswith("_"):
                doc = ast.get_docstring(node) or ""
                assert ">>>" in doc, f"{info.name}.{node.name} has no example"


def test_thesis_driver_interval_does_not_change_bounded_msdsvs():
    free = qc.saccade(PLANT, 0, 8)
    driver = qc.design_saccade(PLANT, 0, 8, min_interval_s=0.9e-3)
    assert driver.timeline.deltas.tolist() == free.deltas.tolist()
    assert driver.optimality == "proven"  # the unconstrained optimum meets the interval
    assert "meets the minimum interval" in driver.certificate


def test_impossible_requests_are_clear_errors():
    with pytest.raises(ValueError, match="target_level=20 is outside the plant's level range"):
        qc.saccade(PLANT, 0, 20)
    with pytest.raises(ValueError, match="outside the antagonistic pair's level range"):
        qc.saccade(PLANT, 0, -17, levels="pair")
    with pytest.raises(ValueError, match="no zero-vibration command with at most 12 switches"):
        qc.saccade(PLANT, 0, 4, min_interval_s=0.03)  # 3 instants 30 ms apart cannot cancel
    with pytest.raises(ValueError, match="max_switches=3 is below the 4 toggles"):
        qc.saccade(PLANT, 0, 4, max_switches=3)
    with pytest.raises(ValueError, match="objective: 'fast' is not allowed; choose one of"):
        qc.saccade(PLANT, 0, 4, objective="fast")
    with pytest.raises(ValueError, match="robust: 'zv' is not allowed; choose one of"):
        qc.saccade(PLANT, 0, 4, robust="zv")
    with pytest.raises(ValueError, match=r"min_interval_s: -0.001 must be >= 0.0"):
        qc.saccade(PLANT, 0, 4, min_interval_s=-0.001)
    with pytest.raises(ValueError, match="max_units_per_instant: 0 must be >= 1"):
        qc.saccade(PLANT, 0, 4, max_units_per_instant=0)
    with pytest.raises(ValueError, match="tolerance: 0.0 must be >= 1e-15"):
        qc.saccade(PLANT, 0, 4, tolerance=0)
    with pytest.raises(ValueError, match=r"tick_s: -1.0 must be >= 1e-09"):
        qc.saccade(PLANT, 0, 4, tick_s=-1)
    with pytest.raises(ValueError, match=r"horizon_s: 0.0 must be >= 1e-06"):
        qc.saccade(PLANT, 0, 4, horizon_s=0)
    with pytest.raises(TypeError, match="plant='thesis' must be a qcontrol.Plant"):
        qc.saccade("thesis", 0, 4)


def test_numpy_integers_are_accepted_and_booleans_refused():
    """Review 2, finding 8: np.int64 options were refused, tolerance=True was read as 1.0."""
    plain = qc.saccade(PLANT, 0, 4, max_units_per_instant=2, max_switches=8)
    numpy_ints = qc.saccade(PLANT, np.int64(0), np.int64(4), max_units_per_instant=np.int64(2),
                            max_switches=np.int64(8), min_interval_s=np.float64(0.0))
    assert numpy_ints.deltas.tolist() == plain.deltas.tolist()
    assert np.array_equal(numpy_ints.times, plain.times)
    assert type(numpy_ints.meta["search"]["max_units_per_instant"]) is int  # JSON-safe
    with pytest.raises(ValueError, match="tolerance: True must be float"):
        qc.saccade(PLANT, 0, 4, tolerance=True)
    with pytest.raises(ValueError, match="max_switches: True must be int or None"):
        qc.saccade(PLANT, 0, 4, max_switches=True)
    with pytest.raises(ValueError, match="min_interval_s: False must be float"):
        qc.saccade(PLANT, 0, 4, min_interval_s=False)
    with pytest.raises(ValueError, match="tick_s: True must be float or None"):
        qc.saccade(PLANT, 0, 4, tick_s=True)
    with pytest.raises(ValueError, match="max_units_per_instant: 2.0 must be int or None"):
        qc.saccade(PLANT, 0, 4, max_units_per_instant=2.0)


def test_min_time_horizon_failure_states_the_lower_bound():
    """Review 2, finding 9: the message suggested relaxing constraints that were not set and
    omitted the proven time-optimal 17.36 ms."""
    design = qc.design_saccade(PLANT, 0, 4, objective="min_time", levels="actuator",
                               horizon_s=0.01)
    assert not design.success
    assert "the time-optimal command ends at 17.363 ms" in design.message
    assert "raise horizon_s to at least 0.01736" in design.message
    assert "min_interval_s" not in design.message
    assert "max_units_per_instant" not in design.message
    assert qc.design_saccade(PLANT, 0, 4, objective="min_time", levels="actuator",
                             horizon_s=0.01737).success


def test_failed_design_reports_instead_of_raising():
    design = qc.design_saccade(PLANT, 0, 4, min_interval_s=0.03)
    assert not design.success and design.timeline is None
    assert "raise max_switches or horizon_s" in design.message


def test_horizon_limits_the_search():
    short = qc.saccade(PLANT, 0, 4, horizon_s=0.030)  # 43 ms is too late: more switches
    assert short.end_time <= 0.030 and short.n_switches == 8
    assert short.meta["optimality"] == "proven"
    # below the bounded time optimum (UM-ZV, 23.76 ms) nothing exists at any switch count
    with pytest.raises(ValueError, match="ends within 20.0 ms"):
        qc.saccade(PLANT, 0, 4, horizon_s=0.020)


# ---------------------------------------------------------------------- registry, CLI
def test_registered_methods_and_options():
    method = get_method("msdsvs")
    tl = method(PLANT, SaccadeTask(0, 3), objective="min_time", levels="actuator")
    assert tl == qc.saccade(PLANT, 0, 3, objective="min_time", levels="actuator")
    with pytest.raises(ValueError, match="unknown option"):
        method(PLANT, SaccadeTask(0, 3), speed=1)
    with pytest.raises(ValueError, match="min_interval_s: -1.0 must be >= 0.0"):
        method(PLANT, SaccadeTask(0, 3), min_interval_s=-1.0)
    with pytest.raises(ValueError, match="no zero-vibration command"):
        method(PLANT, SaccadeTask(0, 4), min_interval_s=0.03)
    assert not get_method("zv").implementable and not get_method("zvd").implementable
    assert get_method("um_zv").implementable


def test_cli_sensitivity(tmp_path, capsys):
    path = tmp_path / "tl.json"
    path.write_text(qc.saccade(PLANT, 0, 4).to_json(), encoding="utf-8")
    plot, vectors = tmp_path / "s.png", tmp_path / "v.png"
    assert main(["sensitivity", str(path), "-o", str(plot), "--vectors", str(vectors)]) == 0
    out = capsys.readouterr().out
    assert "frequency: max residual over +-10% = 9.76" in out and "of the move" in out
    assert "(9.58" in out  # the same as a fraction of an unshaped step's residual
    assert plot.stat().st_size > 0 and vectors.stat().st_size > 0
    assert main(["sensitivity", str(path), "--band", "1.5"]) == 2
    assert "--band 1.5 must be a relative error" in capsys.readouterr().err
    assert main(["sensitivity", str(path), "--limit", "-1"]) == 2  # printed "<= -100 %" before
    assert "--limit -1.0 must be a fraction of the move in (0, 1]" in capsys.readouterr().err
    plant_file = tmp_path / "plant.yaml"
    plant_file.write_text("plant: {preset: thesis_third_order}\n", encoding="utf-8")
    assert main(["sensitivity", str(path), "--plant", str(plant_file)]) == 0
    out = capsys.readouterr().out
    assert "order 3, fn 11.4 Hz" in out and "nominal residual 0.000%" not in out


def test_compare_prints_the_sweep_columns(capsys):
    assert main(["compare", str(shipped_scenarios()["saccade_robust"])]) == 0
    out = capsys.readouterr().out
    for header in ("switches", "last switch [ms]", "settling [ms]", "peak velocity [deg/s]",
                   "residual [levels]", "max residual +-10 % fn [% of move]"):
        assert header in out
    assert "zv (not implementable)" in out


def test_scan_tasks_compose_msdsvs_moves():
    from qcontrol.synth.base import ScanTask
    from qcontrol.synth.scan import compose_scan

    task = ScanTask(levels=(0, 4, 8), exposure_s=0.033, move_time_s=0.06)
    tl = compose_scan(get_method("msdsvs"), PLANT, task, get_method("msdsvs").resolve_options(
        {}, where="test"))
    assert tl.final_level == 8
    assert qc.residual(PLANT, tl).amplitude < 1e-9
    assert math.isclose(tl.times[0], 0.033)
