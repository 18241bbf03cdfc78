"""Vibration-suppression tail (eqs 62-71): parity rule, zero residual, undamped reference."""

from __future__ import annotations

import cmath
import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

import qcontrol as qc
from qcontrol.profiles import Profile
from qcontrol.synth.pursuit import TailError, undamped_tail_phases, vibration_tail

P3 = qc.Plant.thesis(order=3)
P2 = P3.second_order_part()


def test_tracking_past_the_midpoint_gets_two_switches():
    # ramp 300 ms, acquisition ends at 210 ms (0.7 level): ΣA = 1 -> the -1, +1 pair (eq 70)
    timeline = qc.pursuit(P3, Profile.named("ramp", duration=0.3), pulses=18, exposure=(0.0, 0.21))
    assert timeline.meta["tail_switches"] == 2 and not timeline.meta["tail_on_added"]
    tail_times = timeline.meta["tail_times_s"]
    assert min(tail_times) >= 0.21
    after = timeline.times >= min(tail_times)
    assert timeline.deltas[after].tolist() == [-1, 1]
    assert qc.residual(P2, timeline).amplitude <= 1e-9  # design model: the pole pair cancelled
    assert qc.residual(P3, timeline).amplitude <= 1e-9  # the same pair on the 3rd-order plant


def test_tracking_below_the_midpoint_adds_the_next_on_first():
    # acquisition ends at 100 ms (1/3 level): ΣA = 0 -> next ON of eq 45, then -1, +1
    timeline = qc.pursuit(P3, Profile.named("ramp", duration=0.3), pulses=18, exposure=(0.0, 0.1))
    assert timeline.meta["tail_switches"] == 3 and timeline.meta["tail_on_added"]
    on, first, second = timeline.meta["tail_times_s"]
    assert on == pytest.approx(0.3 / 18 * 6)  # the 7th ON instant, the first after 100 ms
    assert on <= first < second
    assert timeline.final_level == 1
    assert qc.residual(P2, timeline).amplitude <= 1e-9


@settings(max_examples=40, deadline=None)
@given(times=st.lists(st.floats(0.0, 0.2), min_size=1, max_size=6, unique=True),
       end_on_upper=st.booleans(), zeta=st.sampled_from([0.05, 0.19, 0.4]),
       settle=st.sampled_from([1, 0]))
def test_tail_cancels_any_residual_within_the_increment(times, end_on_upper, zeta, settle):
    # settle=1 is eq 64's parity rule (land on Θ_k+1); settle=0 the rule mirrored (on Θ_k)
    plant = P2.replace(damping_ratio=zeta)
    times = sorted(times)
    deltas = [1 if k % 2 == 0 else -1 for k in range(len(times))]
    if (sum(deltas) == 1) != end_on_upper:
        times, deltas = times[:-1], deltas[:-1]
    start = max(times, default=0.0) + 0.001
    tail = vibration_tail(plant, np.array(times), np.array(deltas, dtype=int), earliest=start,
                          next_on=start + 0.005, settle=settle)
    full = qc.Timeline.from_steps(list(times) + list(tail.times), deltas + list(tail.deltas))
    assert sum(deltas) + sum(tail.deltas) == settle  # lands on the chosen side
    ends_there = int(end_on_upper) == settle
    assert tail.n_switches == (2 if ends_there else 3) or (ends_there and tail.n_switches == 0)
    assert tail.on_added == (not ends_there)
    pair = tail.deltas[1:] if tail.on_added else tail.deltas
    assert list(pair) in ([], [-1, 1] if settle else [1, -1])  # eq 70, or mirrored
    levels = np.concatenate(([0], full.levels))
    assert levels.min() >= 0 and levels.max() <= 1  # eq 47
    assert min(tail.times, default=start) >= start
    assert qc.residual(plant, full).amplitude <= 1e-9


HALF = {"half_triangle": 0.36, "half_sine": 0.407, "abs_sine": 0.35}  # end on Θ_k


@pytest.mark.parametrize("shape", sorted(HALF))
@pytest.mark.parametrize(("start", "target"), [(0, 1), (1, 0), (7, 8)])
def test_the_default_tail_lands_on_the_target_even_when_the_profile_returns(shape, start, target):
    # the thesis's parity rule (eq 64): "the first ON switch after the exposure window ... is
    # included to make ΣA = 1"; settle_level="nearest" mirrors it onto the profile's end
    options = dict(duration_s=HALF[shape], pulses=20, start_level=start, target_level=target)
    default = qc.pursuit(P3, shape, **options)
    near = qc.pursuit(P3, shape, **options, settle_level="nearest")
    assert default.meta["settle_level"] == "target" and near.meta["settle_level"] == "nearest"
    assert default.final_level == target and near.final_level == start
    step = target - start
    n_default, n_near = default.meta["tail_switches"], near.meta["tail_switches"]
    assert (n_default, n_near) == (3, 2)  # ON first then -1, +1; or just the +1, -1 bump
    assert default.deltas[-n_default:].tolist() == [step, -step, step]
    assert near.deltas[-n_near:].tolist() == [step, -step]
    # the tracking part is the same command (Algorithm 1 does not depend on the tail)
    np.testing.assert_array_equal(near.times[:-n_near], default.times[:-n_default])
    for tl in (default, near):
        lo, hi = sorted((start, target))
        assert lo <= tl.levels.min() and tl.levels.max() <= hi  # eq 47
        assert min(tl.meta["tail_times_s"]) >= HALF[shape]
        assert qc.residual(P2, tl).amplitude <= 1e-9 and qc.residual(P3, tl).amplitude <= 1e-9


