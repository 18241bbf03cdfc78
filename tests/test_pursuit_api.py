"""qc.pursuit end to end: API, options, the rms objective, and the thesis's Tables 13-15."""

from __future__ import annotations

import math
import re
import typing
from pathlib import Path

import numpy as np
import pytest
import yaml

import qcontrol as qc
from qcontrol.profiles import Profile
from qcontrol.scenario import ScenarioError, parse_scenario
from qcontrol.synth import get_method
from qcontrol.synth.pursuit import InfeasiblePrimitiveError, make_task, optimise_timings, track
from qcontrol.synth.pwm.lqr import reference_trajectory

P3 = qc.Plant.thesis(order=3)
P2 = P3.second_order_part()
SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
THESIS_TABLE13 = {1: 0.0259, 2: 0.0319, 3: 0.0210, 4: 0.0368}  # proposed, measured (deg)


@pytest.fixture(scope="module")
def table13():
    return {i: qc.run_scenario(qc.load_scenario(SCENARIOS / f"table13_test{i}.yaml"))
            for i in THESIS_TABLE13}


def _rms(result, method):
    [r] = [r for r in result.results if r.method == method]
    assert r.success, r.error
    return r.metrics["rms_error_deg"], r


def test_profile_forms_agree():
    shape = qc.pursuit(P3, "half_sine", duration_s=0.407, pulses=20)
    named = qc.pursuit(P3, Profile.named("half_sine", duration=0.407), pulses=20)
    called = qc.pursuit(P3, lambda t: 0.6407 * np.sin(np.pi * t / 0.407), duration_s=0.407,
                        pulses=20)
    np.testing.assert_allclose(shape.times, named.times, atol=0)
    np.testing.assert_allclose(called.times, named.times, atol=1e-9)  # numeric rate for eq 42
    assert shape.deltas.tolist() == named.deltas.tolist() == called.deltas.tolist()


def test_meta_records_the_design():
    tl = qc.pursuit(P3, "half_triangle", duration_s=0.36, pulses=20)
    meta = tl.meta
    assert meta["method"] == "pursuit" and meta["objective"] == "targets"
    assert meta["pulses"] == 20 and meta["control_frequency_hz"] == pytest.approx(55.56, abs=0.01)
    assert meta["lag_compensation"] is True and meta["lag_time_constant_s"] == 0.005
    assert "order 2" in meta["design_model"] and "order 3" in meta["evaluation_model"]
    assert len(meta["midpoint_primitives"]) == 2
    assert meta["tail"] is True and meta["tail_switches"] == 3
    assert tl.plant == P3 and tl.exposures == (qc.Exposure(0.0, 0.36),)
    assert qc.Timeline.from_json(tl.to_json()) == tl
    second = qc.pursuit(P2, "half_triangle", duration_s=0.36, pulses=20)
    assert second.meta["lag_compensation"] is False


def test_third_order_is_designed_on_its_second_order_part_with_eq_42():
    # designing on the 2nd-order part with θ_des = θ_d + τθ̇_d equals designing on that
    # plant directly with the lag-compensated profile
    base = Profile.named("half_sine", duration=0.407)
    tau = P3.time_constant_s
    compensated = Profile.from_callable(lambda t: base(t) + tau * base.derivative(t),
                                        duration=0.407)
    ours = qc.pursuit(P3, base, pulses=20, tail=False)
    direct = qc.pursuit(P2, compensated, pulses=20, tail=False)
    np.testing.assert_allclose(ours.times, direct.times, atol=1e-9)


def test_downward_increment_mirrors_the_upward_one():
    up = qc.pursuit(P3, "half_sine", duration_s=0.407, pulses=20, start_level=3, target_level=4)
    down = qc.pursuit(P3, "half_sine", duration_s=0.407, pulses=20, start_level=4, target_level=3)
    np.testing.assert_allclose(up.times, down.times, atol=1e-12)
    assert (up.deltas == -down.deltas).all() and down.final_level == 3


def test_errors_name_the_problem():
    with pytest.raises(ValueError, match="pulses=None and the task sets no pulses"):
        qc.pursuit(P3, "ramp", duration_s=0.5)
    with pytest.raises(ValueError, match=r"target_level - start_level = 2 must be \+1 or -1"):
        qc.pursuit(P3, "ramp", duration_s=0.5, pulses=18, target_level=2)
    with pytest.raises(ValueError, match="objective: 'fast' is not allowed"):
        qc.pursuit(P3, "ramp", duration_s=0.5, pulses=18, objective="fast")
    with pytest.raises(ValueError, match="duration_s=None"):
        qc.pursuit(P3, lambda t: t, pulses=18)
    with pytest.raises(ValueError, match="lag_compensation=True needs a third-order plant"):
        qc.pursuit(P2, "ramp", duration_s=0.5, pulses=18, lag_compensation=True)


