"""YAML scenarios: schema and loader, metric catalogue, runner and results.

Examples
--------
>>> import qcontrol as qc
>>> from qcontrol.scenario import shipped_scenarios
>>> result = qc.run_scenario(qc.load_scenario(shipped_scenarios()["step_fig9"]))
>>> result.success
True
"""

from qcontrol.scenario.catalogue import DEFAULT_METRICS, METRICS, MetricSettings, MetricSpec
from qcontrol.scenario.run import CaseResult, ScenarioResult, run_case, run_scenario
from qcontrol.scenario.schema import (
    MethodChoice,
    Scenario,
    ScenarioError,
    load_plant,
    load_scenario,
    parse_scenario,
)
from qcontrol.scenario.shipped import shipped_scenarios, shipped_scenarios_dir

__all__ = [
    "DEFAULT_METRICS",
    "METRICS",
    "CaseResult",
    "MethodChoice",
    "MetricSettings",
    "MetricSpec",
    "Scenario",
    "ScenarioError",
    "ScenarioResult",
    "load_plant",
    "load_scenario",
    "parse_scenario",
    "run_case",
    "run_scenario",
    "shipped_scenarios",
    "shipped_scenarios_dir",
]
