"""Pursuit under the drivers' switching limit: a unit stays ON at least `min_on_time_s`."""

from __future__ import annotations

import collections

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import qcontrol as qc
from qcontrol.export import build_table
from qcontrol.simulate import level_response
from qcontrol.synth.pursuit import IntervalLimitError, iter_track
from qcontrol.synth.pursuit.on_time import on_durations

P3 = qc.Plant.thesis(order=3)
W = 0.9e-3  # §4.1.2: a unit switched every 0.9 ms at the fastest


def unit_on_times(tl: qc.Timeline) -> np.ndarray:
    """ON durations of every unit, read independently from the fixed-order bookkeeping."""
    out = []
    for (side, unit), times in tl.unit_switch_times().items():
        signed = unit if side == 0 else -unit
        on_at_start = (signed > 0 and tl.initial_level >= signed) or (signed < 0 and tl.initial_level <= signed)
        edges = times[1:] if on_at_start else times  # rising edges first
        out += list(edges[1::2] - edges[0::2][: edges[1::2].size])
    return np.asarray(out)


@pytest.mark.parametrize("profile", ["ramp", "half_triangle", "half_sine", "abs_sine"])
def test_table13_commands_respect_the_limit_and_still_cancel_vibration(profile):
    duration, pulses = {"ramp": (0.5, 18), "half_triangle": (0.36, 20),
                        "half_sine": (0.407, 20), "abs_sine": (0.35, 20)}[profile]
    free = qc.pursuit(P3, profile, duration_s=duration, pulses=pulses)
    tl = qc.pursuit(P3, profile, duration_s=duration, pulses=pulses, min_on_time_s=W)
    assert unit_on_times(tl).min() >= W - 1e-12
    assert qc.residual(P3, tl).amplitude < 0.01
    prof = qc.profiles.Profile.named(profile, duration=duration)
    rms = [qc.metrics.rms_error(P3, c, prof, (0.0, duration)) for c in (free, tl)]
    assert rms[1] <= 1.05 * rms[0]  # the limit costs little on these profiles
    if unit_on_times(free).min() >= W:  # inactive constraint: the very same command
        assert tl.times.tolist() == free.times.tolist()
    else:
        assert tl.meta["interval_limited_primitives"]
    # a wear-levelling allocation then passes the device's 0.9 ms per-unit rule
    build_table(tl, tick_s="10us", policy="fifo", min_interval_s=W)


def test_unconstrained_table13_test2_needs_the_option_to_export():
    free = qc.pursuit(P3, "half_triangle", duration_s=0.36, pulses=20)
    assert unit_on_times(free).min() < W  # a 0.65 ms pulse: no allocation can widen it
    with pytest.raises(ValueError):
        build_table(free, tick_s="10us", policy="fifo", min_interval_s=W)


PAIR = qc.Plant.thesis(order=3, pair=True)
EXTREMES = [(0, 1), (1, 0), (0, -1), (-1, 0), (15, 16), (16, 15), (-15, -16), (-16, -15)]


def single_unit_levels(start: int, target: int, units: int) -> set[int]:
    """Levels left by toggling the only unit in the right state (written here independently).

    At level ``p`` on the increment's actuator, ``|p|`` units are ON and ``units − |p|``
    OFF; moving toward larger ``|p|`` turns one OFF unit ON, toward smaller one ON unit OFF.
    """
    out = set()
    for here, there in ((start, target), (target, start)):
        pool = units - abs(here) if abs(there) > abs(here) else abs(here)
        if pool == 1:
            out.add(here)
    return out


def exportable(tl: qc.Timeline) -> None:
    """The export's exact per-unit rule (fifo meets it whenever any allocation can)."""
    build_table(tl, policy="fifo", min_interval_s=W)


@pytest.mark.parametrize(("move", "objective"), [(move, "targets") for move in EXTREMES] + [
    ((15, 16), "rms"), ((-16, -15), "rms"), ((1, 0), "rms")])