def test_task_pulses_are_the_default_and_the_option_overrides():
    task = make_task(P3, "ramp", duration_s=0.5, pulses=18)
    method = get_method("pursuit")
    assert method(P3, task).meta["pulses"] == 18
    assert method(P3, task, pulses=24).meta["pulses"] == 24


def test_rms_objective_keeps_the_pattern_order_and_bounds():
    profile = Profile.named("abs_sine", duration=0.35)
    greedy = qc.pursuit(P3, profile, pulses=20, tail=False)
    joint = qc.pursuit(P3, profile, pulses=20, tail=False, objective="rms")
    assert joint.deltas.tolist() == greedy.deltas.tolist()
    assert np.all(np.diff(joint.times) > 0) and joint.times[0] >= 0 and joint.times[-1] <= 0.35
    window = (0.0, 0.35)
    rms_greedy = qc.metrics.rms_error(P3, greedy, profile, window)
    rms_joint = qc.metrics.rms_error(P3, joint, profile, window)
    assert rms_joint == pytest.approx(joint.meta["rms_optimised_deg"], rel=1e-9)
    assert rms_greedy == pytest.approx(joint.meta["rms_targets_deg"], rel=1e-9)
    assert rms_joint < 0.5 * rms_greedy


def test_rms_objective_optimises_on_the_evaluation_plant():
    # the same optimiser run on the 2nd-order design model (no lag) is clearly worse on P3:
    # qc.pursuit(P3, objective="rms") must be optimising on P3 itself
    profile = Profile.named("half_triangle", duration=0.36)
    window = (0.0, 0.36)
    greedy = qc.pursuit(P3, profile, pulses=20, tail=False)
    joint = qc.pursuit(P3, profile, pulses=20, tail=False, objective="rms")
    on_design = optimise_timings(P2, greedy.times, greedy.deltas, 0, profile, window,
                                 bounds=window)
    assert on_design.rms_after < on_design.rms_before  # it did optimise, on P2
    design_on_p3 = qc.metrics.rms_error(
        P3, qc.Timeline.from_steps(on_design.times, greedy.deltas), profile, window)
    assert qc.metrics.rms_error(P3, joint, profile, window) < 0.5 * design_on_p3


@pytest.mark.parametrize("design", ["pursuit", "pwm_open_loop", "pwm_lqr"])
@pytest.mark.parametrize(("amplitude", "start", "target"),
                         [(1.5, 0, 1), (-0.5, 0, 1), (0.5, 1, 0), (-1.5, 4, 3)])
def test_profiles_leaving_the_increment_are_refused_up_front(design, amplitude, start, target):
    # before: InfeasiblePrimitiveError advising "more pulses", or an empty PWM command
    task = make_task(P3, "ramp", duration_s=0.3, start_level=start, target_level=target,
                     pulses=18, amplitude=amplitude)
    with pytest.raises(ValueError, match=r"leaves the increment .*amplitude .* is signed") as info:
        get_method(design)(P3, task)
    assert not isinstance(info.value, InfeasiblePrimitiveError)
    # a profile that overshoots by less than the slack (0.1 level) is still accepted
    qc.pursuit(P3, "ramp", duration_s=0.3, pulses=18, amplitude=1.05, tolerance=1.0)


def test_levels_outside_the_plant_are_refused():
    with pytest.raises(ValueError, match=r"target_level=-1 is outside the plant's levels \[0, 16\]"):
        qc.pursuit(P3, "ramp", duration_s=0.3, pulses=18, target_level=-1)


def test_infeasible_primitives_get_advice_that_fits_the_case():
    cv = Profile.named("constant_velocity", duration=0.08, velocity=8.0, units="degrees")
    with pytest.raises(InfeasiblePrimitiveError, match="use fewer pulses") as far:
        qc.pursuit(P3, cv, pulses=10, exposure=(0.0, 0.035), tolerance=0.0)
    assert far.value.required > far.value.achievable[1] > 0  # beyond one pulse's reach
    assert qc.pursuit(P3, cv, pulses=7, exposure=(0.0, 0.035)).meta["pulses"] == 7  # fewer: ok
    with pytest.raises(InfeasiblePrimitiveError, match="carried from earlier primitives"):
        qc.pursuit(P3, cv, pulses=9, exposure=(0.0, 0.035), tolerance=0.0)
    # |sin| in 250 ms: at its end eq 42's τθ̇_d puts the last target 0.126 level below Θ_k
    with pytest.raises(InfeasiblePrimitiveError, match="lies outside the increment") as out:
        qc.pursuit(P3, "abs_sine", duration_s=0.25, pulses=9)
    assert out.value.target == pytest.approx(-0.005 * 2 * math.pi / 0.25, rel=1e-6)


