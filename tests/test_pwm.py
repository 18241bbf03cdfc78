"""PWM baselines: open-loop PWM (Table 13) and PWM-quantized LQR (Fig 73)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.linalg import solve_discrete_are
from scipy.signal import cont2discrete

import qcontrol as qc
import qcontrol.synth.pwm as pwm
import qcontrol.synth.pwm.lqr as pwm_lqr_module
from qcontrol.profiles import Profile
from qcontrol.synth import get_method
from qcontrol.synth.pwm import DEFAULT_WEIGHT_POSITION

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"

P2 = qc.Plant.thesis()
P3 = qc.Plant.thesis(order=3)


def test_open_loop_widths_are_linear_in_the_targets():
    # ramp of one level over 0.5 s with 10 pulses: duty_j = x(t_on,j+1) = j/10
    tl = qc.pwm_open_loop(P2, "ramp", duration_s=0.5, pulses=10)
    period = 0.05
    times, deltas = tl.times, tl.deltas
    ons, offs = times[deltas > 0], times[deltas < 0]
    np.testing.assert_allclose(ons, period * np.arange(10), atol=1e-15)  # eq 45 grid
    np.testing.assert_allclose(offs - ons[:9], period * np.arange(1, 10) / 10, atol=1e-15)
    assert tl.final_level == 1  # the 10th pulse is full width and merges with the hold
    assert times[-1] == pytest.approx(0.45)


def test_open_loop_uses_the_same_pulses_as_pursuit_and_ignores_dynamics():
    profile = Profile.named("half_sine", duration=0.407, amplitude=0.8)  # duty stays < 1
    pwm = qc.pwm_open_loop(P3, profile, pulses=20)
    ours = qc.pursuit(P3, profile, pulses=20)
    assert pwm.n_switches == 2 * 19 and pwm.meta["pulses"] == ours.meta["pulses"] == 20
    lagged = qc.pwm_open_loop(P3, profile, pulses=20, lag_compensation=True)
    widths = np.diff(pwm.times)[::2]
    lagged_widths = np.diff(lagged.times)[::2]
    rate = profile.derivative(np.arange(1, 20) * 0.407 / 20)  # at the targets t_on,j+1
    np.testing.assert_allclose(lagged_widths - widths,
                               0.407 / 20 * 0.005 * rate / P3.degrees_per_level, atol=1e-12)


def test_lqr_tracks_the_slow_ramp_with_high_frequency_switching():
    profile = Profile.named("ramp", duration=0.229)
    tl = qc.pwm_lqr(P2, profile)
    levels = np.concatenate(([0], tl.levels))
    assert levels.min() == 0 and levels.max() == 1  # quantized within the increment
    rms = qc.metrics.rms_error(P2, tl, profile, (0.0, 0.229))
    assert rms < 0.005
    assert tl.n_switches > 200
    # no pulse shorter than the 10 us tick of the 100 kHz controller
    assert qc.metrics.max_unit_switching_rate(tl) <= 1e5 * (1 + 1e-9)
    assert np.min(np.diff(tl.times)) >= 1e-5 - 1e-12


def _level_model(plant):
    """(A, B, C) from level to level coordinate, written here from eqs 5 and 40."""
    wn, zeta = plant.natural_frequency, plant.damping_ratio
    if plant.time_constant_s is None:
        return (np.array([[0.0, 1.0], [-wn**2, -2 * zeta * wn]]), np.array([[0.0], [wn**2]]),
                np.array([[1.0, 0.0]]))
    tau = plant.time_constant_s  # states: lagged input, output, its rate
    a = np.array([[-1 / tau, 0.0, 0.0], [0.0, 0.0, 1.0], [wn**2, -wn**2, -2 * zeta * wn]])
    return a, np.array([[1 / tau], [0.0], [0.0]]), np.array([[0.0, 1.0, 0.0]])


@pytest.mark.parametrize("plant", [P2, P3], ids=["2nd", "3rd"])
def test_lqr_gain_is_the_dlqr_of_the_documented_q_and_r(plant):
    # independently: ZOH (scipy) and the discrete Riccati equation, Q = w CᵀC, R = 1
    tl = qc.pwm_lqr(plant, "half_sine", duration_s=0.407)
    gain = np.asarray(tl.meta["lqr_gain"]).reshape(1, -1)
    a, b, c = _level_model(plant)
    ad, bd, *_ = cont2discrete((a, b, c, np.zeros((1, 1))), 1e-3, method="zoh")
    q = tl.meta["weight_position"] * c.T @ c
    r = np.array([[tl.meta["weight_input"]]])
    assert tl.meta["weight_position"] == DEFAULT_WEIGHT_POSITION and r[0, 0] == 1.0
    s = solve_discrete_are(ad, bd, q, r)
    expected = np.linalg.solve(r + bd.T @ s @ bd, bd.T @ s @ ad)
    np.testing.assert_allclose(gain, expected, rtol=1e-6)
    closed = ad - bd @ gain
    assert np.max(np.abs(np.linalg.eigvals(closed))) < np.max(np.abs(np.linalg.eigvals(ad))) < 1


def test_lqr_feedback_is_applied(monkeypatch):
    # with K = 0 the loop is open (feed-forward u_ref only) and tracking degrades
    profile = Profile.named("half_sine", duration=0.407)
    window = (0.0, 0.407)
    closed = qc.metrics.rms_error(P3, qc.pwm_lqr(P3, profile), profile, window)
    monkeypatch.setattr(pwm_lqr_module, "lqr_gain", lambda plant, **kw: np.zeros((1, 3)))
    opened = qc.pwm_lqr(P3, profile)
    assert opened.meta["lqr_gain"] == (0.0, 0.0, 0.0)
    assert qc.metrics.rms_error(P3, opened, profile, window) > 3 * closed


def test_default_weight_is_the_documented_rule_and_lqr_switches_far_more():
    # rule (pwm.py, docs/pursuit.md): the weight of the decade grid with the smallest mean
    # RMS over the four Table 13 profiles on the 3rd-order plant; R = 1
    sweeps, ours = [], []
    for i in range(1, 5):
        scenario = qc.load_scenario(SCENARIOS / f"table13_test{i}.yaml")
        task = scenario.cases[0][1]
        sweeps.append(pwm.lqr_weight_sweep(scenario.plant, task))
        ours.append(get_method("pursuit")(scenario.plant, task).n_switches)
    assert pwm.WEIGHT_GRID == (1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6)
    mean = np.mean([sw.rms_deg for sw in sweeps], axis=0)
    assert pwm.WEIGHT_GRID[int(np.argmin(mean))] == DEFAULT_WEIGHT_POSITION
    at_default = pwm.WEIGHT_GRID.index(DEFAULT_WEIGHT_POSITION)
    for sweep, n in zip(sweeps, ours, strict=True):  # the docs' "order of magnitude" claim
        assert sweep.switches[at_default] >= 10 * n
    # ... which holds for this tuning, not for every one: saturated weights go bang-bang
    assert min(sw.switches[-1] for sw in sweeps) < max(ours)


def test_level_table_plants_are_tracked_in_the_level_coordinate():
    # a measured table whose first level is 0.833 deg is, within 0 -> 1, the linear map
    # with Ψ = 0.833: every method must give the same command on both
    base = qc.Plant.thesis(order=3)
    table = (0.0, 0.833, *(0.833 + 0.6 * np.arange(1, 16)).tolist())
    tabled = base.replace(level_angles_deg=table)
    linear = base.replace(degrees_per_level=0.833)
    profile = Profile.named("half_sine", duration=0.407, units="degrees", amplitude=0.833)
    for design in (qc.pwm_lqr, lambda p, f: qc.pwm_open_loop(p, f, pulses=20),
                   lambda p, f: qc.pursuit(p, f, pulses=20)):
        a, b = design(tabled, profile), design(linear, profile)
        assert a.deltas.tolist() == b.deltas.tolist()
        np.testing.assert_allclose(a.times, b.times, atol=1e-12)
    lqr = qc.pwm_lqr(tabled, profile)
    assert qc.metrics.rms_error(tabled, lqr, profile, (0.0, 0.407)) < 0.01
    # a named shape in levels is a level of *this* increment (0.833 deg here)
    named = qc.pwm_lqr(tabled, "half_sine", duration_s=0.407)
    np.testing.assert_allclose(named.times, lqr.times, atol=1e-12)


def test_baselines_take_the_shape_size_and_refuse_profiles_outside_the_increment():
    half = qc.pwm_open_loop(P3, "half_sine", duration_s=0.407, pulses=20, amplitude=0.4)
    full = qc.pwm_open_loop(P3, "half_sine", duration_s=0.407, pulses=20, amplitude=0.8)
    np.testing.assert_allclose(np.diff(half.times)[::2], np.diff(full.times)[::2] / 2, atol=1e-12)
    degrees = qc.pwm_lqr(P3, "ramp", duration_s=0.3, amplitude=0.6407, units="degrees")
    assert degrees.times.tolist() == qc.pwm_lqr(P3, "ramp", duration_s=0.3).times.tolist()
    for design in (lambda **kw: qc.pwm_open_loop(P3, "ramp", duration_s=0.3, pulses=18, **kw),
                   lambda **kw: qc.pwm_lqr(P3, "ramp", duration_s=0.3, **kw)):
        for kwargs in ({"amplitude": 1.5}, {"amplitude": -0.5},
                       {"amplitude": 0.5, "start_level": 1, "target_level": 0}):
            with pytest.raises(ValueError, match="leaves the increment"):
                design(**kwargs)  # before: an empty open-loop command, or a clipped LQR


def test_lqr_feedback_beats_open_loop_pwm_on_table13_profiles():
    for shape, duration, pulses in (("half_triangle", 0.36, 20), ("abs_sine", 0.35, 20)):
        profile = Profile.named(shape, duration=duration)
        lqr = qc.pwm_lqr(P3, profile)
        pwm = qc.pwm_open_loop(P3, profile, pulses=pulses)
        window = (0.0, duration)
        assert qc.metrics.rms_error(P3, lqr, profile, window) < qc.metrics.rms_error(
            P3, pwm, profile, window)


def test_lqr_options_are_validated():
    with pytest.raises(ValueError, match=r"tick_s=0.002 must be in \(0, 1/sample_rate_hz"):
        qc.pwm_lqr(P2, "ramp", duration_s=0.2, tick_s=0.002)
    with pytest.raises(ValueError, match="sample_rate_hz: 10.0 must be >= 50.0"):
        qc.pwm_lqr(P2, "ramp", duration_s=0.2, sample_rate_hz=10.0)
    with pytest.raises(ValueError, match="pulses=None and the task sets no pulses"):
        qc.pwm_open_loop(P2, "ramp", duration_s=0.2)


@pytest.mark.parametrize("duration", [0.2295, 0.2305, 0.22951])
def test_lqr_covers_durations_that_are_not_whole_samples(duration):
    # review 5b: 0.2295 raised "times must increase strictly", 0.2305 stopped at 0.230
    tl = qc.pwm_lqr(P2, "ramp", duration_s=duration)
    samples = math.ceil(duration * 1000 - 1e-9)
    assert tl.meta["samples"] == samples  # the last, partial sample ends at `duration`
    assert tl.meta["last_sample_s"] == pytest.approx(duration - (samples - 1) * 1e-3, abs=1e-12)
    assert tl.times[-1] <= duration and tl.final_level == 1
    ramp = Profile.named("ramp", duration=duration)
    assert qc.metrics.rms_error(P2, tl, ramp, (0.0, duration)) < 0.005


def test_lqr_partial_last_sample_leaves_the_earlier_samples_alone():
    # feedback is causal: the same motion cut at 230.5 ms or 231.5 ms gives the same
    # command until the reference's end effects (a few 0.1 ms finite differences)
    short, long = (qc.pwm_lqr(P2, "constant_velocity", duration_s=d, velocity=2.5, units="degrees")
                   for d in (0.2305, 0.2315))
    early = short.times < 0.228
    np.testing.assert_array_equal(short.times[early], long.times[long.times < 0.228])
    np.testing.assert_array_equal(short.deltas[early], long.deltas[long.times < 0.228])
    assert (short.meta["samples"], long.meta["samples"]) == (231, 232)


def test_lqr_refuses_a_duration_shorter_than_one_sample():
    with pytest.raises(ValueError, match=r"duration=0.0005 s is shorter than one controller "
                                         r"sample \(1/sample_rate_hz = 0.001 s\)"):
        qc.pwm_lqr(P2, "ramp", duration_s=0.0005)  # was an IndexError
    assert qc.pwm_lqr(P2, "ramp", duration_s=0.0015).meta["samples"] == 2


@pytest.mark.parametrize("design", ["pwm_open_loop", "pwm_lqr"])
def test_baselines_hold_the_nearer_end_unless_told_the_target(design):
    def run(shape, **options):
        return getattr(qc, design)(P3, shape, duration_s=0.407, **options,
                                   **({"pulses": 20} if design == "pwm_open_loop" else {}))

    near, aimed = run("half_sine"), run("half_sine", settle_level="target")
    assert near.meta["settle_level"] == "nearest" and aimed.meta["settle_level"] == "target"
    assert near.final_level == 0 and aimed.final_level == 1  # the half sine ends on Θ_k
    before = near.times < 0.407  # the same command until the hold at the motion's end
    np.testing.assert_array_equal(aimed.times[aimed.times < 0.407], near.times[before])
    np.testing.assert_array_equal(aimed.deltas[aimed.times < 0.407], near.deltas[before])
    assert run("ramp").final_level == run("ramp", settle_level="target").final_level == 1
    with pytest.raises(ValueError, match="settle_level: 'start' is not allowed"):
        run("ramp", settle_level="start")


@pytest.mark.parametrize("design", [qc.pwm_open_loop, qc.pwm_lqr])
def test_baselines_refuse_a_callable_of_the_wrong_shape(design):
    # review 5b: "setting an array element with a sequence." from numpy
    with pytest.raises(ValueError, match=r"profile: the callable returned shape \(3, 1\) for "
                                         r"times of shape \(3,\)"):
        design(P3, lambda t: 0.6 * np.sin(np.pi * np.asarray(t) / 0.407)[..., None],
               duration_s=0.407, **({"pulses": 20} if design is qc.pwm_open_loop else {}))
