"""Algorithm 1 (eqs 45-61): equivalent impulse, OFF instants, midpoint switch, eq 61, bounds.

Independent references: the plant's closed-form step response and the foundation's exact
``level_response`` (modal superposition), and a naive Algorithm 1 written here that
re-simulates the whole command for every root-finder evaluation.
"""

from __future__ import annotations

import collections
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq

import qcontrol as qc
from qcontrol.profiles import Profile
from qcontrol.simulate import level_response
from qcontrol.synth.pursuit import (
    InfeasiblePrimitiveError,
    equivalent_impulse,
    make_task,
    max_displacement,
    primitive_response,
    track,
)
from qcontrol.synth.pursuit.targets import check_control_frequency, desired_motion, on_grid

P3 = qc.Plant.thesis(order=3)
P2 = P3.second_order_part()
TABLE13 = [("ramp", 0.5, 18), ("half_triangle", 0.36, 20), ("half_sine", 0.407, 20),
           ("abs_sine", 0.35, 20)]


def _steps_response(plant, steps, t):
    """Σ A·h(t − tᵢ) with the plant's own closed-form step response (eq 43)."""
    return sum(a * plant.step_response(t - ti) for ti, a in steps)


def _algorithm1(shape, duration, pulses, lag=True):
    task = make_task(P3, shape, duration_s=duration, pulses=pulses)
    desired = desired_motion(P3, task, lag_compensation=lag)
    t_on, t_target = on_grid(duration, pulses)
    return track(P2, desired, t_on, t_target), desired


@settings(max_examples=40, deadline=None)
@given(
    a_r=st.floats(-1.5, 1.5), phi_r=st.floats(-math.pi, math.pi),
    gap_r=st.floats(0.0, 0.03), width=st.floats(0.0, 0.02), later=st.floats(0.0, 0.05),
    a_on=st.sampled_from([0, 1, -1]),
)
def test_equivalent_impulse_equals_superposed_step_responses(a_r, phi_r, gap_r, width, later, a_on):
    # eqs 49-58 merge three vibrations into one; eq 59 must then equal the exact sum of the
    # steps' oscillatory parts at any later time
    t_r, t_on = 0.0, gap_r
    t_off, tau = t_on + width, t_on + width + later
    a_off = -a_on if a_on else 1
    b, phi = equivalent_impulse(P2, (a_r, phi_r, t_r), a_on, t_on, a_off, t_off)
    osc = P2.damped_frequency
    root = math.sqrt(1 - P2.damping_ratio**2)
    carried = a_r / root * math.exp(-P2.decay_rate * (tau - t_r)) * math.sin(osc * (tau - t_r) + phi_r)
    # static part of the two steps is a_on + a_off; their oscillation is h(t) − 1
    steps = _steps_response(P2, [(t_on, a_on), (t_off, a_off)], tau) - (a_on + a_off)
    assert primitive_response(P2, 0.0, b, phi, t_off, tau) == pytest.approx(carried + steps, abs=1e-12)


def test_eq_61_is_the_step_response_of_one_primitive():
    for period in (0.005, 0.018, 0.0277):
        assert max_displacement(P2, period) == pytest.approx(float(P2.step_response(period)), abs=1e-14)


@pytest.mark.parametrize(("shape", "duration", "pulses"), TABLE13)
def test_every_target_is_hit_on_the_exact_response(shape, duration, pulses):
    tracking, desired = _algorithm1(shape, duration, pulses)
    times, deltas = tracking.steps()
    timeline = qc.Timeline.from_steps(times, deltas)
    t_target = np.array([p.t_target for p in tracking.primitives])
    reached = level_response(P2, timeline, t_target)
    np.testing.assert_allclose(reached, desired(t_target), atol=1e-11)  # eq 48 on eq 43
    for p in tracking.primitives:  # eq 60: the OFF lies in its bracket
        assert p.t_on <= p.t_off <= p.t_target


def test_off_instants_match_a_naive_resimulating_algorithm1():
    shape, duration, pulses = "half_sine", 0.407, 20
    tracking, desired = _algorithm1(shape, duration, pulses)
    t_on, t_target = on_grid(duration, pulses)
    steps: list[tuple[float, int]] = []
    polarity, reference = 1, 0
    for j, (start, end) in enumerate(zip(t_on, t_target, strict=True)):
        target = float(desired(end))
        if (reference == 0 and target > 0.5) or (reference == 1 and target < 0.5):
            polarity, reference = -polarity, 1 - reference
            new = [(None, -polarity)]
        else:
            new = [(start, polarity), (None, -polarity)]

        def miss(t_off, new=new, end=end, target=target, steps=tuple(steps)):
            trial = list(steps) + [(t if t is not None else t_off, a) for t, a in new]
            return float(_steps_response(P2, trial, end)) - target

        t_off = brentq(miss, start, end, xtol=1e-15)
        steps += [(t if t is not None else t_off, a) for t, a in new]
        assert tracking.primitives[j].t_off == pytest.approx(t_off, abs=1e-10)


def test_midpoint_switch_omits_the_on_and_inverts_later_signs():
    # eq 46: unit pulses |A_on| = |A_off| = 1, their signs inverted past the midpoint
    tracking, _ = _algorithm1("ramp", 0.5, 18)
    crossing = [p for p in tracking.primitives if p.midpoint_switch]
    assert len(crossing) == 1
    jc = crossing[0].index
    first_above = next(p.index for p in tracking.primitives if p.target > 0.5)
    assert jc == first_above
    for p in tracking.primitives:
        if p.index < jc:
            assert (p.a_on, p.a_off, p.reference) == (1, -1, 0)
        elif p.index == jc:
            assert (p.a_on, p.a_off, p.reference) == (0, 1, 1)  # no ON; OFF inverted
        else:
            assert (p.a_on, p.a_off, p.reference) == (-1, 1, 1)  # dips from Θ_k+1