def test_scalar_callables_work_like_vectorised_ones():
    vectorised = qc.pursuit(P3, lambda t: 0.6407 * np.sin(np.pi * t / 0.407), duration_s=0.407,
                            pulses=20)
    scalar = qc.pursuit(P3, lambda t: 0.6407 * math.sin(math.pi * t / 0.407), duration_s=0.407,
                        pulses=20)  # before: a raw numpy TypeError
    np.testing.assert_allclose(scalar.times, vectorised.times, atol=1e-12)
    clipped = qc.pwm_lqr(P3, lambda t: 0.6407 * min(t / 0.3, 1.0), duration_s=0.36)
    assert clipped.final_level == 1


def test_shape_size_options_are_explicit():
    with pytest.raises(ValueError, match=r"amplitude=0.5 only apply to a named shape"):
        qc.pursuit(P3, lambda t: t, duration_s=0.3, pulses=18, amplitude=0.5)  # was ignored
    with pytest.raises(ValueError, match=r"units='degrees' only apply to a named shape"):
        qc.pwm_open_loop(P3, Profile.named("ramp", duration=0.3), pulses=18, units="degrees")
    with pytest.raises(ValueError, match=r"amplitude=8.0 does not apply to constant_velocity"):
        qc.pursuit(P3, "constant_velocity", duration_s=0.08, pulses=7, amplitude=8.0)
    with pytest.raises(ValueError, match=r"velocity=2.0 only applies to constant_velocity"):
        qc.pursuit(P3, "ramp", duration_s=0.3, pulses=18, velocity=2.0)
    by_velocity = qc.pursuit(P3, "constant_velocity", duration_s=0.08, pulses=7, velocity=8.0,
                             units="degrees", exposure=(0.0, 0.035))
    profile = Profile.named("constant_velocity", duration=0.08, velocity=8.0, units="degrees")
    assert by_velocity == qc.pursuit(P3, profile, pulses=7, exposure=(0.0, 0.035))
    down = qc.pursuit(P3, "half_sine", duration_s=0.407, pulses=20, start_level=1,
                      target_level=0, amplitude=-0.5)
    assert 0 <= down.levels.min() and down.levels.max() <= 1


def test_public_functions_document_parameters_and_returns():
    for function in (qc.pursuit, qc.pwm_open_loop, qc.pwm_lqr):
        doc = function.__doc__
        for section in ("Parameters\n    ----------", "Returns\n    -------", "Examples"):
            assert section in doc, (function.__name__, section)
        assert "{shared}" not in doc
        for name in ("profile", "duration", "start_level, target_level", "amplitude"):
            assert f"\n    {name}" in doc, (function.__name__, name)
    hints = typing.get_type_hints(reference_trajectory)
    assert set(hints) == {"a", "b", "c", "level", "rate", "times", "end", "return"}


def test_table13_algorithm1_beats_open_loop_pwm_on_the_varying_velocity_profiles(table13):
    for i in (2, 3, 4):
        ours, _ = _rms(table13[i], "Algorithm 1")
        pwm, _ = _rms(table13[i], "open-loop PWM")
        assert ours < pwm, i


def test_table13_best_of_algorithm1_and_rms_timings_reaches_the_thesis(table13):
    for i, thesis in THESIS_TABLE13.items():
        greedy, _ = _rms(table13[i], "Algorithm 1")
        joint, _ = _rms(table13[i], "Algorithm 1 + joint rms timings")
        assert joint <= greedy
        assert min(greedy, joint) <= thesis, (i, greedy, joint)


