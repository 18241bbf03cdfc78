"""The demo report: the thesis data file, key lookups, the failure on a missing counterpart,
report.md / report.html, and --quick's scenario trimming."""

from __future__ import annotations

import json
import math
import re

import pytest

import qcontrol as qc
from qcontrol.cli import main
from qcontrol.cli.demo import quick_scenario
from qcontrol.report import (
    Claim,
    ComputedResults,
    CounterpartError,
    NotRun,
    compare,
    comparison_markdown,
    headline_markdown,
    load_thesis,
    markdown_to_html,
    parse_thesis,
)
from qcontrol.scenario import shipped_scenarios_dir
from qcontrol.transmissibility import transmissibility_peak


def _keys(key):
    """Every plain key path inside a key (operations unwrapped)."""
    if isinstance(key, dict):
        for value in key.values():
            if isinstance(value, list) and value and isinstance(value[0], (list, tuple, dict)):
                for k in value:
                    yield from _keys(k)
            elif isinstance(value, (list, tuple, dict)):
                yield from _keys(value)
    else:
        yield tuple(key)


THESIS = load_thesis()


def test_the_thesis_file_covers_every_experiment_of_the_issue():
    references = " ".join(f.reference for f in THESIS.figures)
    for needle in ("Fig 6", "Fig 7", "Fig 9", "Fig 11", "Fig 12", "Table 1", "Table 2", "Table 7", "Table 8",
                   "Table 9", "Table 10", "Fig 25", "§3.9", "Fig 53", "Fig 58", "Fig 60", "Fig 73", "Table 13",
                   "Table 15", "§6.5"):
        assert needle in references, needle
    assert any(f.headline for f in THESIS.figures)
    assert len({f.id for f in THESIS.figures}) == len(THESIS.figures)


def test_every_scenario_key_names_a_shipped_case_and_method():
    from eye_vision.experiments import EXPERIMENTS

    scenarios = {p.stem: qc.load_scenario(p) for p in shipped_scenarios_dir().glob("*.yaml")}
    for figure in THESIS.figures:
        for key in _keys(figure.ours):
            if key[0] == "scenario":
                s = scenarios[key[1]]
                assert key[2] in [label for label, _ in s.cases], (figure.id, key)
                assert key[3] in [m.label for m in s.methods], (figure.id, key)
            elif key[0] == "results":
                assert key[1] == "transmissibility", (figure.id, key)   # the demo's side analysis
            else:
                assert key[0] == "vision" and key[1] in EXPERIMENTS, (figure.id, key)


def test_claims():
    assert Claim.parse(0.0259).kind == "value" and Claim.parse([55, 65]).holds(60)
    assert Claim.parse("> 1").holds(1.01) and not Claim.parse("> 1").holds(1.0)
    assert Claim.parse(">= 1").holds(1.0) and Claim.parse("< 0.1").holds(0.05)
    for bad in (True, "about 3", [3, 1], math.inf):
        with pytest.raises((TypeError, ValueError), match="thesis"):
            Claim.parse(bad)


def test_the_data_file_is_validated():
    figure = {"id": "f", "reference": "Fig 1", "quantity": "q", "unit": "ms", "thesis": 1,
              "ours": ["scenario", "s", "c", "m", "x"], "why": "w"}
    parse_thesis({"version": 1, "sections": [{"id": "s", "title": "S", "figures": [figure]}]})
    with pytest.raises(ValueError, match=r"unknown key\(s\) \['thesys'\]"):
        parse_thesis({"version": 1, "sections": [{"id": "s", "title": "S",
                                                  "figures": [{**figure, "thesys": 2}]}]})
    with pytest.raises(ValueError, match="missing key"):
        no_why = {k: v for k, v in figure.items() if k != "why"}
        parse_thesis({"version": 1, "sections": [{"id": "s", "title": "S", "figures": [no_why]}]})
    with pytest.raises(ValueError, match="used twice"):
        parse_thesis({"version": 1, "sections": [{"id": "s", "title": "S", "figures": [figure, figure]}]})


TREE = {"scenario": {"s": {"0->4": {"step": {"settling_time_ms": 220.0, "n": 4},
                                    "msdsvs": {"settling_time_ms": 40.0, "n": 4, "failed": None}}}},
        "vision": {"e": {"columns": ["case", "f", "dB"],
                         "rows": [["a", 1, 10.0], ["a", 2, 12.0], ["cv2 stitched 5 frames", 1, 20.0]]}}}