def test_extreme_increments_export_under_the_per_unit_rule(move, objective):
    # the review's case: 15 -> 16 dips 16 -> 15 -> 16 toggle the one OFF unit of level 15
    start, target = move
    tl = qc.pursuit(PAIR, "ramp", duration_s=0.5, pulses=18, start_level=start,
                    target_level=target, min_on_time_s=W, objective=objective)
    exportable(tl)
    build_table(tl, policy="least_used", min_interval_s=W)
    assert qc.residual(PAIR, tl).amplitude < 0.01 and tl.final_level == target
    assert set(tl.meta["min_interval_levels"]) == (
        single_unit_levels(start, target, 16) or {max(start, target, key=abs)})


def test_the_top_increment_needed_the_inner_level_constrained():
    # without the limit, 15 -> 16 has stays on level 15 shorter than 0.9 ms: one unit serves
    # them, so no allocation can export it; with the limit every such stay is long enough
    free = qc.pursuit(PAIR, "ramp", duration_s=0.5, pulses=18, start_level=15, target_level=16)
    with pytest.raises(ValueError, match="OFF gap"):
        exportable(free)
    tl = qc.pursuit(PAIR, "ramp", duration_s=0.5, pulses=18, start_level=15, target_level=16,
                    min_on_time_s=W)
    levels = np.concatenate(([15], tl.levels))
    stays = np.diff(tl.times)[levels[1:-1] == 15]
    assert stays.size and stays.min() >= W - 1e-12


@pytest.mark.slow  # 2.8 s; test_extreme_increments_export_under_the_per_unit_rule stays fast
def test_property_every_increment_exports_and_stays_in_bounds():
    """Random increments either are designed, stay in bounds and export, or are refused
    (eq 61 or the interval limit: a target out of reach is reported, not returned). The
    refused draws prove nothing, so the designed ones are counted and must be most of them:
    the property cannot pass vacuously."""
    outcomes = collections.Counter()

    @given(st.sampled_from(["ramp", "half_sine", "half_triangle", "abs_sine"]),
           st.floats(0.25, 0.6), st.integers(0, 6), st.integers(-16, 15), st.booleans(),
           st.sampled_from(["targets", "rms"]))
    @settings(max_examples=20, deadline=None)
    def check(shape, duration, extra, low, upward, objective):
        pulses = int(np.ceil(2 * 11.4 * duration)) + extra  # the Nyquist rule of §6.3.2
        start, target = (low, low + 1) if upward else (low + 1, low)
        direction = target - start
        try:
            tl = qc.pursuit(PAIR, shape, duration_s=duration, pulses=pulses, start_level=start,
                            target_level=target, min_on_time_s=W, objective=objective,
                            amplitude=float(direction))
        except (qc.synth.pursuit.InfeasiblePrimitiveError, IntervalLimitError):
            outcomes["refused"] += 1
            return
        outcomes["designed"] += 1
        lo, hi = sorted((start, target))
        assert lo <= tl.levels.min() and tl.levels.max() <= hi
        exportable(tl)
        held = single_unit_levels(start, target, 16) or {max(start, target, key=abs)}
        levels = np.concatenate(([start], tl.levels))
        for level in held:  # every closed stay on a single-unit level lasts the interval
            stays = np.diff(tl.times)[levels[1:-1] == level]
            assert stays.size == 0 or stays.min() >= W - 1e-9
            side = (level - start) * direction
            np.testing.assert_allclose(
                np.sort(on_durations(tl.times, tl.deltas * direction, on_level=side)),
                np.sort(stays), atol=1e-12)

    check()
    assert outcomes["designed"] >= 10, outcomes  # of the 20 draws (19 in the "ci" profile)


@pytest.mark.parametrize("units", [1, 2, 3])
def test_few_unit_actuators_constrain_the_right_levels(units):
    # with n units the single-unit levels move: n = 1 constrains both levels of 0 <-> 1
    plant = PAIR.replace(units_per_actuator=units, min_level=-units, max_level=units)
    for low in range(-units, units):
        for start, target in ((low, low + 1), (low + 1, low)):
            tl = qc.pursuit(plant, "half_sine", duration_s=0.407, pulses=20, start_level=start,
                            target_level=target, min_on_time_s=W,
                            amplitude=float(target - start))
            held = single_unit_levels(start, target, units) or {max(start, target, key=abs)}
            assert set(tl.meta["min_interval_levels"]) == held, (start, target)
            exportable(tl)
            assert qc.residual(plant, tl).amplitude < 0.01 and tl.final_level == target


