"""The scenario's time / switches / robustness trade-off plot (issue 13: in saccade_robust.yaml)."""

import pytest

import qcontrol as qc
from qcontrol.scenario import parse_scenario
from qcontrol.scenario.outputs import write_outputs

_SCENARIO = """
version: 1
plant: {preset: thesis}
task: {kind: saccade, start_level: 0, target_level: [4]}
methods:
  - step
  - {name: msdsvs, label: MSDSVS}
  - {name: msdsvs, label: MSDSVS robust, robust: zvd}
metrics:
  include: [n_switches, last_switch_ms, robust_residual_pct]
"""


def test_a_saccade_scenario_with_the_robustness_metric_writes_the_trade_off(tmp_path, monkeypatch):
    import qcontrol.plots.saccade as plots

    drawn = {}

    def spy(points, **kw):
        drawn["points"] = points
        return real(points, **kw)

    real = plots.robustness_figure
    monkeypatch.setattr(plots, "robustness_figure", spy)
    result = qc.run_scenario(parse_scenario(_SCENARIO))
    written = {p.name for p in write_outputs(result, tmp_path)}
    assert "0-4.robustness.png" in written and (tmp_path / "0-4.robustness.png").stat().st_size > 0
    by_label = {label: (switches, last, worst) for label, switches, last, worst in drawn["points"]}
    assert set(by_label) == {"step", "MSDSVS", "MSDSVS robust"}
    for r in result.results:   # each point is the method's own metrics row
        switches, last, worst = by_label[r.method]
        assert switches == r.metrics["n_switches"]
        assert last == pytest.approx(r.metrics["last_switch_ms"] / 1e3)
        assert worst == pytest.approx(r.metrics["robust_residual_pct"])
    assert by_label["MSDSVS robust"][2] < by_label["MSDSVS"][2]   # the robust one is robust


def test_no_trade_off_plot_without_the_robustness_metric(tmp_path):
    text = _SCENARIO.replace(", robust_residual_pct", "")
    written = {p.name for p in write_outputs(qc.run_scenario(parse_scenario(text)), tmp_path)}
    assert "0-4.robustness.png" not in written and "0-4.png" in written
