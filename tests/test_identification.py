"""qc.identify (§3.2.1, Fig 9; §3.2.2): accuracy, interval coverage, 3rd order, several moves,
and cross-checks against fits that share no code with it (scipy curve_fit on eq 6 written out
here, python-control's step response of the identified transfer function)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import qcontrol as qc
from qcontrol.identification import split_moves
from qcontrol.identification.moves import level_table

TRUTH = qc.Plant.second_order(14.4, 0.19)          # 0.6407 deg/level: the 2nd-order thesis plant
T = np.arange(0.0, 1.0, 1e-3)                     # 1 kHz for 1 s
NOISE = 0.01                                      # deg, Gaussian


def _step(plant=TRUTH, levels=4, at=0.1, seed=0, noise=NOISE, t=T):
    rng = np.random.default_rng(seed)
    y = qc.simulate(plant, qc.Timeline(times=[at], deltas=[levels], initial_level=max(0, -levels)), t)
    return y + rng.normal(0.0, noise, t.size)


def test_recovers_fn_zeta_within_1_percent_and_gain_within_half_a_percent():
    """The issue's figure: a simulated 4-level step with 0.01 deg noise at 1 kHz."""
    for seed in range(3):
        fit = qc.identify(T, _step(seed=seed), step_levels=4)
        assert fit.natural_frequency_hz == pytest.approx(14.4, rel=0.01)
        assert fit.damping_ratio == pytest.approx(0.19, rel=0.01)
        assert fit.gain_deg_per_level == pytest.approx(0.6407, rel=0.005)
        assert fit.start_time_s == pytest.approx(0.1, abs=2e-4)
        assert fit.residual_rms_deg == pytest.approx(NOISE, rel=0.1)  # white noise is left


@pytest.mark.parametrize("at", [0.0, 0.003, 0.7])
def test_the_step_may_start_anywhere_in_the_record(at):
    """At the first sample (no rest before it), or with only 0.3 s of ringing recorded."""
    fit = qc.identify(T, _step(at=at, seed=5), step_levels=4)
    assert fit.start_time_s == pytest.approx(at, abs=3e-4)
    assert fit.natural_frequency_hz == pytest.approx(14.4, rel=0.01)
    assert fit.damping_ratio == pytest.approx(0.19, rel=0.01)


def test_noise_free_fit_is_exact_up_and_down_with_an_offset():
    for levels in (4, -3):
        y = _step(levels=levels, noise=0.0) + 1.25           # encoder zero at 1.25 deg
        fit = qc.identify(T, y, step_levels=levels)
        assert fit.natural_frequency_hz == pytest.approx(14.4, rel=1e-7)
        assert fit.damping_ratio == pytest.approx(0.19, rel=1e-7)
        assert fit.gain_deg_per_level == pytest.approx(0.6407, rel=1e-7)
        assert fit.offset_deg == pytest.approx(1.25, abs=1e-7)
        assert fit.residual_rms_deg < 1e-8


def test_the_model_is_qcontrol_simulate_of_the_identified_plant():
    fit = qc.identify(T, _step(), step_levels=4)
    expected = qc.simulate(fit.plant, fit.timeline, T) + fit.offset_deg
    np.testing.assert_allclose(fit.model(T), expected, rtol=0, atol=1e-12)
    assert fit.residual_rms_deg == pytest.approx(math.sqrt(np.mean((expected - fit.angles) ** 2)))
    assert not fit.times.flags.writeable and not fit.angles.flags.writeable


@pytest.mark.slow
def test_95_percent_intervals_cover_the_truth_in_at_least_90_percent_of_50_trials():
    truth = {"natural_frequency_hz": 14.4, "damping_ratio": 0.19, "gain_deg_per_level": 0.6407,
             "start_time_s": 0.1, "offset_deg": 0.0}
    hits = dict.fromkeys(truth, 0)
    for seed in range(50):
        fit = qc.identify(T, _step(seed=100 + seed), step_levels=4)
        for name, value in truth.items():
            lo, hi = fit.intervals[name]
            hits[name] += lo <= value <= hi
    assert all(count >= 45 for count in hits.values()), hits
    # and the intervals are not vacuous: a width of a few standard errors of 1e-3 relative
    assert np.diff(fit.intervals["natural_frequency_hz"])[0] < 0.005 * 14.4


def test_intervals_scale_with_the_noise():
    narrow = qc.identify(T, _step(noise=0.002), step_levels=4)
    wide = qc.identify(T, _step(noise=0.02), step_levels=4)
    ratio = wide.standard_errors["damping_ratio"] / narrow.standard_errors["damping_ratio"]
    assert ratio == pytest.approx(10.0, rel=0.25)