def test_key_lookups_and_operations():
    r = ComputedResults(TREE)
    assert r.resolve(["scenario", "s", "0->4", "step", "settling_time_ms"]) == 220.0
    assert r.resolve(["vision", "e", {"case": "a", "f": 2}, "dB"]) == 12.0
    assert r.resolve(["vision", "e", {"case": "cv2*"}, "dB"]) == 20.0
    step, vs = ["scenario", "s", "0->4", "step", "settling_time_ms"], ["scenario", "s", "0->4", "msdsvs",
                                                                      "settling_time_ms"]
    assert r.resolve({"subtract": [step, vs]}) == 180.0
    assert r.resolve({"divide": [step, vs]}) == 5.5
    assert r.resolve({"improvement": [vs, step]}) == pytest.approx(180 / 220)
    assert r.resolve({"scale": 0.5, "of": vs}) == 20.0
    assert r.resolve(["scenario", "s", "0->4", "msdsvs", "failed"]) is None
    with pytest.raises(NotRun):
        r.resolve(["scenario", "other", "0->4", "step", "x"])
    with pytest.raises(CounterpartError, match="matches 2 rows"):
        r.resolve(["vision", "e", "a", "dB"])
    with pytest.raises(CounterpartError, match=r"no 'rms_error_deg' \(has: settling_time_ms, n\)"):
        r.resolve(["scenario", "s", "0->4", "step", "rms_error_deg"])
    with pytest.raises(CounterpartError, match="no column"):
        r.resolve(["vision", "e", {"method": "x"}, "dB"])
    with pytest.raises(CounterpartError, match="root 'bench'"):
        r.resolve(["bench", "x", "y"])
    with pytest.raises(CounterpartError, match="must be one of"):
        r.resolve({"add": [step, vs]})


def test_compare_fails_naming_every_figure_without_a_counterpart():
    """Scenarios that ran but lack the cases/methods the thesis file names: a clear error."""
    ran = ComputedResults({"scenario": {"saccade_fig6_7": {"0->4": {}}, "table13_test1": {}}})
    with pytest.raises(CounterpartError) as info:
        compare(THESIS, ran)
    message = str(info.value)
    assert "fig6_settling (Fig 6(a), §3.1): scenario/saccade_fig6_7/0->4: no 'MSDSVS bounded'" in message
    assert "table13_test1_proposed (Table 13, test 1): scenario/table13_test1: no 'ramp 500 ms'" in message
    assert "table13_test2" not in message    # not run: shown as such, not an error
    rows = compare(THESIS, ComputedResults({}))
    assert {c.status for c in rows} == {"not run"}
    quick = compare(THESIS, ComputedResults({}), quick=True)
    assert {c.status for c in quick if c.figure.full_only} == {"full run only"}


def test_tables_show_thesis_ours_ratio_and_why():
    thesis = parse_thesis({"version": 1, "sections": [{"id": "s", "title": "Fig 6", "figures": [
        {"id": "a", "reference": "Fig 6", "quantity": "settling", "unit": "ms", "thesis": 55,
         "ours": ["scenario", "s", "0->4", "msdsvs", "settling_time_ms"], "why": "model", "headline": True},
        {"id": "b", "reference": "Table 1", "quantity": "range", "unit": "ms", "thesis": [55, 65],
         "ours": ["scenario", "s", "0->4", "msdsvs", "settling_time_ms"], "why": "model"},
        {"id": "c", "reference": "§3", "quantity": "claim", "unit": "-", "thesis": "> 1",
         "ours": {"divide": [["scenario", "s", "0->4", "step", "settling_time_ms"],
                             ["scenario", "s", "0->4", "msdsvs", "settling_time_ms"]]}, "why": "model"}]}]})
    rows = compare(thesis, ComputedResults(TREE))
    assert [c.ratio for c in rows] == ["0.727", "0.727 of the low end", "holds"]
    head = headline_markdown(rows)
    assert head.count("\n") == 2 and "| Fig 6 | settling [ms] | 55 | 40 | 0.727 |" in head
    body = comparison_markdown(thesis, rows)
    assert "| Table 1 | range | ms | 55–65 | 40 | 0.727 of the low end | model |" in body
    page = markdown_to_html("# r\n\n" + body, title="r")
    assert page.count("<tr>") == 4 and "<td>55–65</td>" in page


