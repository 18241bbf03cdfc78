"""settling_time against dense sampling on commands the toolbox designs (issue 9, item 1).

The exact search (critical times + a bracketed root) must agree with a brute-force scan of
the response on a fine grid for every designed command: saccades both ways, pursuits that
go up and down (with and without the 0.9 ms on-time limit), open-loop PWM, on both plant
orders. The examples are derandomised and few, so the run time is bounded.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, reject, settings
from hypothesis import strategies as st

import qcontrol as qc
from qcontrol import metrics

PLANTS = {2: qc.Plant.thesis(), 3: qc.Plant.thesis(order=3)}
DT = 2e-6  # dense grid step (s)


def dense_settling(plant: qc.Plant, timeline: qc.Timeline, half_width: float) -> tuple[float, float]:
    """Bracket ``[t_k, t_k + DT]`` of the last band exit found by sampling every ``DT``."""
    start = timeline.start_time
    final = float(plant.angle_of_level(timeline.final_level))
    t = np.arange(start, timeline.end_time + 2.0, DT)
    error = np.abs(qc.simulate(plant, timeline, t) - final)
    assert np.all(error[-1000:] <= half_width)  # the scan reaches the quiet tail
    outside = np.flatnonzero(error > half_width)
    if outside.size == 0:
        return 0.0, 0.0
    t_k = t[outside[-1]] - start
    return t_k, t_k + DT


def check(plant: qc.Plant, timeline: qc.Timeline, band: float = 0.02) -> None:
    move = abs(float(plant.angle_of_level(timeline.final_level))
               - float(plant.angle_of_level(timeline.initial_level)))
    if move > 0:
        got = metrics.settling_time(plant, timeline, band)
        half_width = band * move
    else:  # a bump back to the start level (pwm's "nearest" landing): an absolute band
        half_width = band * plant.degrees_per_level
        got = metrics.settling_time(plant, timeline, band_deg=half_width)
    low, high = dense_settling(plant, timeline, half_width)
    assert low - 1e-9 <= got <= high + 1e-9, (got, low, high)


def test_issue_example_downward_pursuit_with_on_time_limit():
    plant = PLANTS[3]
    tp = qc.pursuit(plant, "ramp", duration_s=0.4, start_level=3, target_level=2,
                    pulses=20, min_on_time_s=0.0009)
    assert metrics.settling_time(plant, tp) == pytest.approx(0.4479, abs=5e-4)
    check(plant, tp)


levels = st.integers(min_value=0, max_value=16)
shapes = st.sampled_from(["ramp", "half_triangle", "half_sine", "constant_velocity"])


@st.composite
def designed_commands(draw):
    order = draw(st.sampled_from([2, 3]))
    plant = PLANTS[order]
    kind = draw(st.sampled_from(["saccade", "pursuit", "pwm"]))
    if kind == "saccade":
        start = draw(levels)
        target = draw(levels.filter(lambda x: x != start))
        objective = draw(st.sampled_from(["min_switches", "min_time"]))
        return plant, qc.saccade(plant, start, target, objective=objective)
    start = draw(st.integers(min_value=0, max_value=15))
    start, target = draw(st.sampled_from([(start, start + 1), (start + 1, start)]))
    shape = draw(shapes)
    duration = draw(st.sampled_from([0.2, 0.3, 0.4]))
    pulses = draw(st.integers(min_value=15, max_value=25))  # >= 2 fn · duration
    if kind == "pwm":
        return plant, qc.pwm_open_loop(plant, shape, duration_s=duration, start_level=start,
                                       target_level=target, pulses=pulses)
    on_time = draw(st.sampled_from([0.0, 0.0009]))
    try:
        return plant, qc.pursuit(plant, shape, duration_s=duration, start_level=start,
                                 target_level=target, pulses=pulses, min_on_time_s=on_time)
    except ValueError:  # a profile the design refuses (eq 61 reach, on-time limit)
        reject()


@pytest.mark.slow
@settings(max_examples=25, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(designed_commands(), st.sampled_from([0.02, 0.05]))
def test_settling_time_matches_dense_sampling_on_designed_commands(case, band):
    plant, timeline = case
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check(plant, timeline, band)


@pytest.mark.slow  # the dense grid: ~1 s quiet, 2.6 s under load
@pytest.mark.parametrize(("start", "target", "band"), [(14, 12, 0.05)])
def test_a_saccade_down_whose_last_candidate_sits_on_the_band_edge(start, target, band):
    # found by 150 random examples of the property test on the code before the fix (its
    # 25 derandomised ones passed there): brentq's 'f(a) and f(b) must have different signs'
    plant = PLANTS[3]
    check(plant, qc.saccade(plant, start, target, objective="min_switches"), band)