def test_option_validation_and_meta():
    tl = qc.pursuit(P3, "half_triangle", duration_s=0.36, pulses=20, min_on_time_s=W)
    assert tl.meta["min_on_time_s"] == W
    with pytest.raises(ValueError, match="min_on_time_s"):
        qc.pursuit(P3, "ramp", duration_s=0.5, pulses=18, min_on_time_s=-1.0)


def test_small_residual_on_a_downward_increment_gets_two_long_enough_dips():
    # 1 -> 0: the unit is ON at level 1, so the tail's dip (+1, -1 in real levels) is an
    # ON stay; damping caps a single pair at ln(1 + |R|)/(ζωn), too short here
    free = qc.pursuit(P3, "ramp", duration_s=0.5, pulses=18, start_level=1, target_level=0)
    tl = qc.pursuit(P3, "ramp", duration_s=0.5, pulses=18, start_level=1, target_level=0,
                    min_on_time_s=W)
    assert free.meta["tail_switches"] == 2 and unit_on_times(free).min() < W
    assert tl.meta["tail_switches"] == 4
    assert unit_on_times(tl).min() >= W - 1e-12
    assert qc.residual(P3, tl).amplitude < 1e-9
    assert tl.final_level == 0


def test_a_limit_as_long_as_a_primitive_is_refused():
    # review 5b: 0.05 s against 27.8 ms primitives returned 3 switches and misses of up to
    # -0.954 level, visible only in meta["target_misses"]
    with pytest.raises(ValueError, match=r"min_on_time_s=0.05 must be shorter than a primitive "
                                         r"\(duration / pulses = 0.0277778 s\)"):
        qc.pursuit(P3, "ramp", duration_s=0.5, pulses=18, min_on_time_s=0.05)
    t_on = np.arange(18) * 0.5 / 18
    with pytest.raises(ValueError, match=r"min_on_time_s = 0.03 s must be shorter than a primitive"):
        next(iter_track(P3.second_order_part(), lambda t: t / 0.5, t_on, t_on + 0.5 / 18,
                        min_interval=0.03))


def test_misses_forced_by_the_limit_obey_interval_tolerance():
    with pytest.raises(IntervalLimitError, match=r"primitive j=1 \(target at t=27.778 ms\): with "
                                                 r"min_on_time_s=0.005 s .* misses it by -0.0656 "
                                                 r"level .* more than interval_tolerance=0.05") as e:
        qc.pursuit(P3, "ramp", duration_s=0.5, pulses=18, min_on_time_s=0.005)
    assert e.value.primitive == 1 and e.value.t_off == 0.0  # the first pulse would be empty
    # accepted with a larger tolerance; the miss is the real one, on the design model
    tl = qc.pursuit(P3, "ramp", duration_s=0.5, pulses=18, min_on_time_s=0.005,
                    interval_tolerance=1.0)
    first = dict(tl.meta["target_misses"])[1]
    assert first == pytest.approx(e.value.miss, abs=1e-12)
    period = 0.5 / 18
    reached = level_response(P3.second_order_part(), tl, np.array([period]))[0]
    target = (period + P3.time_constant_s) / 0.5  # eq 42 target of a one-level ramp
    assert reached - target == pytest.approx(first, abs=1e-9)
    # the thesis's 0.9 ms costs far less than the default tolerance (0.0133 level here)
    assert max(abs(m) for _, m in qc.pursuit(P3, "half_triangle", duration_s=0.36, pulses=20,
                                               min_on_time_s=W).meta["target_misses"]) < 0.02


@pytest.mark.parametrize("move", [(0, 1), (1, 0), (15, 16), (16, 15), (-1, 0), (0, -1)])
@pytest.mark.parametrize("exposure", [None, (0.0, 0.2)])
def test_settling_on_the_nearest_end_respects_the_limit(move, exposure):
    start, target = move
    tl = qc.pursuit(PAIR, "half_sine", duration_s=0.4, pulses=20, start_level=start,
                    target_level=target, min_on_time_s=W, settle_level="nearest",
                    exposure=exposure, amplitude=float(target - start))
    exportable(tl)
    assert tl.final_level == start  # the half sine ends on the start level
    assert qc.residual(PAIR, tl).amplitude < 1e-9
