"""Unit allocation, tick quantization and the SwitchingTable value object."""

from __future__ import annotations

import itertools
import json
import math
import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from test_export_timelines import pursuit_timeline, saccade_timeline, timelines

import qcontrol as qc
from qcontrol.allocation import fixed_initial_units as fixed_units
from qcontrol.cli import main
from qcontrol.export import (
    POLICIES,
    SwitchingTable,
    allocate,
    build_table,
    interval_conflict,
    parse_interval,
    parse_tick,
    policies_meeting_interval,
    quantization_report,
    quantize_timeline,
    snap_ticks,
    tick_times,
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
def test_fixed_order_matches_an_independent_level_boundary_count(tl):
    """The thesis order toggles unit j when the level crosses the boundary j-1 | j (j > 0) or
    j | j+1 (j < 0): counted here from the levels alone, independently of the policies."""
    expected: dict[tuple[int, int], list[float]] = {}
    before = tl.initial_level
    for t, after in zip(tl.times.tolist(), tl.levels.tolist(), strict=True):
        lo, hi = sorted((before, after))
        for boundary in range(lo + 1, hi + 1):
            key = (0, boundary) if boundary > 0 else (1, 1 - boundary)
            expected.setdefault(key, []).append(t)
        before = after
    got = {k: v.tolist() for k, v in tl.unit_switch_times("fixed").items()}
    assert got == {k: expected[k] for k in sorted(expected)}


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
@given(timelines(pair=False, max_events=6, moving=True), st.sampled_from(["10us", "2.5us", "1ms"]))
def test_report_difference_agrees_with_simulation_and_the_first_order_bound(tl, tick):
    """Every draw is a move (the strategy builds one), so no draw is skipped."""
    plant = qc.Plant.thesis()
    r = quantization_report(tl, tick, plant=plant)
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
    where = r"row 2 \(tick 150, t=0.0015 s, actuator 0, unit 2\): toggles 0.5 ms"
    with pytest.raises(ValueError, match=where) as caught:
        build_table(tl)
    # the hint names a policy that really meets the interval, and only because one does
    assert "the allocation policy 'fifo' (also 'least_used') spreads the toggles" in str(caught.value)
    assert "no allocation policy can fix this" not in str(caught.value)
    table = build_table(tl, policy="fifo")
    assert table.usage().min_interval_s.min() >= 0.9e-3
    build_table(tl, min_interval_s=None)  # the check can be disabled
    with pytest.raises(ValueError, match="below the minimum switching interval 2 ms"):
        build_table(tl, policy="fifo", min_interval_s=2e-3)


def test_build_table_enforces_the_plant_bounds_naming_the_event_time_and_plant():
    tl = qc.Timeline(times=[0.0, 0.0123], deltas=[2, -5], min_level=-16)
    with pytest.raises(ValueError, match=r"event 1 at t=0.0123 s \(delta -5\) reaches level -3, outside the "
                                         r"bounds \[0, 16\] of the plant passed as plant= \(order 2, fn "):
        build_table(tl, plant=qc.Plant.thesis())
    small = qc.Plant.thesis().replace(units_per_actuator=4, max_level=4)
    with pytest.raises(ValueError, match=r"event 0 at t=0.0 s \(delta \+5\) reaches level 5, outside the "
                                         r"bounds \[0, 4\] of the timeline's plant"):
        build_table(qc.Timeline.step(0, 5, plant=small))
    # without a plant only the timeline's own bounds apply: no plant is chosen silently
    assert build_table(tl).to_timeline().levels.tolist() == [2, -3]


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


# ---------------------------------------------------------------------- can any allocation meet the interval?
def _groups(before: int, after: int) -> list[tuple[int, bool, int]]:
    """(actuator, turn_on, count) of a level change, releasing one side before the other."""
    out = []
    if after > before:
        if before < 0:
            out.append((1, False, min(after, 0) - before))
        if after > 0:
            out.append((0, True, after - max(before, 0)))
    else:
        if before > 0:
            out.append((0, False, before - max(after, 0)))
        if after < 0:
            out.append((1, True, min(before, 0) - after))
    return out


def brute_force_feasible(ticks, deltas, initial_level, units, min_ticks) -> bool:
    """Try every allocation (every choice of units at every switch) — independent of the greedy."""
    gap = max(min_ticks, 1)
    levels = np.concatenate(([initial_level], initial_level + np.cumsum(deltas))).tolist()
    start_on = frozenset(fixed_units(initial_level))

    def search(i: int, on: frozenset, last: dict) -> bool:
        if i == len(ticks):
            return True
        t = int(ticks[i])
        plans = _groups(levels[i], levels[i + 1])

        def choose(g: int, on: frozenset, last: dict) -> bool:
            if g == len(plans):
                return search(i + 1, on, last)
            side, turn_on, count = plans[g]
            pool = [(side, k) for k in range(1, units + 1) if ((side, k) in on) != turn_on
                    and t - last.get((side, k), -10**9) >= gap]
            for picked in itertools.combinations(pool, count):
                moved = on | set(picked) if turn_on else on - set(picked)
                if choose(g + 1, frozenset(moved), {**last, **{p: t for p in picked}}):
                    return True
            return False

        return choose(0, on, last)

    return search(0, start_on, {})


@st.composite
def small_commands(draw):
    units = draw(st.integers(1, 3))
    level = draw(st.integers(-units, units))
    initial = level
    ticks, deltas, t = [], [], 0
    for _ in range(draw(st.integers(1, 7))):
        target = draw(st.integers(-units, units).filter(lambda x, current=level: x != current))
        t += draw(st.integers(1, 6))
        ticks.append(t)
        deltas.append(target - level)
        level = target
    return units, initial, ticks, deltas, draw(st.integers(0, 8))


@settings(max_examples=300, deadline=None)
@given(small_commands())
def test_interval_conflict_is_exact_against_an_exhaustive_search(case):
    units, initial, ticks, deltas, min_ticks = case
    tl = qc.Timeline(times=np.asarray(ticks, dtype=float), deltas=deltas, initial_level=initial,
                     min_level=-units, max_level=units)
    rows = allocate(tl, "fixed", units_per_actuator=units)
    row_ticks = np.asarray(ticks)[rows.event].tolist()
    conflict = interval_conflict(row_ticks, rows.actuator.tolist(), rows.state.tolist(), units=units,
                                 initial_units=rows.initial_units, min_ticks=min_ticks)
    assert (conflict is None) == brute_force_feasible(ticks, deltas, initial, units, min_ticks)
    if conflict is not None:
        assert conflict.width_ticks < max(min_ticks, 1) and conflict.ready < conflict.needed
    # a policy reported as meeting the interval really does; fifo does whenever any allocation can
    fits = policies_meeting_interval(ticks, deltas, initial_level=initial, units=units, min_ticks=min_ticks)
    for name in fits:
        usage = allocate(tl, name, units_per_actuator=units).usage
        assert float(usage.min_interval_s.min()) >= max(min_ticks, 1)
    assert ("fifo" in fits) == (conflict is None)


def test_a_pulse_too_short_for_any_allocation_says_so_and_points_to_the_design():
    lone = qc.Timeline(times=[0.01, 0.01065], deltas=[1, -1])  # 0 -> 1 -> 0: one unit must go ON and OFF
    for policy in ("fixed", "fifo", "least_used"):
        with pytest.raises(ValueError, match="no allocation policy can fix this") as caught:
            build_table(lone, policy=policy)
        message = str(caught.value)
        assert "toggles 0.65 ms after its previous toggle at t=0.01 s (an ON pulse 0.65 ms wide)" in message
        assert "at t=0.01065 s actuator 0 must switch 1 unit OFF" in message
        assert "from t=0.01 s to t=0.01065 s" in message and "qc.pursuit(..., min_on_time_s=0.0009)" in message
        assert "'fifo'" not in message and "wear-levelling" not in message


def test_the_shipped_pursuit_that_cannot_be_exported_gets_the_right_advice_and_the_advice_works():
    """Review High 2: table13_test2's Algorithm 1 has a 0.65 ms pulse at levels 0<->1."""
    import inspect

    plant = qc.Plant.thesis(order=3)
    profile = qc.profiles.Profile.named("half_triangle", duration=0.36, amplitude=1, units="levels",
                                        degrees_per_level=plant.degrees_per_level)
    design = dict(duration_s=0.36, start_level=0, target_level=1, pulses=20)
    timeline = qc.pursuit(plant, profile, **design)
    for policy in ("fixed", "fifo", "least_used"):
        with pytest.raises(ValueError, match=r"ON pulse 0.65 ms wide.*no allocation policy can fix this.*"
                                             r"min_on_time_s=0.0009"):
            build_table(timeline, policy=policy)
    assert "min_on_time_s" in inspect.signature(qc.pursuit).parameters
    fixed = qc.pursuit(plant, profile, **design, min_on_time_s=0.0009)
    assert build_table(fixed, policy="fifo").n_rows == fixed.n_switches


def test_min_interval_options_name_themselves_in_errors():
    assert parse_interval("0ms") == parse_interval("0") == parse_interval("off") == 0.0
    assert parse_interval("0.9ms", name="--min-interval") == 0.0009
    with pytest.raises(ValueError, match=r"--min-interval='fast' must be a duration"):
        parse_interval("fast", name="--min-interval")
    with pytest.raises(ValueError, match=r"--tick='0ms' must be a positive, finite period"):
        parse_tick("0ms", name="--tick")


def test_the_policy_registry_is_read_only():
    with pytest.raises(TypeError):
        POLICIES["mine"] = POLICIES["fixed"]  # type: ignore[index]
    assert tuple(POLICIES) == POLICY_NAMES


# ---------------------------------------------------------------------- clean instants
@FAST
@given(st.lists(st.integers(0, 2**32 - 1), max_size=20), st.sampled_from([1e-5, 2.5e-6, 1e-3, 2e-5, 1e-6]))
def test_tick_times_are_the_exact_decimal_product_and_within_an_ulp(ticks, tick_s):
    from decimal import Decimal

    clean = tick_times(ticks, tick_s)
    for k, value in zip(ticks, clean.tolist(), strict=True):
        assert value == float(Decimal(repr(tick_s)) * k)
        assert abs(value - k * tick_s) <= np.spacing(k * tick_s)
        assert len(repr(value).replace("e-", "").lstrip("0.")) <= 17


def test_table_times_and_messages_have_no_float_artefacts():
    table = build_table(qc.Timeline(times=[0.0, 0.02089, 0.02529], deltas=[1, -1, 1]))
    assert 2089 * 1e-5 == 0.020890000000000002  # what a plain product gives
    assert table.time_s.tolist() == [0.0, 0.02089, 0.02529]
    message = (r"row 2 \(tick 2529, t=0\.02529 s, actuator 0, unit 1\): toggles 4\.4 ms after its previous "
               r"toggle at t=0\.02089 s \(an OFF gap 4\.4 ms wide\)")
    with pytest.raises(ValueError, match=message):
        table.check_unit_interval(500)


def test_the_quantization_figure_in_the_module_docstring():
    """quantize.py states the worst case added per unit switched at 10 us as ~0.046 % of a level."""
    import qcontrol.export.quantize as module

    plant = qc.Plant.thesis()
    mode = plant.modes()[0]
    figure = abs(mode.coefficient) * abs(mode.pole) * 5e-6
    assert f"{figure:.3%}".rstrip("%") + " %" in module.__doc__.replace("≈ ", "")
    assert abs(mode.coefficient) == pytest.approx(1 / math.sqrt(1 - 0.19**2))
    # one unit step moved by 5 us adds |c| |1 - e^{-s d}| ~ the figure
    step = qc.Timeline(times=[5e-6], deltas=[1], plant=plant)
    r = quantization_report(step, "10us")
    assert r.max_shift_s == pytest.approx(5e-6)
    assert r.residual_difference == pytest.approx(figure, rel=2e-3)


# ---------------------------------------------------------------- review 4b
def test_the_bounds_error_says_where_the_plant_came_from(tmp_path, capsys):
    small = qc.Plant.thesis().replace(units_per_actuator=4, max_level=4)
    step = qc.Timeline.step(0, 5, plant=small)
    timelines_plant = r"outside the bounds \[0, 4\] of the timeline's plant \(order 2"
    with pytest.raises(ValueError, match=timelines_plant):
        build_table(step, plant=step.plant)  # the timeline's plant passed on (as the CLIs do)
    with pytest.raises(ValueError, match=r"of the plant passed as plant= \(order 2"):
        build_table(qc.Timeline.step(0, 5), plant=small)
    with pytest.raises(ValueError, match=r"of the eye model \(order 2"):
        build_table(qc.Timeline.step(0, 5), plant=small, plant_origin="the eye model")
    source = tmp_path / "tl.json"
    source.write_text(step.to_json())
    assert main(["export", str(source)]) == 2
    assert re.search(timelines_plant, capsys.readouterr().err)
    plant_file = tmp_path / "small.json"
    plant_file.write_text(json.dumps(small.to_dict()))
    source.write_text(qc.Timeline.step(0, 5).to_json())
    assert main(["export", str(source), "--plant", str(plant_file)]) == 2
    assert f"of the plant of --plant {plant_file} (order 2" in capsys.readouterr().err


def test_min_interval_strings_are_accepted_like_tick_strings():
    tl = qc.Timeline(times=[0.0, 1e-3, 1.5e-3], deltas=[1, 1, -1])
    assert build_table(tl, policy="fifo", min_interval_s="0.9ms") == build_table(tl, policy="fifo",
                                                                                 min_interval_s=0.9e-3)
    assert build_table(tl, min_interval_s="off").min_interval_s == 0.0 == build_table(tl, min_interval_s="0ms")\
        .min_interval_s
    with pytest.raises(ValueError, match=r"min_interval_s='0.9 parsecs' must be a duration like '10us'"):
        build_table(tl, min_interval_s="0.9 parsecs")
    with pytest.raises(ValueError, match=r"below the minimum switching interval 0.9 ms"):
        build_table(tl, min_interval_s="0.9ms")


def test_export_report_wording_for_one_switch_and_no_net_move(tmp_path, capsys):
    source = tmp_path / "tl.json"
    source.write_text(qc.Timeline(times=[0.0, 0.05], deltas=[1, -1], plant=qc.Plant.thesis()).to_json())
    assert main(["export", str(source), "-o", str(tmp_path / "t.csv")]) == 0
    out = capsys.readouterr().out
    assert "settling (2%) n/a (no net move)" in out and "nan" not in out
    assert "unit wear: max 2 switches on one unit" in out
    source.write_text(qc.Timeline(times=[0.0], deltas=[2], plant=qc.Plant.thesis()).to_json())
    assert main(["export", str(source), "-o", str(tmp_path / "t.csv")]) == 0
    assert "unit wear: max 1 switch on one unit, 2 in all" in capsys.readouterr().out