def test_quick_keeps_four_spaced_cases_and_the_referenced_ones():
    s = qc.load_scenario(shipped_scenarios_dir() / "saccade_sweep.yaml")
    q = quick_scenario(s)
    assert [label for label, _ in q.cases] == ["0->1", "0->6", "0->11", "0->16"] and q.methods == s.methods
    t = qc.load_scenario(shipped_scenarios_dir() / "table13_test3.yaml")
    assert [m.label for m in quick_scenario(t).methods] == ["Algorithm 1", "open-loop PWM", "PWM-LQR 1 kHz",
                                                               "MPC 1 kHz nearest", "MPC 1 kHz sigma-delta"]
    kept = quick_scenario(t, {("half_sine 407 ms", "Algorithm 1 + joint rms timings")})
    assert "Algorithm 1 + joint rms timings" in [m.label for m in kept.methods]


def _one_scenario(tmp_path):
    folder = tmp_path / "scenarios"
    folder.mkdir()
    (folder / "step_fig9.yaml").write_text((shipped_scenarios_dir() / "step_fig9.yaml").read_text())
    return folder


@pytest.mark.slow
def test_demo_writes_markdown_and_html_with_the_thesis_beside_ours(tmp_path, capsys):
    folder = _one_scenario(tmp_path)
    assert main(["demo", "--scenarios", str(folder), "-o", str(tmp_path / "d"), "--no-vision"]) == 0
    md = (tmp_path / "d" / "report.md").read_text()
    html = (tmp_path / "d" / "report.html").read_text()
    assert "## Headline: the thesis's figures and ours" in md
    assert ("| Fig 9, §3.2.1 | natural frequency of the step-response model (0 -> 4) | Hz | 14.4 | 14.4 | 1 |"
            in md)
    assert "| step settling time (2 % band) of the model, 0 -> 4 | ms | > 55 | 220.3 | holds" in md
    assert "![transmissibility](side/transmissibility.png)" in md
    assert (tmp_path / "d" / "side" / "transmissibility.png").exists()
    assert "<table>" in html and 'src="side/transmissibility.png"' in html and 'src="step_fig9/0-4.png"' in html
    data = json.loads((tmp_path / "d" / "results" / "transmissibility.json").read_text())
    assert data["peak_gain"] == pytest.approx(transmissibility_peak(qc.Plant.thesis())[1])
    err = capsys.readouterr().err
    assert "[1/1] step_fig9" in err and "report: thesis figures beside ours" in err
    assert re.search(r"done in [0-9.]+ s \([0-9.]+ s CPU\) -> ", err)   # per-scenario CPU: what --quick costs


def test_demo_fails_when_a_thesis_figure_has_no_counterpart(tmp_path, capsys, monkeypatch):

    broken = parse_thesis({"version": 1, "sections": [{"id": "s", "title": "S", "figures": [
        {"id": "fig9_typo", "reference": "Fig 9", "quantity": "q", "unit": "ms", "thesis": 1,
         "ours": ["scenario", "step_fig9", "0->4", "step", "setling_time_ms"], "why": "w"}]}]})
    monkeypatch.setattr("qcontrol.report.load_thesis", lambda: broken)
    folder = _one_scenario(tmp_path)
    assert main(["demo", "--scenarios", str(folder), "-o", str(tmp_path / "d"), "--no-vision"]) == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert err.startswith("qcontrol: error: 1 thesis figure(s) have no computed counterpart: "
                          "fig9_typo (Fig 9): scenario/step_fig9/0->4/step: no 'setling_time_ms'")


@pytest.mark.slow
def test_quick_demo_computes_every_thesis_figure(tmp_path):
    """End to end: ``qcontrol demo --quick`` resolves every figure of thesis.yaml (or marks it
    full-run only), and its ratios are numbers."""
    assert main(["demo", "-o", str(tmp_path / "d"), "--quick"]) == 0
    rows = compare(THESIS, ComputedResults.from_folder(tmp_path / "d"), quick=True)
    assert [c.status for c in rows] == ["full run only" if c.figure.full_only else "computed" for c in rows]
    assert sum(c.status == "computed" for c in rows) >= 55
    md = (tmp_path / "d" / "report.md").read_text()
    assert "not run" not in md.split("# Scenarios")[0]
