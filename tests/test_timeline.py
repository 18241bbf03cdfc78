"""Timeline: validation messages, invariants (hypothesis), JSON format, transforms."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import qcontrol as qc


@st.composite
def timelines(draw, max_events: int = 25):
    n = draw(st.integers(0, max_events))
    gaps = draw(st.lists(st.floats(1e-6, 0.05), min_size=n, max_size=n))
    times = np.cumsum(gaps) if n else np.zeros(0)
    lo = draw(st.integers(-16, 0))
    hi = draw(st.integers(max(lo + 1, 0), 16))
    level = draw(st.integers(lo, hi))
    initial = level
    deltas = []
    for _ in range(n):
        target = draw(st.integers(lo, hi).filter(lambda x, current=level: x != current))
        deltas.append(target - level)
        level = target
    return qc.Timeline(times=times, deltas=deltas, initial_level=initial, min_level=lo,
                       max_level=hi)


@given(timelines())
@settings(max_examples=150, deadline=None)
def test_invariants(tl):
    levels = tl.levels_at(np.concatenate(([tl.start_time - 1.0], tl.times)))
    assert levels[0] == tl.initial_level
    np.testing.assert_array_equal(levels[1:], tl.levels)
    assert np.all((tl.levels >= tl.min_level) & (tl.levels <= tl.max_level))
    assert tl.n_switches == int(np.abs(tl.deltas).sum())
    assert sum(tl.unit_switch_counts().values()) == tl.n_switches
    assert tl.final_level == tl.initial_level + int(tl.deltas.sum())
    # every unit's state sequence alternates and ends consistent with the final level
    for (side, unit), times in tl.unit_switch_times().items():
        signed = unit if side == 0 else -unit
        assert np.all(np.diff(times) > 0) if times.size > 1 else True
        on_at_end = (times.size % 2 == 1) != (
            (signed > 0 and tl.initial_level >= signed) or (signed < 0 and tl.initial_level <= signed))
        assert on_at_end == ((signed > 0 and tl.final_level >= signed)
                             or (signed < 0 and tl.final_level <= signed))


@given(timelines())
@settings(max_examples=150, deadline=None)
def test_json_round_trip_is_exact(tl):
    tl = tl.with_meta(method="test", numbers=[1, 2.5])
    again = qc.Timeline.from_json(tl.to_json())
    assert again == tl
    np.testing.assert_array_equal(again.times, tl.times)


@given(timelines(), st.floats(-1.0, 1.0))
@settings(max_examples=100, deadline=None)
def test_shift_and_concatenate(tl, dt):
    moved = tl.shifted(dt)
    np.testing.assert_allclose(moved.times, tl.times + dt)
    tail = qc.Timeline(times=[0.0, 0.01], deltas=[1, -1], initial_level=tl.final_level,
                       min_level=tl.min_level, max_level=max(tl.max_level, tl.final_level + 1))
    joined = tl.then(tail, at=tl.end_time + 0.5)
    assert joined.n_switches == tl.n_switches + 2
    assert joined.final_level == tl.final_level
    assert joined.times[-1] == pytest.approx(tl.end_time + 0.51)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"times": [0.0, 0.02, 0.01], "deltas": [1, 1, 1]}, r"increase strictly: times\[2\]"),
        ({"times": [0.0, float("nan")], "deltas": [1, 1]}, r"times\[1\].*not finite"),
        ({"times": [0.0, 0.0], "deltas": [1, 1]}, "merge simultaneous"),
        ({"times": [0.0, 0.01], "deltas": [1, 1.5]}, r"deltas\[1\]=1.5 must be a nonzero integer"),
        ({"times": [0.0, 0.01], "deltas": [1, 0]}, r"deltas\[1\] is 0"),
        ({"times": [0.0], "deltas": [1, 2]}, "pair up"),
        ({"times": [0.0, 0.01, 0.03], "deltas": [10, 7, 1]},
         r"event 1 at t=0.01 s \(delta \+7\) takes the level to 17, outside the bounds \[0, 16\]"),
        ({"times": [0.0], "deltas": [-1]}, "event 0 .* level to -1"),
        ({"times": [], "deltas": [], "initial_level": 20}, "initial_level=20 is outside"),
        ({"times": [], "deltas": [], "exposures": [(0.1, 0.05)]}, "end=0.05 must be after"),
        ({"times": [], "deltas": [], "exposures": [(0.0, 0.05), (0.04, 0.06)]}, "overlaps"),
        ({"times": [], "deltas": [], "meta": {"x": float("inf")}}, r"meta.x=inf"),
        ({"times": [0.0], "deltas": [True]}, "nonzero integer"),
    ],
)
def test_validation_messages(kwargs, match):
    with pytest.raises(ValueError, match=match):
        qc.Timeline(**kwargs)


def test_from_steps_merges_and_drops_cancelling():
    tl = qc.Timeline.from_steps([0.03, 0.0, 0.01, 0.01], [1, 2, 1, -1])
    assert tl.times.tolist() == [0.0, 0.03]
    assert tl.deltas.tolist() == [2, 1]


def test_then_rejects_level_mismatch_and_overlap():
    a = qc.Timeline(times=[0.0, 0.01], deltas=[2, 1])
    with pytest.raises(ValueError, match="starts at level 0 but the first ends at level 3"):
        a.then(qc.Timeline(times=[0.0], deltas=[1]))
    with pytest.raises(ValueError, match="before the first timeline's last switch"):
        a.then(qc.Timeline(times=[0.0], deltas=[1], initial_level=3), at=0.005)


def test_arrays_are_read_only_and_timeline_immutable():
    tl = qc.Timeline(times=[0.0], deltas=[1])
    with pytest.raises(ValueError):
        tl.times[0] = 1.0
    with pytest.raises(AttributeError):
        tl.initial_level = 3  # type: ignore[misc]
    with pytest.raises(TypeError):
        tl.meta["x"] = 1  # type: ignore[index]


def test_json_format_and_versions():
    tl = qc.Timeline(times=[0.0, 0.012], deltas=[3, 1], exposures=[(0.1, 0.133)],
                     plant=qc.Plant.thesis(), meta={"method": "hand"})
    data = json.loads(tl.to_json())
    assert data["format"] == "qcontrol.timeline/1"
    assert data["events"] == [{"t": 0.0, "delta": 3}, {"t": 0.012, "delta": 1}]
    assert data["exposures"] == [{"start": 0.1, "end": 0.133}]
    assert data["plant"]["natural_frequency_hz"] == 14.4
    data["format"] = "qcontrol.timeline/2"
    with pytest.raises(ValueError, match="major version 2 is not supported"):
        qc.Timeline.from_dict(data)
    data["format"] = "qcontrol.timeline/1.3"   # same major: accepted
    assert qc.Timeline.from_dict(data) == tl
    for broken, match in [({**data, "extra": 1}, "unknown key"),
                          ({**data, "format": "other/1"}, "not a qcontrol timeline"),
                          ({**data, "events": [{"t": 0.0}]}, r"events\[0\]")]:
        with pytest.raises(ValueError, match=match):
            qc.Timeline.from_dict(broken)
    with pytest.raises(ValueError, match="not valid JSON"):
        qc.Timeline.from_json("{")


def test_per_instant_and_unit_counts_for_pair():
    tl = qc.Timeline(times=[0.0, 0.01, 0.02], deltas=[-2, 3, -1], min_level=-16)
    assert tl.switches_per_instant.tolist() == [2, 3, 1]
    assert tl.unit_switch_counts() == {(0, 1): 2, (1, 1): 2, (1, 2): 2}