def test_third_order_recovers_tau():
    p3 = qc.Plant.thesis(order=3)                      # 11.4 Hz, zeta 0.19, tau 5 ms
    y = _step(plant=p3, seed=4)
    fit = qc.identify(T, y, order=3, step_levels=4)
    assert fit.order == 3
    assert fit.time_constant_s == pytest.approx(0.005, rel=0.1)
    lo, hi = fit.intervals["time_constant_s"]
    assert lo < 0.005 < hi
    assert fit.natural_frequency_hz == pytest.approx(11.4, rel=0.01)
    assert fit.damping_ratio == pytest.approx(0.19, rel=0.01)
    exact = qc.identify(T, _step(plant=p3, noise=0.0), order=3, step_levels=4)
    assert exact.time_constant_s == pytest.approx(0.005, rel=1e-6)
    # a 2nd-order model cannot explain the lag: its residual stays well above the noise
    assert qc.identify(T, y, order=2, step_levels=4).residual_rms_deg > 1.3 * fit.residual_rms_deg


def test_any_switching_command_with_its_timeline():
    command = qc.saccade(qc.Plant.thesis(), 0, 4).shifted(0.1)  # MSDSVS: barely rings
    y = qc.simulate(TRUTH, command, T) + np.random.default_rng(7).normal(0, NOISE, T.size)
    fit = qc.identify(T, y, timeline=command)
    assert fit.start_time_s is None and fit.timeline is command
    for name, value in (("natural_frequency_hz", 14.4), ("damping_ratio", 0.19),
                        ("gain_deg_per_level", 0.6407)):
        lo, hi = fit.intervals[name]
        assert lo < value < hi, name
    assert fit.natural_frequency_hz == pytest.approx(14.4, rel=0.01)


@pytest.mark.slow
def test_several_moves_recover_the_amplitude_dependent_plant_and_level_table():
    """§3.2.2: 14.4 Hz for moves below 77 % of full stroke, 16.1 Hz for a full-stroke move;
    the angles of the rest levels (a level table, Fig 71) are fitted, not assumed linear."""
    table = level_table([4, 8, 16], [2.5, 5.3, 11.0], 0, 16)
    truth = qc.Plant.second_order(14.4, 0.19, large_stroke_frequency_hz=16.1,
                                  level_angles_deg=table)
    command = qc.Timeline(times=[0.1, 0.8, 1.5, 2.2], deltas=[4, -4, 16, -8])
    t = np.arange(0.0, 2.9, 1e-3)
    y = sum(qc.simulate(truth, move, t) - truth.angle_of_level(move.initial_level)
            for move in split_moves(command, 0.1))  # each move on the plant its amplitude picks
    y = y + np.random.default_rng(3).normal(0.0, NOISE, t.size)
    fit = qc.identify(t, y, timeline=command)
    assert fit.natural_frequency_hz == pytest.approx(14.4, rel=0.002)
    assert fit.large_stroke_frequency_hz == pytest.approx(16.1, rel=0.002)
    assert fit.damping_ratio == pytest.approx(0.19, rel=0.01)
    assert fit.plant.for_command(qc.Timeline.step(0, 16)).natural_frequency_hz == \
        fit.large_stroke_frequency_hz
    angles = np.asarray(fit.plant.level_angles_deg)
    np.testing.assert_allclose(angles[[4, 8, 16]], [2.5, 5.3, 11.0], atol=0.005)
    assert fit.gain_deg_per_level == pytest.approx(11.0 / 16, rel=0.002)
    for level, angle in ((4, 2.5), (8, 5.3), (16, 11.0)):
        lo, hi = fit.intervals[f"level_angle_deg[{level}]"]
        assert lo < angle < hi
    # one linear plant for every move cannot do as well
    single = qc.identify(t, y, timeline=command, move_gap_s=10.0)
    assert single.residual_rms_deg > 3 * fit.residual_rms_deg


def _eq6(t, fn, zeta, psi, offset, start, levels=4):
    """Eq 6 written out, independent of qcontrol: Ψ n (1 − e^{−ζωn τ}(cos ωd τ + ζ/√(1−ζ²) sin ωd τ))."""
    wn = 2 * np.pi * fn
    wd = wn * np.sqrt(1 - zeta**2)
    tau = np.maximum(t - start, 0.0)
    h = 1 - np.exp(-zeta * wn * tau) * (np.cos(wd * tau) + zeta / np.sqrt(1 - zeta**2) * np.sin(wd * tau))
    return offset + psi * levels * np.where(t >= start, h, 0.0)


