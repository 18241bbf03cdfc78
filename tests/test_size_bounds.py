"""Sizes a user controls are bounded before work starts (issue 9, item 8)."""

from __future__ import annotations

import time

import pytest

import qcontrol as qc
from qcontrol import metrics
from qcontrol.cli import main
from qcontrol.profiles import Profile
from qcontrol.scenario import ScenarioError, parse_scenario


@pytest.fixture
def timeline_file(tmp_path):
    path = tmp_path / "t.json"
    path.write_text(qc.Timeline.step(0, 4).to_json(), encoding="utf-8")
    return path


@pytest.mark.parametrize(("extra", "needle"), [
    (["--until", "1e9"], "--csv would write 1e+13 samples"),
    (["--dt", "1e-9"], "over the limit of 10,000,000; raise --dt or lower --until"),
    (["--dt", "1e-9", "--until", "1"], "--csv would write 1e+09 samples"),
])
def test_simulate_csv_size_is_bounded_before_work(tmp_path, capsys, timeline_file, extra, needle):
    out = tmp_path / "x.csv"
    started = time.perf_counter()
    assert main(["simulate", str(timeline_file), "--csv", str(out), *extra]) == 2
    assert time.perf_counter() - started < 5.0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0]
    assert not out.exists()


@pytest.mark.parametrize(("method", "duration", "needle"), [
    ("pwm_open_loop", "1.0e6", "duration=1000000.0 must be a finite number of seconds"),
    ("pursuit", "3600", "<= 60"),
])
def test_a_pursuit_duration_is_bounded_in_validation(method, duration, needle):
    text = (f"{{version: 1, plant: {{preset: thesis}}, task: {{kind: pursuit, duration_s: {duration},"
            f" profile: {{shape: ramp}}, pulses: 20}}, methods: [{method}]}}")
    with pytest.raises(ScenarioError, match=needle):
        parse_scenario(text)


def test_pulses_are_bounded():
    with pytest.raises(ScenarioError, match=r"pulses.*<= 100000"):
        parse_scenario("{version: 1, plant: {preset: thesis}, task: {kind: pursuit, duration_s: 1,"
                       " profile: {shape: ramp}, pulses: 1000000000}, methods: [pursuit]}")


def test_tracking_metrics_refuse_a_sample_count_over_the_limit():
    zero = lambda t: 0.0 * t  # noqa: E731
    with pytest.raises(ValueError, match=r"1e\+10 samples, over the limit of 10,000,000; raise "
                                         r"sample_period"):
        metrics.rms_error(qc.Plant.thesis(), qc.Timeline.step(0, 1), zero, (0.0, 1e6))