def test_nearest_with_tracking_past_the_midpoint_steps_back_first():
    # the exposure ends at 200 ms of a 407 ms half sine: tracking ends on Θ_k+1, the profile
    # on Θ_k -> the next eq 45 instant steps down (-1), then the mirrored pair +1, -1
    tl = qc.pursuit(P3, "half_sine", duration_s=0.407, pulses=20, exposure=(0.0, 0.2),
                    settle_level="nearest")
    assert tl.meta["tail_on_added"] and tl.meta["tail_switches"] == 3
    down, first, second = tl.meta["tail_times_s"]
    assert down == pytest.approx(0.407 / 20 * 10)  # the first grid instant after 200 ms
    assert down <= first < second and tl.deltas[-3:].tolist() == [-1, 1, -1]
    assert tl.final_level == 0 and qc.residual(P3, tl).amplitude <= 1e-9
    ramp = qc.pursuit(P3, "ramp", duration_s=0.5, pulses=18, settle_level="nearest")
    assert ramp == qc.pursuit(P3, "ramp", duration_s=0.5, pulses=18).with_meta(
        settle_level="nearest")  # a ramp ends on the target: both rules agree


def test_settle_level_is_validated():
    with pytest.raises(ValueError, match="settle_level: 'start' is not allowed"):
        qc.pursuit(P3, "ramp", duration_s=0.5, pulses=18, settle_level="start")
    with pytest.raises(ValueError, match=r"settle_level='nearest' needs tail=True"):
        qc.pursuit(P3, "ramp", duration_s=0.5, pulses=18, settle_level="nearest", tail=False)
    with pytest.raises(ValueError, match=r"settle=2 must be 1"):
        vibration_tail(P2, np.array([0.0]), np.array([1]), earliest=0.1, settle=2)


@settings(max_examples=40, deadline=None)
@given(amplitude=st.floats(0.0, 2.0), phase=st.floats(-math.pi, math.pi))
@example(amplitude=1e-9, phase=0.0)  # acos(1 − B²/2) rounds to 0 for B this small
def test_undamped_phases_cancel_the_residual_vector(amplitude, phase):
    # eqs 65-68 on the thesis's complex plane (Fig 83): B e^{jΦ} − e^{jφ1} + e^{jφ2} = 0
    wn = 71.6
    t1, t2 = undamped_tail_phases(amplitude, phase, wn)
    assert 0 <= t1 <= t2
    total = amplitude * cmath.exp(1j * phase) - cmath.exp(1j * wn * t1) + cmath.exp(1j * wn * t2)
    assert abs(total) < 1e-12 * max(1.0, amplitude) + 1e-15


def test_undamped_phases_reject_residuals_two_switches_cannot_cancel():
    with pytest.raises(ValueError, match=r"amplitude=2.5 must be in \[0, 2\]"):
        undamped_tail_phases(2.5, 0.0, 10.0)


def test_damped_solution_tends_to_the_undamped_reference():
    # ζ -> 0: the refined (damped) instants approach eqs 65-68's; at ζ = 0.19 they lie after
    times, deltas = np.array([0.0, 0.012]), np.array([1, -1])
    for zeta, tolerance in ((0.002, 1e-4), (0.19, None)):
        plant = P2.replace(damping_ratio=zeta)
        tail = vibration_tail(plant, times, deltas, earliest=0.03, next_on=0.03)
        u1, u2 = tail.undamped
        t1, t2 = tail.times[1:]
        if tolerance is not None:
            assert t1 == pytest.approx(u1, abs=tolerance) and t2 == pytest.approx(u2, abs=tolerance)
        else:
            assert t1 > u1 and t2 > u2


def test_no_pair_when_nothing_rings():
    tail = vibration_tail(P2, np.array([0.0]), np.array([1]), earliest=10.0)
    assert tail.n_switches == 0


def test_tail_error_when_the_search_horizon_is_too_short():
    with pytest.raises(TailError, match="no two-switch vibration-suppression tail"):
        vibration_tail(P2, np.array([0.0]), np.array([1]), earliest=0.0, horizon_periods=0.01)


def test_tail_rejects_a_sum_outside_the_increment():
    with pytest.raises(ValueError, match="sum to 2"):
        vibration_tail(P2, np.array([0.0, 0.01]), np.array([1, 1]), earliest=0.02)
    with pytest.raises(ValueError, match="needs next_on"):
        vibration_tail(P2, np.array([0.0, 0.01]), np.array([1, -1]), earliest=0.02)