def test_table13_ramp_shortfall_is_the_midpoint_crossing(table13):
    # Algorithm 1 alone misses the thesis on the ramp (and loses to open-loop PWM there).
    # The midpoint primitive jc is a single step onto Θ_k+1, placed late so that the
    # response reaches its target t_on,jc+1 exactly; until then the level sits on Θ_k and
    # the response falls behind the rising ramp: the worst error is an *undershoot*
    # before that target, and the step's response overshoots afterwards (primitive jc+1)
    greedy, result = _rms(table13[1], "Algorithm 1")
    pwm, _ = _rms(table13[1], "open-loop PWM")
    assert greedy > THESIS_TABLE13[1] and greedy > pwm
    tl = result.command
    [jc] = tl.meta["midpoint_primitives"]
    period = 0.5 / 18
    t = (np.arange(5000) + 0.5) * 1e-4
    error = qc.simulate(P3, tl, t) - Profile.named("ramp", duration=0.5)(t)
    worst = int(np.argmax(np.abs(error)))
    assert error[worst] < 0 and (jc - 1) * period <= t[worst] < jc * period
    after = (t >= jc * period) & (t < (jc + 1) * period)
    assert np.max(error[after]) > 0.5 * abs(error[worst])  # the overshoot comes later
    near = (t >= (jc - 1) * period) & (t < (jc + 1) * period)
    share = np.sum(error[near] ** 2) / np.sum(error**2)
    assert share > 0.5  # 2 of 18 primitives carry most of the squared error


def test_table13_pwm_lqr_switches_far_more(table13):
    for i in THESIS_TABLE13:
        _, ours = _rms(table13[i], "Algorithm 1")
        _, lqr = _rms(table13[i], "PWM-LQR 1 kHz")
        assert lqr.metrics["n_switches"] > 5 * ours.metrics["n_switches"]


def test_tables14_15_tail_settles_sooner_with_fewer_switches():
    result = qc.run_scenario(qc.load_scenario(SCENARIOS / "table14_tests5_10.yaml"))
    assert result.success
    for test in range(5, 11):
        tail = result.get(f"test {test}", "tracking + tail")
        only = result.get(f"test {test}", "tracking only")
        assert tail.metrics["residual_vibration"] <= 0.01
        assert tail.metrics["settling_time_ms"] < only.metrics["settling_time_ms"]
        assert tail.metrics["n_switches"] < only.metrics["n_switches"]
        assert tail.command.final_level == only.command.final_level == 1


def test_fig73_slow_ramp_pwm_lqr_needs_an_order_of_magnitude_more_switches():
    scenario = qc.load_scenario(SCENARIOS / "fig73_slow_ramp.yaml")
    plant = scenario.plant
    # the ramp is a tenth of the step response's x_p / t_p (Fig 72), computed independently
    t_peak = np.pi / plant.damped_frequency
    x_peak = float(plant.step_response(t_peak)) * plant.degrees_per_level
    task = scenario.cases[0][1]
    assert task.profile.derivative(0.1) == pytest.approx(x_peak / t_peak / 10, rel=2e-3)
    result = qc.run_scenario(scenario)
    ours = result.get(task.label, "proposed (Algorithm 1 + tail)")
    lqr = result.get(task.label, "PWM-LQR 1 kHz")
    assert lqr.metrics["n_switches"] >= 10 * ours.metrics["n_switches"]
    assert lqr.metrics["rms_error_deg"] < 0.005  # it does track (Fig 73a)


def test_tracking_at_8_deg_s_then_settling():
    result = qc.run_scenario(qc.load_scenario(SCENARIOS / "tracking_8deg_s.yaml"))
    ours = result.results[0]
    assert ours.success and ours.command.final_level == 1
    assert ours.metrics["residual_vibration"] <= 0.01
    pwm = result.get(ours.case, "open-loop PWM")
    assert ours.metrics["rms_error_deg"] < pwm.metrics["rms_error_deg"]
    assert ours.metrics["settling_time_ms"] < pwm.metrics["settling_time_ms"]


TABLE = [0.0, 0.833, 1.5, 2.1, 2.6, 3.0, 3.4, 3.8, 4.2, 4.6, 5.0, 5.4, 5.8, 6.2, 6.6, 7.0, 7.4]


def _scenario(plant: str, start: int, target: int, profile: str, methods: str = "[pursuit]",
              pulses: int = 20):
    return parse_scenario(f"""
version: 1
plant: {plant}
task: {{kind: pursuit, duration_s: 0.407, start_level: {start}, target_level: {target},
        profile: {profile}, pulses: {pulses}}}
methods: {methods}
""")


@pytest.mark.parametrize("profile", ["{shape: half_sine}", "{shape: constant_velocity}",
                                     "{shape: ramp, amplitude: 0.5}"])
