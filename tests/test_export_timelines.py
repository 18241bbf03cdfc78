"""Hand-made command timelines shared by the export and hardware tests (and checks on them).

Until ``qc.saccade`` / ``qc.pursuit`` exist these stand in for them:

* :func:`saccade_timeline`: a 3-switch *bounded* move 0 -> 4 (levels 3, 1, 4) whose switch
  times are solved here (scipy least squares on the eq 62-63 residual) so the residual
  vibration on the 2nd-order thesis plant is zero: the kind of command MSDSVS produces;
* :func:`pursuit_timeline`: a 20-pulse PWM ramp 0 -> 1 level over 0.36 s on the
  3rd-order plant (Table 13 shape), ending ON at level 1.

The hypothesis strategy :func:`timelines` generates random valid timelines.
"""

from __future__ import annotations

import functools

import numpy as np
from hypothesis import strategies as st
from scipy.optimize import least_squares

import qcontrol as qc


@functools.cache
def _saccade_times() -> tuple[float, float, float]:
    plant = qc.Plant.thesis()
    pole = plant.modes()[0].pole
    amplitudes = np.array([3.0, -2.0, 3.0])

    def residual(gaps):
        t = np.array([0.0, gaps[0], gaps[0] + gaps[1]])
        z = np.sum(amplitudes * np.exp(-pole * t))  # eqs 62-63: Σ A_i e^{-s t_i} = 0
        return [z.real, z.imag]

    solution = least_squares(residual, [0.022, 0.0067], bounds=([1e-3, 1e-3], [0.1, 0.1]), xtol=1e-15,
                             ftol=1e-15, gtol=1e-15)
    g1, g2 = solution.x
    return 0.0, float(g1), float(g1 + g2)


def saccade_timeline() -> qc.Timeline:
    """3-switch vibration-free bounded move 0 -> 4 on the 2nd-order thesis plant."""
    return qc.Timeline(times=list(_saccade_times()), deltas=[3, -2, 3], plant=qc.Plant.thesis(),
                       exposures=[(0.05, 0.083)], meta={"method": "hand-made 3-switch ZV"})


def pursuit_timeline(pulses: int = 20, duration: float = 0.36) -> qc.Timeline:
    """PWM ramp: pulse k of ``pulses`` has duty k/pulses; ends ON (3rd-order plant)."""
    period = duration / pulses
    times, deltas = [], []
    for k in range(1, pulses):
        start = (k - 1) * period
        times += [start, start + period * k / pulses]
        deltas += [1, -1]
    times.append((pulses - 1) * period)
    deltas.append(1)
    return qc.Timeline(times=times, deltas=deltas, plant=qc.Plant.thesis(order=3),
                       exposures=[(0.0, duration)], meta={"method": "hand-made PWM ramp"})


@st.composite
def timelines(draw, *, pair: bool | None = None, max_events: int = 12, min_gap: float = 1e-3,
              moving: bool = False):
    """Random valid timelines: gaps >= ``min_gap`` so no tick up to 1 ms collides; with
    ``moving``, at least one event and a final level other than the initial one (by
    construction, not by discarding draws)."""
    pair = draw(st.booleans()) if pair is None else pair
    lo, hi = (-16, 16) if pair else (0, 16)
    level = draw(st.integers(lo, hi))
    initial = level
    n = draw(st.integers(1 if moving else 0, max_events))
    t = draw(st.floats(0.0, 0.01, allow_nan=False))
    times, deltas = [], []
    for i in range(n):
        last = moving and i == n - 1  # the last event must not return to the initial level
        target = draw(st.integers(lo, hi).filter(
            lambda x, current=level, last=last: x != current and not (last and x == initial)))
        times.append(t)
        deltas.append(target - level)
        level = target
        t += draw(st.floats(min_gap, 0.05, allow_nan=False))
    plant = draw(st.sampled_from([None, qc.Plant.thesis(pair=pair), qc.Plant.thesis(order=3, pair=pair)]))
    meta = draw(st.sampled_from([{}, {"method": "random", "note": "*/ tricky \"text\""}]))
    exposures = draw(st.sampled_from([(), ((0.001, 0.002),), ((0.0, 0.01), (0.02, 0.05))]))
    return qc.Timeline(times=times, deltas=deltas, initial_level=initial, min_level=lo, max_level=hi,
                       plant=plant, meta=meta, exposures=exposures)


def test_saccade_helper_is_vibration_free_and_bounded():
    tl = saccade_timeline()
    assert qc.residual(qc.Plant.thesis(), tl).amplitude < 1e-9
    assert tl.levels.tolist() == [3, 1, 4]
    assert tl.n_switches == 8


def test_pursuit_helper_is_a_pulse_train_ending_on():
    tl = pursuit_timeline()
    assert tl.final_level == 1 and tl.n_events == 39
    assert set(tl.levels.tolist()) == {0, 1}


def designed_timeline(kind: str) -> qc.Timeline:
    """``qc.saccade`` (MSDSVS, 0 -> 4, 2nd order) or ``qc.pursuit`` (Table 13-like ramp, 3rd
    order) from the synthesis packages."""
    if kind == "saccade":
        return qc.saccade(qc.Plant.thesis(), start_level=0, target_level=4)
    plant = qc.Plant.thesis(order=3)
    profile = qc.profiles.Profile.named("ramp", duration=0.36, amplitude=1, units="levels",
                                        degrees_per_level=plant.degrees_per_level)
    return qc.pursuit(plant, profile, duration_s=0.36, start_level=0, target_level=1, pulses=20)
