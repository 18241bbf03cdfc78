"""Algorithm 1 (§6.3.2) written a second time, straight from the thesis's equations, with
the literal bookkeeping of eqs 49–58 (a residual carried as one equivalent impulse
``(B, Φ, t_r)``) instead of the package's modal states, and compared with ``qc.pursuit``
on the four Table 13 profiles. Nothing here imports ``qcontrol.synth.pursuit``."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

import qcontrol as qc
from qcontrol.profiles import Profile

PLANT3 = qc.Plant.thesis(order=3)
TABLE13 = [("ramp", 0.5, 18), ("half_triangle", 0.36, 20), ("half_sine", 0.407, 20),
           ("abs_sine", 0.35, 20)]


def _profile(shape, duration):
    return Profile.named(shape, duration=duration, amplitude=1, units="levels",
                         degrees_per_level=PLANT3.degrees_per_level)


def thesis_algorithm1(plant, profile, duration, pulses):
    """Eqs 45–60 for a move 0 → 1 level; returns (times, deltas, targets, target instants)."""
    design = plant.second_order_part()
    psi_deg = plant.degrees_per_level
    sigma, wd = design.decay_rate, design.damped_frequency
    root = math.sqrt(1 - design.damping_ratio**2)
    psi = math.atan(root / design.damping_ratio)  # eq 44
    lag = plant.time_constant_s or 0.0
    midpoint = 0.5 * psi_deg
    t_on = [duration * (j - 1) / pulses for j in range(1, pulses + 2)]  # eq 45
    t_on[-1] = duration
    targets = [float(profile(t) + lag * profile.derivative(t)) for t in t_on[1:]]  # eqs 48, 42

    def combine(parts, at):  # eqs 49–58: decayed amplitudes and phases summed at ``at``
        b1 = sum(b * math.exp(-sigma * (at - tr)) * math.cos(wd * (at - tr) + ph)
                 for b, ph, tr in parts)
        b2 = sum(b * math.exp(-sigma * (at - tr)) * math.sin(wd * (at - tr) + ph)
                 for b, ph, tr in parts)
        return math.hypot(b1, b2), math.atan2(b2, b1)

    residual, high, times, deltas = (0.0, 0.0, 0.0), False, [], []
    for j in range(pulses):
        start, end, target = t_on[j], t_on[j + 1], targets[j]
        crossing = (target > midpoint) != high  # §6.3.2: the target passes the midpoint
        high = high != crossing
        reference = psi_deg if high else 0.0
        a_on = 0 if crossing else (-1 if high else 1)  # no ON at the crossing; signs inverted
        a_off = 1 if high else -1

        def parts(t_off, a_on=a_on, a_off=a_off, start=start, residual=residual):
            on = [(-a_on, psi, start)] if a_on else []  # eqs 50, 53
            return [residual, *on, (-a_off, psi, t_off)]  # eqs 49, 52; 51, 54

        def miss(t_off, end=end, reference=reference, target=target, parts=parts):
            b, phase = combine(parts(t_off), t_off)  # eqs 55–56
            return reference + psi_deg * b / root * math.exp(-sigma * (end - t_off)) \
                * math.sin(wd * (end - t_off) + phase) - target  # eq 59

        t_off = brentq(miss, start, end, xtol=1e-13)  # eq 60 brackets the root
        if a_on:
            times.append(start)
            deltas.append(a_on)
        times.append(t_off)
        deltas.append(a_off)
        residual = (*combine(parts(t_off), t_off), t_off)  # Algorithm 1 line 10
    return np.array(times), np.array(deltas), np.array(targets), np.array(t_on[1:])


@pytest.mark.parametrize(("shape", "duration", "pulses"), TABLE13)
def test_package_algorithm1_equals_the_thesis_equations(shape, duration, pulses):
    profile = _profile(shape, duration)
    times, deltas, targets, instants = thesis_algorithm1(PLANT3, profile, duration, pulses)
    ours = qc.pursuit(PLANT3, profile, duration_s=duration, pulses=pulses, tail=False)
    assert ours.deltas.tolist() == deltas.tolist()
    np.testing.assert_allclose(ours.times, times, rtol=0, atol=1e-9)
    # and the independent command meets its targets on the design model (eq 59)
    reached = qc.simulate(PLANT3.second_order_part(),
                          qc.Timeline(times, deltas, plant=PLANT3.second_order_part()), instants)
    np.testing.assert_allclose(reached, targets, rtol=0, atol=1e-9)


def test_table13_ramp_shortfall_is_the_algorithm_not_the_code():
    """On the ramp the thesis's Algorithm 1, implemented twice, is behind open-loop PWM."""
    profile = _profile("ramp", 0.5)
    times, deltas, _, _ = thesis_algorithm1(PLANT3, profile, 0.5, 18)
    independent = qc.Timeline(times, deltas)
    ours = qc.pursuit(PLANT3, profile, duration_s=0.5, pulses=18, tail=False)
    pwm = qc.pwm_open_loop(PLANT3, profile, duration_s=0.5, pulses=18)
    rms = {name: qc.metrics.rms_error(PLANT3, tl, profile, (0.0, 0.5))
           for name, tl in (("independent", independent), ("ours", ours), ("pwm", pwm))}
    assert rms["independent"] == pytest.approx(rms["ours"], rel=1e-6)
    assert rms["independent"] > 1.5 * rms["pwm"]  # the documented shortfall (0.0409 vs 0.0198)
    # on the other three profiles Algorithm 1 is ahead of the open-loop PWM
    for shape, duration, pulses in TABLE13[1:]:
        profile = _profile(shape, duration)
        times, deltas, _, _ = thesis_algorithm1(PLANT3, profile, duration, pulses)
        pwm = qc.pwm_open_loop(PLANT3, profile, duration_s=duration, pulses=pulses)
        window = (0.0, duration)
        assert qc.metrics.rms_error(PLANT3, qc.Timeline(times, deltas), profile, window) \
            < qc.metrics.rms_error(PLANT3, pwm, profile, window)
