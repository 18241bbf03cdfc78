"""Scenario schema (errors name file, key path, allowed values) and runner."""

from __future__ import annotations

import math
import textwrap

import pytest
from scipy.optimize import brentq

import qcontrol as qc
from qcontrol.scenario import ScenarioError, parse_scenario, shipped_scenarios

BASE = """
version: 1
plant: {preset: thesis}
task: {kind: saccade, start_level: 0, target_level: 4}
methods: [step]
"""


def scenario(text: str):
    return parse_scenario(textwrap.dedent(text), source="test.yaml")


def analytic_settling_2pct(plant: qc.Plant) -> float:
    z = plant.damping_ratio
    wd, sigma = plant.damped_frequency, plant.decay_rate

    def error(t):
        return math.exp(-sigma * t) * (math.cos(wd * t) + z / math.sqrt(1 - z**2) * math.sin(wd * t))

    k = math.floor(math.log(50) * wd / (sigma * math.pi))
    sign = 1.0 if error(k * math.pi / wd) > 0 else -1.0
    return brentq(lambda t: sign * error(t) - 0.02, k * math.pi / wd, (k + 1) * math.pi / wd)


def test_shipped_step_experiment_settling_within_1ms():
    result = qc.run_scenario(qc.load_scenario(shipped_scenarios()["step_fig9"]))
    expected_ms = 1e3 * analytic_settling_2pct(qc.Plant.thesis())
    for case, _ in result.scenario.cases:
        got = result.get(case, "step").metrics["settling_time_ms"]
        assert abs(got - expected_ms) < 1.0
    assert result.success


def test_every_shipped_scenario_loads():
    for name, path in shipped_scenarios().items():
        assert qc.load_scenario(path).name == name


@pytest.mark.parametrize(
    ("text", "match"),
    [
        (BASE.replace("version: 1", "version: 2"), r"test.yaml: version: 2 is not supported"),
        (BASE + "colour: red\n", r"top level: unknown key\(s\) colour; allowed: version"),
        (BASE.replace("methods: [step]", ""), "methods: is required"),
        (BASE.replace("[step]", "[stpe]"), r"methods\[0\].name: unknown method 'stpe'"),
        (BASE.replace("[step]", "[{name: step, speed: 3}]"),
         r"methods\[0\]: unknown option\(s\) speed for method 'step'; allowed: none"),
        (BASE.replace("kind: saccade", "kind: dance"), "task.kind: 'dance' is not one of"),
        (BASE.replace("target_level: 4", "target_level: 40"),
         r"task.target_level: level 40 is outside the plant's range \[0, 16\]"),
        (BASE.replace("target_level: 4", "target_level: [1, 2.5]"),
         r"task.target_level\[1\]: 2.5 must be an integer"),
        (BASE.replace("target_level: 4", "target_level: 0"), "equals the start level"),
        (BASE.replace("{preset: thesis}", "{preset: thesis, zeta: 0.2}"), "plant: unknown key"),
        (BASE + "metrics: {band: 2}\n", "metrics.band: 2.0 must be a fraction"),
        (BASE + "metrics: {include: [speed]}\n", r"metrics.include\[0\]: 'speed' is not a metric"),
        (BASE.replace("target_level: 4", "target_level: 4, frames: {rate_hz: 30}"),
         "task.frames.exposure_s: is required"),
        ("version: 1\nplant: [1\n", "not valid YAML"),
        (BASE.replace("[step]", "[step, step]"), "two methods are labelled 'step'"),
    ],
)
def test_schema_errors(text, match):
    with pytest.raises(ScenarioError, match=match):
        scenario(text)


def test_cases_ranges_and_pursuit_schema():
    s = scenario(BASE.replace("target_level: 4", "target_level: {from: 1, to: 16}"))
    assert [label for label, _ in s.cases][:3] == ["0->1", "0->2", "0->3"] and len(s.cases) == 16
    with pytest.raises(ScenarioError, match=r"method 'step' designs saccade, scan tasks, not 'pursuit'"):
        scenario("""
            version: 1
            plant: {preset: thesis_third_order}
            task: {kind: pursuit, duration_s: 0.36, profile: {shape: half_triangle}, pulses: 20}
            methods: [step]
        """)
    with pytest.raises(ScenarioError, match=r"task.cases\[0\].exposure"):
        scenario("""
            version: 1
            plant: {preset: thesis_third_order}
            task:
              kind: pursuit
              duration_s: 0.36
              profile: {shape: half_triangle}
              cases: [{exposure: {start: 0.2, end: 0.1}}]
            methods: [step]
        """)


def test_scan_runs_with_step_and_reports_exposure_motion():
    s = scenario("""
        version: 1
        plant: {preset: thesis}
        task: {kind: scan, levels: [0, 4, 8, 12], exposure_s: 0.033, move_time_s: 0.06}
        methods: [step]
    """)
    result = qc.run_scenario(s)
    r = result.results[0]
    assert r.success and r.command.n_switches == 12 and len(r.command.exposures) == 4
    assert r.metrics["total_time_ms"] == pytest.approx(1e3 * (4 * 0.033 + 3 * 0.06))
    assert r.metrics["max_exposure_motion_deg"] > 0.5  # steps ring through every frame


def test_result_views():
    result = qc.run_scenario(scenario(BASE))
    text = result.to_text()
    assert "settling [ms]" in text and "0->4" in text
    md = result.to_markdown()
    assert md.splitlines()[1].startswith("|---")
    data = result.to_dict()
    assert data["results"][0]["design_plant"]["natural_frequency_hz"] == 14.4