def test_agrees_with_an_independent_curve_fit_of_eq_6():
    from scipy.optimize import curve_fit

    y = _step(seed=11)
    fit = qc.identify(T, y, step_levels=4)
    popt, pcov = curve_fit(_eq6, T, y, p0=[13.0, 0.25, 0.6, 0.0, 0.098])
    names = ("natural_frequency_hz", "damping_ratio", "gain_deg_per_level", "offset_deg",
             "start_time_s")
    for k, name in enumerate(names):
        value = {"natural_frequency_hz": fit.natural_frequency_hz, "damping_ratio": fit.damping_ratio,
                 "gain_deg_per_level": fit.gain_deg_per_level, "offset_deg": fit.offset_deg,
                 "start_time_s": fit.start_time_s}[name]
        se = math.sqrt(pcov[k, k])
        assert value == pytest.approx(popt[k], abs=0.05 * se), name      # same optimum
        assert fit.standard_errors[name] == pytest.approx(se, rel=0.02), name  # same covariance


def test_python_control_step_response_of_the_identified_plant_matches_the_data():
    import control

    y = _step(seed=12)
    fit = qc.identify(T, y, step_levels=4)
    after = T >= fit.start_time_s
    shifted = T[after] - fit.start_time_s
    _, h = control.step_response(fit.plant.to_transfer_function(), shifted)
    model = fit.offset_deg + 4 * np.asarray(h).reshape(-1)
    rms = float(np.sqrt(np.mean((model - y[after]) ** 2)))
    assert rms == pytest.approx(NOISE, rel=0.1)  # only the noise is left


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"order": 4}, r"order=4 must be 2 or 3"),
    ({"step_levels": 0}, r"step_levels=0 must be a nonzero"),
    ({"step_levels": 2.0}, r"step_levels=2.0 must be an integer"),
    ({"step_levels": -4}, r"the step goes up but step_levels=-4"),
    ({"confidence": 1.0}, r"confidence=1.0 must be in \(0, 1\)"),
    ({"move_gap_s": 0}, r"move_gap_s=0.0 must be > 0"),
])
def test_bad_arguments_are_named(kwargs, match):
    with pytest.raises(ValueError, match=match):
        qc.identify(T, _step(), **kwargs)


def test_bad_samples_are_named():
    y = _step()
    with pytest.raises(ValueError, match=r"angles\[5\]=nan is not finite"):
        qc.identify(T, np.where(np.arange(T.size) == 5, np.nan, y))
    with pytest.raises(ValueError, match=r"times must increase strictly: times\[2\]"):
        qc.identify(np.r_[0.0, 0.1, 0.1, T[3:]], y)
    with pytest.raises(ValueError, match="times has 1000 samples but angles has 999"):
        qc.identify(T, y[1:])
    with pytest.raises(ValueError, match="no step found"):
        qc.identify(T, np.random.default_rng(0).normal(0, NOISE, T.size))
    short = T < 0.16
    with pytest.raises(ValueError, match="at least one period"):
        qc.identify(T[short], y[short])
    with pytest.raises(TypeError, match="timeline="):
        qc.identify(T, y, timeline=[0.1])
    with pytest.raises(ValueError, match="no events"):
        qc.identify(T, y, timeline=qc.Timeline(times=[], deltas=[]))


def test_plot_shows_data_model_and_residual():
    from qcontrol.plots import identification_figure

    fit = qc.identify(T, _step(), step_levels=4)
    fig = identification_figure(fit)
    top, bottom = fig.axes
    assert "14.4" in top.get_legend().get_texts()[1].get_text()
    residual = bottom.lines[0].get_ydata()
    np.testing.assert_allclose(residual, fit.angles - fit.model(fit.times))


def test_intervals_contain_their_estimate_and_an_undetermined_tau_is_unbounded():
    """A 2nd-order step fitted with order=3: τ runs to the plant's lower limit, where the data no
    longer move it; its interval must not be the zero-width pseudo-inverse artefact (which did
    not even contain the reported τ), and every interval contains the value reported."""
    fit = qc.identify(T, _step(seed=0), order=3, step_levels=4)
    assert fit.intervals["time_constant_s"] == (-math.inf, math.inf)
    assert fit.standard_errors["time_constant_s"] == math.inf
    for name in ("natural_frequency_hz", "damping_ratio", "gain_deg_per_level", "offset_deg",
                 "start_time_s", "time_constant_s"):
        lo, hi = fit.intervals[name]
        assert lo <= getattr(fit, name) <= hi, name
    lo, hi = fit.intervals["natural_frequency_hz"]     # the determined ones stay finite
    assert 0 < hi - lo < 0.01 * 14.4


def test_a_step_down_identifies_a_plant_on_the_levels_it_used():
    """A bare step down is modelled as |n| -> 0: the identified plant keeps the actuator's
    0..16 range (it was -n..16, so a design on it could command levels below 0)."""
    fit = qc.identify(T, _step(levels=-3, noise=0.0), step_levels=-3)
    assert (fit.plant.min_level, fit.plant.max_level) == (0, 16)
    assert (fit.timeline.initial_level, fit.timeline.final_level) == (3, 0)
    assert fit.timeline.min_level == 0
    assert fit.gain_deg_per_level == pytest.approx(0.6407, rel=1e-7)
