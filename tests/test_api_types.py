"""Public functions refuse wrong argument types with a TypeError naming the argument
(issue 9, item 12), and a binary file is named in the error (items 11/12)."""

from __future__ import annotations

import numpy as np
import pytest

import qcontrol as qc
from qcontrol import metrics
from qcontrol.cli import main
from qcontrol.scenario import ScenarioError, load_plant, shipped_scenarios

P = qc.Plant.thesis()
TL = qc.Timeline.step(0, 4)
T = np.linspace(0.0, 0.1, 5)


def test_run_scenario_given_a_path_says_to_load_it():
    with pytest.raises(TypeError, match=r"scenario='x.yaml' must be a Scenario .* got str "
                                        r"\(a path: load it first with qc.load_scenario"):
        qc.run_scenario("x.yaml")
    with pytest.raises(TypeError, match="progress=3 must be a callable"):
        qc.run_scenario(qc.load_scenario(shipped_scenarios()["step_fig9"]), progress=3)


@pytest.mark.parametrize("call", [
    lambda: qc.simulate(None, TL, T), lambda: qc.velocity("thesis", TL, T),
    lambda: qc.residual(None, TL), lambda: qc.Response({}, TL),
    lambda: metrics.settling_time(None, TL), lambda: metrics.overshoot(3, TL),
], ids=["simulate", "velocity", "residual", "Response", "settling_time", "overshoot"])
def test_a_non_plant_is_a_type_error_naming_plant(call):
    with pytest.raises(TypeError, match=r"^plant=.* must be a qcontrol.Plant"):
        call()


@pytest.mark.parametrize("command", [[0, 1], "x", None, 4, {"times": [0.0]}])
@pytest.mark.parametrize("function", [
    lambda c: qc.simulate(P, c, T), lambda c: qc.residual(P, c),
    lambda c: metrics.settling_time(P, c), lambda c: metrics.peak_velocity(P, c),
], ids=["simulate", "residual", "settling_time", "peak_velocity"])
def test_a_non_command_is_a_type_error_naming_command(function, command):
    with pytest.raises(TypeError, match=r"^command=.* must be a qcontrol.Timeline"):
        function(command)


def test_load_scenario_of_a_binary_file_names_the_file(tmp_path, capsys):
    path = tmp_path / "photo.yaml"
    path.write_bytes(bytes([0x89, 0x50, 0xA6, 0x00, 0xFF]) * 20)
    with pytest.raises(ScenarioError, match=rf"^{path}: not a text scenario \(byte 0x89 at "
                                            r"offset 0 is not UTF-8\)"):
        qc.load_scenario(path)
    with pytest.raises(ScenarioError, match=rf"^{path}: not a text plant file"):
        load_plant(path)
    with pytest.raises(TypeError, match="path=42 must be a file path"):
        qc.load_scenario(42)
    assert main(["compare", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err == f"qcontrol: error: {path}: not a text scenario (byte 0x89 at offset 0 is not UTF-8)"


@pytest.mark.parametrize("call", [
    lambda: qc.pursuit(None, "ramp", duration_s=0.3),
    lambda: qc.pwm_open_loop("thesis", "ramp", duration_s=0.3),
    lambda: qc.pwm_lqr(3, "ramp", duration_s=0.3),
], ids=["pursuit", "pwm_open_loop", "pwm_lqr"])
def test_a_pursuit_method_given_a_non_plant_is_a_type_error_naming_plant(call):
    with pytest.raises(TypeError, match=r"^plant=.* must be a qcontrol.Plant"):
        call()


@pytest.mark.parametrize("times", [None, "t", ["0.1", "x"], object()])
@pytest.mark.parametrize("function", [qc.simulate, qc.velocity,
                                      lambda p, c, t: qc.residual(p, c).deviation(p, t)],
                         ids=["simulate", "velocity", "residual.deviation"])
def test_sample_times_that_are_not_numbers_are_a_type_error_naming_t(function, times):
    with pytest.raises(TypeError, match=r"^t=.* must be a time or an array of times"):
        function(P, TL, times)


def test_a_nan_sample_time_is_refused_rather_than_answered_with_nan():
    with pytest.raises(ValueError, match="t contains NaN"):
        qc.simulate(P, TL, np.array([0.0, np.nan]))
    assert qc.simulate(P, TL, np.zeros((2, 3))).shape == (2, 3)  # any shape stays allowed