def test_switch_instants_are_bounded(tmp_path, capsys):
    with pytest.raises(ValueError, match=r"times\[1\]=1e\+300 s is beyond the limit of \+-1e\+06 s"):
        qc.Timeline(times=[0.0, 1e300], deltas=[1, 1])
    path = tmp_path / "far.json"
    path.write_text('{"format": "qcontrol.timeline/1", "events": [{"t": 1e300, "delta": 1}]}',
                    encoding="utf-8")
    assert main(["simulate", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"qcontrol: error: {path}: times[0]=1e+300 s is beyond the limit")
    assert len(err) < 200


_SACCADE = ("{version: 1, plant: {preset: thesis}, task: {kind: saccade, target_level: 4%s}, "
            "methods: [step]}")
_PURSUIT = ("{version: 1, plant: {preset: thesis}, task: {kind: pursuit, duration_s: 0.3, "
            "profile: %s%s}, methods: [pursuit]%s}")
_SCAN = ("{version: 1, plant: {preset: thesis}, task: {kind: scan, levels: %s, exposure_s: %s, "
         "move_time_s: 0.06}, methods: [msdsvs]}")


@pytest.mark.parametrize(("text", "needle"), [
    (_SACCADE % ", frames: {rate_hz: 30, exposure_s: 0.01, count: 1000000000}",
     r"task\.frames\.count: 1000000000 must be >= 1 and <= 10,000"),
    (_SACCADE % ", frames: {rate_hz: 1.0e9, exposure_s: 1.0e-10, count: 1000}",
     r"task\.frames\.rate_hz: 1e\+09 Hz is over the limit of 100000 Hz"),
    (_PURSUIT % ("{shape: ramp}", ", cases: [" + ", ".join(f"{{label: c{i}}}" for i in range(1001)) + "]", ""),
     r"task\.cases: lists 1,001 cases, over the limit of 1,000"),
    (_SCAN % ("[" + ", ".join(str(i % 2 * 4) for i in range(1001)) + "]", "0.03"),
     r"task\.levels: lists 1,001 levels, over the limit of 1,000"),
    (_SCAN % ("[0, 4, 8]", "1.0e9"), r"exposure_s=1000000000.0 must be .* <= 60"),
    (_PURSUIT % ("{shape: ramp}", "", ", metrics: {sample_period_s: 1.0e-12}"),
     r"metrics\.sample_period_s: 1e-12 s gives 3e\+11 samples over the 0.3 s window of case "
     r"'ramp 300 ms', over the limit of 10,000,000; raise it to at least 3e-08 s"),
    ((_SACCADE % "").replace("methods: [step]}",
                             "methods: [step], metrics: {include: [n_switches, n_switches]}}"),
     r"metrics\.include\[1\]: 'n_switches' is already listed \(metrics\.include\[0\]\)"),
])
def test_scenario_sizes_are_bounded_while_parsing(text, needle):
    started = time.perf_counter()
    with pytest.raises(ScenarioError, match=needle):
        parse_scenario(text, source="s.yaml")
    assert time.perf_counter() - started < 5.0


def test_profile_samples_are_bounded():
    times = [i * 0.3 / 100_001 for i in range(100_002)]
    with pytest.raises(ValueError, match=r"times has 100,002 points, over the limit of 100,000"):
        Profile.from_samples(times, [0.0] * len(times))


def test_a_scenario_text_is_bounded_before_parsing():
    text = _PURSUIT % ("{shape: samples, times: [" + ", ".join(["0.0"] * 300_000) + "]}", "", "")
    started = time.perf_counter()
    with pytest.raises(ScenarioError, match=r"s\.yaml: 1,500,\d+ characters, over the limit of "
                                            r"1,000,000"):
        parse_scenario(text, source="s.yaml")
    assert time.perf_counter() - started < 5.0


@pytest.mark.parametrize("options", ["horizon_s: 1.0e300", "tick_s: 1.0e-9, horizon_s: 100.0"])
def test_a_saccade_horizon_is_bounded_at_load(options):
    with pytest.raises(ScenarioError, match=r"s\.yaml: methods\[0\]\.horizon_s: .* must be <= 4\.0"):
        parse_scenario("{version: 1, plant: {preset: thesis}, task: {kind: saccade, "
                       f"target_level: 4}}, methods: [{{name: msdsvs, {options}}}]}}",
                       source="s.yaml")


def test_a_saccade_horizon_is_bounded_in_half_periods_of_the_design_plant():
    fast = qc.Plant.thesis().replace(natural_frequency_hz=200.0)
    with pytest.raises(ValueError, match=r"horizon_s=4 s spans 1571 half periods of the 200 Hz "
                                         r"design plant, over the limit of 140; lower it to <= 0\.356 s"):
        qc.saccade(fast, 0, 4, horizon_s=4.0)


def test_the_two_event_search_does_not_overflow_on_a_long_horizon():
    from qcontrol.synth.saccade.search import SearchLimits, _two_event  # noqa: PLC0415
    from qcontrol.synth.saccade.timing import Oscillator  # noqa: PLC0415
    osc = Oscillator.of(qc.Plant.thesis())
    limits = SearchLimits(lower=0, upper=4, cap=None, min_interval=0.0, horizon=400 * 3.14159,
                          max_switches=12)
    assert _two_event(osc, (1, 3), limits) is None  # e^{kappa m pi} = 3 has no integer m


@pytest.mark.parametrize("method", ["pwm_lqr", "mpc"])
def test_a_controller_sample_rate_is_bounded_at_load(method):
    with pytest.raises(ScenarioError, match=r"s\.yaml: methods\[0\]\.sample_rate_hz: 1000000000\.0 "
                                            r"must be <= 10000\.0"):
        parse_scenario("{version: 1, plant: {preset: thesis}, task: {kind: pursuit, duration_s: 0.3,"
                       f" profile: {{shape: ramp}}}}, methods: [{{name: {method}, "
                       "sample_rate_hz: 1.0e9}]}", source="s.yaml")


def test_export_refuses_a_tick_below_a_nanosecond(tmp_path, capsys, timeline_file):
    out = tmp_path / "t.csv"
    assert main(["export", str(timeline_file), "--tick", "1e-300", "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--tick='1e-300' is 1e-300 s, below the finest tick of 1e-09 s" in err[0]
    assert not out.exists()


def test_simulate_refuses_a_csv_step_longer_than_its_span(tmp_path, capsys, timeline_file):
    out = tmp_path / "x.csv"
    assert main(["simulate", str(timeline_file), "--dt", "1e300", "--csv", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--dt 1e+300 s is longer than the" in err[0]
    assert not out.exists()


def test_the_plot_horizon_is_bounded():
    with pytest.raises(ScenarioError, match=r"s\.yaml: metrics\.horizon_s: 1e\+09 s is beyond the "
                                            r"limit of 1e\+06 s"):
        parse_scenario("{version: 1, plant: {preset: thesis}, task: {kind: saccade, target_level: 4},"
                       " methods: [step], metrics: {horizon_s: 1.0e9}}", source="s.yaml")