@pytest.mark.parametrize(("start", "target"), [(0, 1), (1, 0), (3, 4), (5, 4)])
def test_scenarios_size_named_shapes_like_the_python_api(profile, start, target):
    # review 5b: a scenario defaulted to +1 level (a 1 -> 0 scenario failed every method)
    # and took Ψ for a level of a measured table (0.6407 instead of the increment's step)
    spec = yaml.safe_load(profile)
    options = {k: v for k, v in spec.items() if k != "shape"}
    if target < start:
        options = {k: -v for k, v in options.items()}
    for plant_yaml, plant in (("{preset: thesis_third_order}", P3),
                              ("{order: 2, natural_frequency_hz: 14.4, damping_ratio: 0.19, "
                               f"level_angles_deg: {TABLE}}}",
                               qc.Plant.thesis().replace(level_angles_deg=TABLE))):
        scenario = _scenario(plant_yaml, start, target,
                             yaml.safe_dump({**spec, **options}, default_flow_style=True).strip())
        task = scenario.cases[0][1]
        api = make_task(plant, spec["shape"], duration_s=0.407, start_level=start,
                        target_level=target, **options)
        t = np.linspace(0.0, 0.407, 41)
        np.testing.assert_array_equal(task.profile(t), api.profile(t))
        step = abs(float(plant.angle_of_level(target) - plant.angle_of_level(start)))
        size = options.get("amplitude", 1.0 if target > start else -1.0)
        if spec["shape"] != "constant_velocity":  # the peak is `size` levels of this increment
            assert np.max(np.abs(task.profile(np.linspace(0, 0.407, 4071)))) == pytest.approx(
                abs(size) * step, rel=1e-6)


def test_a_downward_scenario_runs_every_method_as_the_api_does():
    scenario = _scenario("{preset: thesis_third_order}", 1, 0, "{shape: half_sine}",
                         "[pursuit, pwm_open_loop, pwm_lqr]")
    result = qc.run_scenario(scenario)
    assert result.success, [r.error for r in result.results]
    ours = result.results[0].command
    assert ours == qc.pursuit(P3, "half_sine", duration_s=0.407, pulses=20, start_level=1,
                              target_level=0)
    assert ours.final_level == 0 and 0 <= ours.levels.min() and ours.levels.max() <= 1


def test_scenario_pulses_error_names_the_field():
    with pytest.raises(ScenarioError, match=r"task\.pulses: -1 must be a positive integer"):
        _scenario("{preset: thesis}", 0, 1, "{shape: ramp}", pulses=-1)
    with pytest.raises(ValueError, match=r"^amplitude=nan must be a finite number"):
        qc.pursuit(P3, "ramp", duration_s=0.5, pulses=18, amplitude=float("nan"))


def test_eq_61_advice_tells_the_profile_from_the_lag_term():
    # review 5b: a 2nd-order plant (no lag term) was told that eq 42 pushed the target out
    with pytest.raises(InfeasiblePrimitiveError, match=r"because the profile itself does: it "
                                                       r"overshoots the level") as own:
        qc.pursuit(P2, "ramp", duration_s=0.5, pulses=18, amplitude=1.05)
    message = str(own.value)
    assert "lag_compensation=False" not in message and "amplitude of at most one level" in message
    assert own.value.target == own.value.profile_target == pytest.approx(1.05)
    # the tolerance the message names accepts the miss
    needed = float(re.search(r"tolerance >= ([0-9.e-]+)", message).group(1))
    assert needed == pytest.approx(own.value.shortfall, rel=1e-3)
    accepted = qc.pursuit(P2, "ramp", duration_s=0.5, pulses=18, amplitude=1.05,
                          tolerance=needed * 1.001)
    assert accepted.meta["target_misses"][-1][0] == 18
    # third order: the profile overshoots, and eq 42 adds τθ̇_d on top
    with pytest.raises(InfeasiblePrimitiveError, match=r"because the profile itself does "
                                                       r"\(x = 1.0500 without the eq 42 lag"):
        qc.pursuit(P3, "ramp", duration_s=0.5, pulses=18, amplitude=1.05)
    # the lag term alone: |sin| in 250 ms ends on Θ_k, eq 42 puts the target below it
    with pytest.raises(InfeasiblePrimitiveError, match=r"the profile itself does not \(x = "
                                                       r"0.0000\).*lag_compensation=False") as lag:
        qc.pursuit(P3, "abs_sine", duration_s=0.25, pulses=9)
    assert lag.value.profile_target == pytest.approx(0.0, abs=1e-12)
    # a plain callable handed to `track` has no lag-free form: neutral wording
    t_on = np.arange(18) * 0.5 / 18
    with pytest.raises(InfeasiblePrimitiveError, match="bring the desired motion within the level"):
        track(P2, lambda t: np.minimum(1.05 * t / 0.5, 1.05), t_on, t_on + 0.5 / 18)