def test_midpoint_switch_back_when_the_target_returns_below():
    tracking, _ = _algorithm1("half_triangle", 0.36, 20)
    crossing = [p for p in tracking.primitives if p.midpoint_switch]
    assert [p.a_off for p in crossing] == [1, -1]
    assert tracking.final_reference == 0
    up, down = (p.index for p in crossing)
    assert tracking.primitives[up - 2].target <= 0.5 < tracking.primitives[up - 1].target
    assert tracking.primitives[down - 2].target >= 0.5 > tracking.primitives[down - 1].target


def test_infeasible_primitive_reports_which_and_by_how_much():
    # 8 deg/s from rest with 10 pulses and the eq 42 lag term: the first target is out of reach
    profile = Profile.named("constant_velocity", duration=0.08, velocity=8.0, units="degrees")
    with pytest.raises(InfeasiblePrimitiveError, match=r"primitive j=1 .* infeasible \(eq 61\)") as info:
        qc.pursuit(P3, profile, pulses=10, exposure=(0.0, 0.035), tolerance=0.0)
    error = info.value
    assert isinstance(error, ValueError) and error.primitive == 1
    period = 0.008
    # independently: the target (eq 42, normalised) vs the most a primitive adds (eq 61)
    target = (8.0 * period + 0.005 * 8.0) / P3.degrees_per_level
    assert error.required == pytest.approx(target, abs=1e-12)
    assert error.achievable == pytest.approx((0.0, float(P2.step_response(period))), abs=1e-12)
    assert error.shortfall == pytest.approx(target - float(P2.step_response(period)), abs=1e-12)
    assert f"{error.required:+.4f} level" in str(error) and f"{error.achievable[1]:+.4f}" in str(error)


def test_a_tiny_shortfall_is_accepted_within_tolerance_and_recorded():
    values = [0.0, 0.0245, 0.0955, 0.2061, 0.3455, 0.5, 0.6545, 0.7939, 0.9045, 0.9755, 1.0]
    profile = Profile.from_samples(np.linspace(0, 0.31, 11), values, units="levels")
    with pytest.raises(InfeasiblePrimitiveError, match="primitive j=30"):
        qc.pursuit(P3, profile, pulses=30, tail=False, tolerance=0.0)
    timeline = qc.pursuit(P3, profile, pulses=30, tail=False)
    [[index, miss]] = timeline.meta["target_misses"]
    assert index == 30 and 0 < abs(miss) <= 0.001


def test_nyquist_rule_is_enforced():
    with pytest.raises(ValueError, match=r"pulses=5 .* below 2 x the natural frequency"):
        check_control_frequency(P2, 0.5, 5)
    with pytest.raises(ValueError, match="below 2 x the natural frequency"):
        qc.pursuit(P3, "ramp", duration_s=0.5, pulses=10)


def test_bracket_is_monotone_under_the_nyquist_rule():
    # the pulse is shorter than half a damped period, so eq 59 at t_on,j+1 rises with t_off
    period = 1.0 / (2.0 * P2.natural_frequency_hz)
    assert period < math.pi / P2.damped_frequency
    offs = np.linspace(0.0, period, 200)
    values = [primitive_response(P2, 0.0, *equivalent_impulse(P2, (0.3, 1.0, 0.0), 1, 0.0, -1, t),
                                 t, period) for t in offs]
    assert np.all(np.diff(values) > 0)


@st.composite
def profiles_in_one_level(draw):
    n = draw(st.integers(2, 6))
    duration = draw(st.sampled_from([0.3, 0.36, 0.45]))
    values = [0.0] + [draw(st.floats(0.0, 1.0)) for _ in range(n - 1)]
    return Profile.from_samples(np.linspace(0.0, duration, n), values, units="levels")


def test_levels_stay_within_eq_47_bounds():
    """Designed commands stay between the two levels (eq 47) and, with the tail, end on the
    target without vibration; a draw out of reach (eq 61) is refused with its shortfall.
    Refusals prove nothing about the bounds, so the designed draws are counted and must be
    most of them: the property cannot pass vacuously."""
    outcomes = collections.Counter()

    @settings(max_examples=30, deadline=None)
    @given(profile=profiles_in_one_level(), pulses=st.integers(20, 30),
           downward=st.booleans(), tail=st.booleans())
    def check(profile, pulses, downward, tail):
        start, target = (5, 4) if downward else (4, 5)
        signed = Profile.from_samples(profile.sample_times,
                                      [(-v if downward else v) for v in profile.sample_values_deg])
        try:
            timeline = qc.pursuit(P3, signed, start_level=start, target_level=target,
                                  pulses=pulses, tail=tail)
        except InfeasiblePrimitiveError as error:  # eq 61: reported, never a wrong command
            assert error.shortfall > 0.001
            outcomes["refused"] += 1
            return
        outcomes["designed"] += 1
        levels = np.concatenate(([timeline.initial_level], timeline.levels))
        assert levels.min() >= min(start, target) and levels.max() <= max(start, target)
        if tail:
            assert timeline.final_level == target
            assert qc.residual(P2, timeline).amplitude <= 0.01

    check()
    assert outcomes["designed"] >= 15, outcomes  # of the 30 draws (29 in the "ci" profile)
