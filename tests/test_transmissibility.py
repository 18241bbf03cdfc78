"""Transmissibility of the mount (eq 35) against python-control's frequency response of the
base-excited 2nd-order model, and its closed-form peak and crossover."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import qcontrol as qc
from qcontrol.transmissibility import isolation_frequency_hz, transmissibility, transmissibility_peak


def _base_excited(fn_hz: float, zeta: float) -> control.TransferFunction:
    wn = 2 * math.pi * fn_hz
    return control.tf([2 * zeta * wn, wn**2], [1, 2 * zeta * wn, wn**2])   # Θ(s)/Y(s)


@settings(max_examples=25)
@given(fn=st.floats(1.0, 100.0), zeta=st.floats(0.01, 0.9))
def test_eq35_is_the_gain_of_the_base_excited_model(fn, zeta):
    plant = qc.Plant.second_order(natural_frequency_hz=fn, damping_ratio=zeta)
    f = np.logspace(-2, 3, 200) * fn / 10
    expected = control.frequency_response(_base_excited(fn, zeta), 2 * np.pi * f).magnitude.ravel()
    np.testing.assert_allclose(transmissibility(plant, f), expected, rtol=1e-10)


def test_the_thesis_plant_rings_near_14_hz_and_isolates_above_20():
    plant = qc.Plant.thesis()
    f = np.linspace(0.1, 100.0, 200001)
    gain = transmissibility(plant, f)
    peak_hz, peak = transmissibility_peak(plant)
    assert peak_hz == pytest.approx(f[gain.argmax()], abs=1e-3) and peak == pytest.approx(gain.max(), rel=1e-7)
    crossing = f[1:][(gain[:-1] >= 1) & (gain[1:] < 1)]
    assert crossing.size == 1 and crossing[0] == pytest.approx(isolation_frequency_hz(plant), abs=1e-3)
    assert float(transmissibility(plant, 1000.0)) == pytest.approx(2 * 0.19 * 14.4 / 1000, rel=0.01)


def test_a_third_order_plant_uses_its_oscillatory_mode():
    p3 = qc.Plant.thesis(order=3)
    p2 = qc.Plant.second_order(natural_frequency_hz=p3.natural_frequency_hz, damping_ratio=p3.damping_ratio)
    f = [5.0, 11.4, 50.0]
    np.testing.assert_array_equal(transmissibility(p3, f), transmissibility(p2, f))


def test_bad_input():
    with pytest.raises(ValueError, match="frequency_hz=.* must be finite and non-negative"):
        transmissibility(qc.Plant.thesis(), [-1.0])
    with pytest.raises(TypeError, match="plant=float must be a qcontrol.Plant"):
        transmissibility(14.4, [1.0])
