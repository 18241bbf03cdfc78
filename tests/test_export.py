"""Unit allocation, tick quantization and the SwitchingTable value object."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from test_export_timelines import pursuit_timeline, saccade_timeline, timelines

import qcontrol as qc
from qcontrol.export import (
    SwitchingTable,
    allocate,
    build_table,
    parse_tick,
    quantization_report,
    quantize_timeline,
    snap_ticks,
)

POLICY_NAMES = ("fixed", "fifo", "least_used")
FAST = settings(max_examples=40, deadline=None)


def replay(table_like, initial_units):
    """Independent replay: set of ON units after each row, and the net level it gives."""
    on = set(initial_units)
    levels = []
    for a, u, s in zip(table_like.actuator.tolist(), table_like.unit.tolist(), table_like.state.tolist(),
                       strict=True):
        assert ((a, u) in on) != bool(s), "a row must change the unit's state"
        (on.add if s else on.discard)((a, u))
        assert not ({x for x in on if x[0] == 0} and {x for x in on if x[0] == 1}), "co-activation"
        levels.append(sum(1 for x in on if x[0] == 0) - sum(1 for x in on if x[0] == 1))
    return levels


# ---------------------------------------------------------------------- allocation
@FAST
@given(timelines())
def test_fixed_order_matches_the_timelines_own_unit_bookkeeping(tl):
    alloc = allocate(tl, "fixed")
    got: dict[int, list[float]] = {}
    for t, a, u in zip(alloc.time.tolist(), alloc.actuator.tolist(), alloc.unit.tolist(), strict=True):
        got.setdefault(u if a == 0 else -u, []).append(t)
    expected = {k: v.tolist() for k, v in tl.unit_switch_times().items()}
    assert got == expected


@FAST
@given(timelines(), st.sampled_from(POLICY_NAMES))
def test_every_policy_realises_the_commanded_levels(tl, policy):
    alloc = allocate(tl, policy)
    assert alloc.n_rows == tl.n_switches
    assert replay(alloc, alloc.initial_units) == alloc.level.tolist()
    # the level after the last row of every event is the timeline's level
    last_rows = [np.flatnonzero(alloc.event == i)[-1] for i in range(tl.n_events)]
    assert alloc.level[last_rows].tolist() == tl.levels.tolist()
    assert alloc.usage.total_switches == tl.n_switches


@FAST
@given(timelines(), st.sampled_from(POLICY_NAMES))
def test_total_on_time_is_the_integral_of_the_level_magnitude(tl, policy):
    # at every instant exactly |level| units are ON, whatever the policy
    horizon = tl.end_time + 0.01
    usage = allocate(tl, policy, horizon=horizon).usage
    # ON time is accounted from the first switch (t = 0 for an empty command)
    edges = np.concatenate(([tl.start_time], tl.times, [horizon]))
    levels = np.concatenate(([tl.initial_level], tl.levels))
    expected = float(np.sum(np.abs(levels) * np.diff(edges)))
    assert usage.on_time_s.sum() == pytest.approx(expected, abs=1e-12)


def test_wear_levelling_spreads_a_pulse_train_over_all_units():
    times = np.arange(64) * 5e-3
    tl = qc.Timeline(times=times, deltas=[1, -1] * 32)
    fixed = allocate(tl, "fixed").usage
    assert fixed.switch_counts[0, 0] == 64 and fixed.max_switches == 64
    for policy in ("fifo", "least_used"):
        usage = allocate(tl, policy).usage
        assert usage.switch_counts[0].tolist() == [4] * 16, policy
        # ON time evened: each unit carries 2 of the 32 ON pulses
        assert np.allclose(usage.on_time_s[0], 2 * 5e-3)


def test_fifo_releases_the_unit_on_longest():
    tl = qc.Timeline(times=[0.0, 1e-3, 1.5e-3, 2.0e-3], deltas=[1, 1, -1, 1])
    assert allocate(tl, "fixed").unit.tolist() == [1, 2, 2, 2]
    assert allocate(tl, "fifo").unit.tolist() == [1, 2, 1, 3]


def test_least_used_prefers_unswitched_units_and_releases_the_most_on_time():
    tl = qc.Timeline(times=[0.0, 0.01, 0.02, 0.03, 0.04], deltas=[2, -1, 1, -1, -1])
    alloc = allocate(tl, "least_used")
    assert alloc.unit.tolist() == [1, 2, 1, 3, 2, 3]
    assert replay(alloc, ()) == alloc.level.tolist()


def test_moves_through_zero_release_one_side_before_activating_the_other():
    tl = qc.Timeline(times=[0.0, 0.01], deltas=[2, -5], min_level=-16)
    alloc = allocate(tl, "fixed")
    assert list(zip(alloc.actuator.tolist(), alloc.state.tolist(), strict=True)) == \
        [(0, 1), (0, 1), (0, 0), (0, 0), (1, 1), (1, 1), (1, 1)]
    assert alloc.level.tolist() == [1, 2, 1, 0, -1, -2, -3]


def test_allocation_errors_name_the_problem():
    with pytest.raises(ValueError, match="policy='lifo' is not an allocation policy"):
        allocate(qc.Timeline.step(0, 1), "lifo")
    with pytest.raises(ValueError, match="initial level 2 needs 2 and 0"):
        allocate(qc.Timeline.step(2, 3), initial_units=[(0, 1)])
    with pytest.raises(ValueError, match="needs more than 4 units"):
        allocate(qc.Timeline.step(0, 5), units_per_actuator=4)


# ---------------------------------------------------------------------- ticks
@pytest.mark.parametrize(("text", "seconds"), [("10us", 1e-5), ("2.5us", 2.5e-6), ("1ms", 1e-3),
                                               ("2.5µs", 2.5e-6), ("400kHz", 2.5e-6), ("1e-5", 1e-5),
                                               ("100 kHz", 1e-5), ("0.5s", 0.5), (2e-6, 2e-6)])
def test_parse_tick(text, seconds):
    assert parse_tick(text) == seconds


@pytest.mark.parametrize("text", ["10 parsecs", "-1ms", "0", "abc", "0kHz", ""])
def test_parse_tick_refuses_nonsense(text):
    with pytest.raises(ValueError, match="tick="):
        parse_tick(text)


def test_snap_refuses_collisions_and_negative_times():
    with pytest.raises(ValueError, match=r"tick collision: events 0 .* and 1 .* both snap to tick 0"):
        snap_ticks(np.array([0.0, 0.0004]), 1e-3)
    with pytest.raises(ValueError, match="event 0 at t=-0.001 s is before 0"):
        snap_ticks(np.array([-1e-3, 0.0]), 1e-5)


@FAST
@given(timelines(), st.sampled_from(["10us", "2.5us", "1ms"]))
def test_quantized_timeline_moves_each_switch_by_at_most_half_a_tick(tl, tick):
    q = quantize_timeline(tl, parse_tick(tick))
    assert np.all(np.abs(q.times - tl.times) <= parse_tick(tick) / 2 * (1 + 1e-9))
    assert np.array_equal(q.deltas, tl.deltas)
    assert np.allclose(q.times / parse_tick(tick), np.round(q.times / parse_tick(tick)), atol=1e-6)


# ---------------------------------------------------------------------- quantization report
def test_report_is_exactly_zero_when_the_switches_sit_on_ticks():
    tl = qc.Timeline(times=[0.0, 0.012, 0.031], deltas=[2, 1, 1], plant=qc.Plant.thesis())
    r = quantization_report(tl, "1ms")
    assert r.max_shift_s < 1e-15 and r.residual_difference < 1e-12
    assert r.settling_quantized_s == pytest.approx(r.settling_exact_s, abs=1e-12)


@settings(max_examples=25, deadline=None)
@given(timelines(pair=False, max_events=6), st.sampled_from(["10us", "2.5us", "1ms"]))
def test_report_difference_agrees_with_simulation_and_the_first_order_bound(tl, tick):
    plant = qc.Plant.thesis()
    r = quantization_report(tl, tick, plant=plant)
    if not tl.n_events or tl.final_level == tl.initial_level:
        return
    model = plant.for_move(tl.initial_level, tl.final_level)
    mode = model.modes()[0]
    shift = np.abs(r.quantized.times - tl.times)
    # |Δw| <= |c| Σ |A_i| |s| |δ_i|  (first-order bound on the moved switches)
    bound = abs(mode.coefficient) * abs(mode.pole) * float(np.sum(np.abs(tl.deltas) * shift))
    assert r.residual_difference <= bound * (1 + 1e-6) + 1e-12  # float rounding of the states
    # independent check: sampled difference of the two free responses over one period
    end = max(tl.end_time, r.quantized.end_time)
    t = end + np.linspace(0.0, model.period, 4001)
    diff = (qc.simulate(model, r.quantized, t) - qc.simulate(model, tl, t)) / model.degrees_per_level
    peak = float(np.max(np.abs(diff)))
    assert peak <= r.residual_difference * (1 + 1e-6) + 1e-12
    assert peak >= r.residual_difference * math.exp(-model.decay_rate * model.period) * 0.999 - 1e-12
    assert abs(r.residual_added) <= r.residual_difference + 1e-12


def test_saccade_quantization_costs_far_below_one_percent_of_a_level_at_10us():
    tl = saccade_timeline()
    r10 = quantization_report(tl, "10us")
    assert r10.residual_exact < 1e-9
    assert r10.residual_quantized < 0.01 * 0.2  # far below 1 % of a level
    r1ms = quantization_report(tl, "1ms")
    assert r1ms.residual_quantized > r10.residual_quantized  # a coarse tick costs more
    assert abs(r10.settling_change_s) < 1e-3


def test_pursuit_quantization_on_the_third_order_plant():
    tl = pursuit_timeline()
    r = quantization_report(tl, "10us")
    assert r.plant.order == 3
    assert r.residual_difference < 0.01
    assert r.max_shift_s <= 5e-6 * (1 + 1e-9)


def test_report_needs_a_plant():
    with pytest.raises(ValueError, match="carries no plant"):
        quantization_report(qc.Timeline.step(0, 2), "10us")


# ---------------------------------------------------------------------- table
def test_table_round_trips_the_timeline_exactly_when_on_ticks():
    tl = qc.Timeline(times=[0.0, 0.0123, 0.02], deltas=[3, -1, 2], plant=qc.Plant.thesis(),
                     exposures=[(0.03, 0.05)], meta={"method": "x"})
    table = build_table(tl, tick_s="10us")
    back = table.to_timeline()
    assert back.deltas.tolist() == tl.deltas.tolist()
    assert np.allclose(back.times, tl.times, atol=1e-15, rtol=0)
    assert back.plant == tl.plant and back.exposures == tl.exposures and dict(back.meta) == {"method": "x"}


@FAST
@given(timelines(), st.sampled_from(POLICY_NAMES), st.sampled_from(["10us", "2.5us", "1ms"]))
def test_table_to_timeline_is_the_quantized_timeline(tl, policy, tick):
    table = build_table(tl, tick_s=tick, policy=policy, min_interval_s=0)
    assert table.to_timeline() == quantize_timeline(tl, parse_tick(tick))
    assert replay(table, table.initial_units) == table.level.tolist()
    assert table.n_rows == tl.n_switches


def test_min_interval_is_per_unit_and_policy_dependent():
    # fixed: unit 2 goes OFF 0.5 ms after ON; fifo releases unit 1 (ON for 1.5 ms) instead
    tl = qc.Timeline(times=[0.0, 1e-3, 1.5e-3, 2.5e-3], deltas=[1, 1, -1, 1])
    with pytest.raises(ValueError, match=r"row 2 \(tick 150, t=0.0015 s, actuator 0, unit 2\): toggles 0.5 ms"):
        build_table(tl)
    table = build_table(tl, policy="fifo")
    assert table.usage().min_interval_s.min() >= 0.9e-3
    build_table(tl, min_interval_s=None)  # the check can be disabled
    with pytest.raises(ValueError, match="below the minimum switching interval 2 ms"):
        build_table(tl, policy="fifo", min_interval_s=2e-3)


def test_build_table_enforces_the_plant_bounds_and_units():
    tl = qc.Timeline(times=[0.0], deltas=[-3], min_level=-16)
    with pytest.raises(ValueError, match=r"reaches level -3, outside the plant's bounds \[0, 16\]"):
        build_table(tl, plant=qc.Plant.thesis())
    small = qc.Plant.thesis().replace(units_per_actuator=4, max_level=4)
    with pytest.raises(ValueError, match="outside the plant's bounds"):
        build_table(qc.Timeline.step(0, 5), plant=small)


def test_initial_units_continue_a_previous_table():
    first = build_table(qc.Timeline(times=[0.0, 0.01, 0.02], deltas=[2, -1, 1]), policy="fifo")
    follow = qc.Timeline(times=[0.1], deltas=[-2], initial_level=2)
    table = build_table(follow, policy="fifo", initial_units=first.final_units())
    assert first.final_units() == ((0, 2), (0, 3))
    assert sorted(table.unit.tolist()) == [2, 3] and table.final_level == 0


def _rows(**overrides):
    base = dict(tick=[0, 0, 100], actuator=[0, 0, 0], unit=[1, 2, 2], state=[1, 1, 0], level=[1, 2, 1])
    base.update(overrides)
    return base


@pytest.mark.parametrize(("overrides", "message"), [
    (dict(tick=[0, 100, 0]), "ticks must not decrease"),
    (dict(actuator=[0, 2, 0]), "actuator must be 0"),
    (dict(unit=[1, 17, 17]), "unit must be in 1..16"),
    (dict(state=[1, 1, 2]), "state must be 1"),
    (dict(state=[1, 0, 0], level=[1, 0, -1]), "already OFF"),
    (dict(level=[1, 2, 2]), "level column says 2 but the units give 1"),
    (dict(tick=[0, 0, 0]), "toggles twice in one tick"),
    (dict(tick=[0, 0, 1, 2], actuator=[0, 0, 1, 0], unit=[1, 2, 1, 1], state=[1, 1, 1, 0],
          level=[1, 2, 1, 0]), "never co-activated"),
    (dict(tick=[0, 0], actuator=[0, 0], unit=[1, 1], state=[1, 0], level=[1, 0]), "twice in one tick"),
    (dict(tick=[0, 0, 0], unit=[1, 2, 3], state=[1, 1, 1], level=[1, 2, 3], max_level=2), "outside the bounds"),
    (dict(tick=[0, 5, 5], unit=[1, 2, 1], state=[1, 1, 0], level=[1, 2, 1]), "both up and down"),
    (dict(tick=[0, 0, 0.5]), "must hold integers"),
    (dict(tick=[0, 0]), "equal lengths"),
])
def test_table_validation(overrides, message):
    fields = _rows(**overrides)
    with pytest.raises(ValueError, match=message):
        SwitchingTable(**fields)


def test_table_interval_rule_and_field_errors():
    with pytest.raises(ValueError, match="below the minimum switching interval"):
        SwitchingTable(**_rows(), min_interval_s=2e-3)  # unit 2 toggles after 1 ms
    with pytest.raises(ValueError, match="tick_s=0"):
        SwitchingTable(**_rows(), tick_s=0)
    with pytest.raises(ValueError, match="do not make initial_level=1"):
        SwitchingTable(tick=[], actuator=[], unit=[], state=[], level=[], initial_level=1,
                       initial_units=[(1, 1)], min_level=-16)
    with pytest.raises(ValueError, match="not a whole number of nanoseconds"):
        SwitchingTable(**_rows(), tick_s=1 / 3e5).checksum()


def test_checksum_is_crc32_of_header_and_rows():
    import zlib

    table = SwitchingTable(**_rows())
    assert table.checksum() == zlib.crc32(table.header_bytes() + table.row_bytes())
    other = SwitchingTable(**_rows(tick=[0, 0, 101]))
    assert other.checksum() != table.checksum()
    assert len(table.row_bytes()) == 8 * table.n_rows
