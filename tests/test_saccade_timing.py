"""Closure solver, pattern enumeration and timing structures of the saccade package."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq

import qcontrol as qc
from qcontrol.synth.saccade.patterns import (
    Structure,
    amplitude_patterns,
    level_bounds,
    structures,
)
from qcontrol.synth.saccade.search import ProblemSet, SearchLimits, fewest_switches
from qcontrol.synth.saccade.timing import ClosureBatch, Oscillator, closure_cells, refine

PLANT = qc.Plant.thesis()
OSC = Oscillator.of(PLANT)


def all_roots(batch: ClosureBatch, kappa: float = OSC.kappa):
    return [r for cell in closure_cells(kappa, batch) for r in refine(kappa, batch, cell)]


def one(value):
    return np.array([value])


# ---------------------------------------------------------------------- oscillator
def test_oscillator_matches_the_plant_poles():
    assert OSC.decay_rate == pytest.approx(PLANT.damping_ratio * PLANT.natural_frequency)
    assert OSC.damped_frequency == pytest.approx(PLANT.damped_frequency)
    zeta = PLANT.damping_ratio
    assert OSC.kappa == pytest.approx(zeta / math.sqrt(1 - zeta**2))


def test_residual_vector_vanishes_iff_foundation_residual_does():
    # the continuous ZV shaper cancels exactly; its residual vector must vanish too
    k = math.exp(-OSC.kappa * math.pi)
    times, deltas = [0.0, math.pi / OSC.damped_frequency], [1.0, k]
    assert abs(OSC.residual_vector(times, deltas)) < 1e-12
    tl = qc.Timeline(times=[0.0, 0.01], deltas=[1, 1])
    r = qc.residual(PLANT, tl)
    # |R| e^{-σ t_N} |c| is the foundation's amplitude (eqs 62-63)
    c = abs(PLANT.modes()[0].coefficient)
    assert c * math.exp(-OSC.decay_rate * 0.01) * abs(OSC.residual_vector(tl.times, tl.deltas)) \
        == pytest.approx(r.amplitude, rel=1e-12)


def test_third_order_oscillator_is_its_complex_pair():
    p3 = qc.Plant.thesis(order=3)
    osc = Oscillator.of(p3)
    assert osc.damped_frequency == pytest.approx(p3.damped_frequency)
    assert osc.decay_rate == pytest.approx(p3.decay_rate)


# ---------------------------------------------------------------------- closure solver
@settings(max_examples=60, deadline=None)
@given(
    theta=st.floats(0.05, 5.0),
    extra=st.floats(0.05, 3.0),
    beta=st.complex_numbers(min_magnitude=0.2, max_magnitude=5, allow_nan=False,
                            allow_infinity=False),
    gamma=st.complex_numbers(min_magnitude=0.2, max_magnitude=5, allow_nan=False,
                             allow_infinity=False),
)
def test_closure_finds_a_planted_root(theta, extra, beta, gamma):
    t = theta + extra
    alpha = -(beta * OSC.phasor(theta) + gamma * OSC.phasor(t))  # (θ, T) solves it by design
    batch = ClosureBatch(one(complex(alpha)), one(beta), one(gamma), one(0.0), one(8.0),
                         one(0.0), one(8.2))
    roots = all_roots(batch)
    assert any(abs(r.theta - theta) < 1e-7 and abs(r.t - t) < 1e-7 for r in roots)
    for r in roots:  # every reported root really closes the vectors
        assert abs(alpha + beta * OSC.phasor(r.theta) + gamma * OSC.phasor(r.t)) < 1e-9 * (
            abs(alpha) + abs(beta) * math.exp(OSC.kappa * r.theta)
            + abs(gamma) * math.exp(OSC.kappa * r.t))


def test_closure_respects_bounds_and_gap():
    alpha, beta, gamma = 1 + 0j, -1 + 0j, 1 + 0j  # +1 -1 +1: roots at 15.7 / 23.8 ms, ...
    free = all_roots(ClosureBatch(one(alpha), one(beta), one(gamma), one(1e-6), one(12.0),
                                  one(1e-6), one(12.0)))
    assert len(free) >= 2
    first = min(free, key=lambda r: r.t)
    assert OSC.time(first.t) == pytest.approx(0.0237593, abs=1e-6)
    # forbid that root through the gap constraint: only later roots remain
    gap = first.t - first.theta + 0.01
    later = all_roots(ClosureBatch(one(alpha), one(beta), one(gamma), one(1e-6), one(12.0),
                                   one(gap), one(12.0)))
    assert all(r.t - r.theta >= gap for r in later)
    assert all(abs(r.t - first.t) > 1e-6 for r in later)


def test_closure_detects_a_root_pair_inside_one_grid_cell():
    """Two roots 4e-3 rad apart inside one 0.5-rad cell: no sign change between grid points,
    only the parabola (tangency) test can see them."""
    beta, gamma, theta0 = 1.0 + 0j, -1.3 + 0.4j, 1.0

    def phase(theta, alpha):  # Im q of the closure, written out independently
        w = -(alpha + beta * OSC.phasor(theta))
        t = (np.log(abs(w)) - np.log(abs(gamma))) / OSC.kappa
        return float(np.sin(np.angle(w) - np.angle(gamma) - t))

    def alpha_of(t0):  # (θ0, t0) is a root by construction
        return -(beta * OSC.phasor(theta0) + gamma * OSC.phasor(t0))

    def slope(t0, h=1e-6):
        a = alpha_of(t0)
        return (phase(theta0 + h, a) - phase(theta0 - h, a)) / (2 * h)

    t0 = brentq(slope, 1.2, 1.4)  # a double root at θ0: value and slope vanish
    alpha = complex(alpha_of(t0)) + 1e-6  # split it into two nearby simple roots
    batch = ClosureBatch(one(alpha), one(beta), one(gamma), one(0.0), one(6.0), one(0.0),
                         one(12.0))
    fine = sorted(r.theta for c in closure_cells(OSC.kappa, batch, spacing=1e-4)
                  for r in refine(OSC.kappa, batch, c) if abs(r.theta - theta0) < 0.1)
    coarse = sorted(r.theta for c in closure_cells(OSC.kappa, batch, spacing=0.5)
                    for r in refine(OSC.kappa, batch, c) if abs(r.theta - theta0) < 0.1)
    assert len(fine) == 2 and 1e-3 < fine[1] - fine[0] < 1e-2
    assert coarse == pytest.approx(fine, abs=1e-9)


def test_closure_refuses_undamped():
    batch = ClosureBatch(one(1 + 0j), one(1 + 0j), one(1 + 0j), one(0.0), one(1.0), one(0.0),
                         one(2.0))
    with pytest.raises(ValueError, match="kappa=0.0 must be > 0"):
        closure_cells(0.0, batch)
    with pytest.raises(ValueError, match="spacing=0 must be > 0"):
        closure_cells(0.2, batch, spacing=0)


# ---------------------------------------------------------------------- patterns
def brute_patterns(move, switches, events, lower, upper, cap=None):
    """Independent enumeration: every tuple of nonzero integers, filtered."""
    limit = switches if cap is None else cap
    values = [a for a in range(-limit, limit + 1) if a]
    out = []
    for pattern in itertools.product(values, repeat=events):
        levels = np.cumsum(pattern)
        if (sum(pattern) == move and sum(map(abs, pattern)) == switches
                and levels.min() >= lower and levels.max() <= upper):
            out.append(pattern)
    return sorted(out)


@pytest.mark.parametrize(("move", "switches", "events", "lower", "upper", "cap"), [
    (1, 3, 3, 0, 1, None), (1, 3, 2, 0, 16, None), (2, 4, 3, 0, 2, None), (2, 4, 4, 0, 6, None),
    (4, 4, 3, 0, 4, None), (-3, 5, 3, -3, 0, None), (3, 5, 4, -2, 6, 2), (5, 7, 3, -4, 8, None),
])
def test_amplitude_patterns_match_brute_force(move, switches, events, lower, upper, cap):
    ours = list(amplitude_patterns(move, switches, events, lower, upper, cap))
    assert ours == brute_patterns(move, switches, events, lower, upper, cap)


def test_pattern_parity_and_impossible_requests_are_empty():
    assert list(amplitude_patterns(4, 5, 3, 0, 4)) == []  # Σ|A| must have the move's parity
    assert list(amplitude_patterns(4, 3, 3, 0, 4)) == []  # fewer toggles than the move
    assert list(amplitude_patterns(2, 2, 3, 0, 2)) == []  # 3 events need 3 toggles


def test_level_bounds_modes_and_errors():
    p = qc.Plant.thesis()
    assert level_bounds(p, 10, 6, "bounded") == (6, 10)
    assert level_bounds(p, 10, 6, "actuator") == (0, 16)
    assert level_bounds(p, -3, 6, "pair") == (-16, 16)
    with pytest.raises(ValueError, match="target_level=17 is outside the plant's level range"):
        level_bounds(p, 0, 17, "bounded")
    with pytest.raises(ValueError, match="start_level=-1 is outside the plant's level range"):
        level_bounds(p, -1, 4, "actuator")
    with pytest.raises(ValueError, match="outside the antagonistic pair's level range"):
        level_bounds(p, 0, -17, "pair")
    with pytest.raises(ValueError, match="levels='both' must be one of"):
        level_bounds(p, 0, 4, "both")
    with pytest.raises(ValueError, match="target_level=2.5 must be an integer level"):
        level_bounds(p, 0, 2.5, "bounded")


def test_structures_place_interior_switches_pi_apart():
    found = structures(5, 3.5 * math.pi, 0.0)
    names = [s.name for s in found]
    assert names == ["interior m=(1, 2)", "interior m=(1, 3)", "interior m=(2, 3)"]
    angles = found[0].angles(0.3, 9.0)
    assert angles[2] - angles[1] == pytest.approx(math.pi)
    assert angles[3] - angles[1] == pytest.approx(2 * math.pi)
    assert structures(2, 10.0, 0.0) == ()


def test_structure_limits_enforce_the_separation():
    s = Structure("theta2=delta", (0, 0, 1, 2), (0.0, 0.1, 0.0, 0.0))
    assert s.limits(0.1) == pytest.approx((0.2, 0.1))
    assert s.limits(0.2) is None  # the fixed pair is closer than the separation
    tail = Structure("T=theta3+delta", (0, 1, 2, 2), (0.0, 0.0, 0.0, 0.1))
    assert tail.limits(0.1) == pytest.approx((0.1, 0.1))


def test_problem_set_skips_degenerate_structures():
    problems = ProblemSet.empty()
    # β = A2 − A3 e^{κπ} cannot vanish for integers, but a structure with no θ event can't
    problems.add(OSC, (1, 1), Structure("x", (0, 2), (0.0, 0.0)), 1e-6)
    assert problems.entries == []


def test_search_limits_event_counts():
    lim = SearchLimits(0, 4, None, 0.0, 2 * math.pi, 10)
    assert lim.event_limit(10) == 4 and lim.complete_for(10)
    lim = SearchLimits(0, 4, None, 0.1, 2 * math.pi, 10)
    assert lim.event_limit(10) == 4 and lim.complete_for(4) and not lim.complete_for(5)
    assert "minimum interval" in lim.incomplete_note()
    lim = SearchLimits(0, 4, None, 0.0, 3.5 * math.pi, 10, max_events=3)
    assert lim.event_limit(10) == 3 and not lim.complete_for(10)


def test_zero_move_is_refused_by_the_search():
    with pytest.raises(ValueError, match="move=0"):
        fewest_switches(OSC, 0, SearchLimits(0, 4, None, 0.0, 6.0, 4))


def test_a_root_exactly_on_a_grid_point_is_kept():
    """Found by hypothesis: θ = 1.0 is a scan grid point, where the vectorised scan and the
    scalar refinement round the phase miss (~1e-16) to opposite signs."""
    theta, t, beta, gamma = 1.0, 2.0, 1.0625 - 1j, 0.5j
    alpha = -(beta * OSC.phasor(theta) + gamma * OSC.phasor(t))
    batch = ClosureBatch(one(complex(alpha)), one(beta), one(gamma), one(0.0), one(8.0),
                         one(0.0), one(8.2))
    roots = all_roots(batch)
    assert any(abs(r.theta - theta) < 1e-7 and abs(r.t - t) < 1e-7 for r in roots)
