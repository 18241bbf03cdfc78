"""Pursuit profiles: values, derivatives (against finite differences), specs and errors."""

from __future__ import annotations

import numpy as np
import pytest

from qcontrol.profiles import SHAPES, Profile

PSI = 0.6407


@pytest.mark.parametrize("shape", ["ramp", "half_triangle", "half_sine", "abs_sine"])
def test_named_shapes_values_and_rates(shape):
    duration = 0.36
    p = Profile.named(shape, duration=duration, amplitude=1.0, units="levels",
                      degrees_per_level=PSI)
    t = np.linspace(0.001, duration - 0.001, 997)
    h = 1e-7
    numeric = (p(t + h) - p(t - h)) / (2 * h)
    smooth = np.abs(t - duration / 2) > 1e-4  # triangle and |sin| have a kink at T/2
    np.testing.assert_allclose(p.derivative(t)[smooth], numeric[smooth], rtol=1e-5, atol=1e-6)
    assert float(p(0.0)) == pytest.approx(0.0, abs=1e-15)
    expected_peak = {"ramp": PSI, "half_triangle": PSI, "half_sine": PSI, "abs_sine": PSI}[shape]
    assert np.max(p(np.linspace(0, duration, 10001))) == pytest.approx(expected_peak, rel=1e-6)
    # held outside [0, T], zero rate outside
    assert float(p(duration + 1)) == pytest.approx(float(p(duration)))
    assert float(p.derivative(-0.1)) == 0.0


def test_specific_shapes():
    tri = Profile.named("half_triangle", duration=0.36, degrees_per_level=PSI)
    assert float(tri(0.18)) == pytest.approx(PSI) and float(tri(0.36)) == pytest.approx(0.0)
    absin = Profile.named("abs_sine", duration=0.35, amplitude=2.0, units="degrees")
    assert float(absin(0.35 / 4)) == pytest.approx(2.0) and float(absin(0.175)) == pytest.approx(0.0, abs=1e-12)
    cv = Profile.named("constant_velocity", duration=0.035, velocity=8.0, units="degrees")
    assert float(cv(0.035)) == pytest.approx(0.28) and float(cv.derivative(0.01)) == 8.0


def test_samples_and_callable():
    p = Profile.from_samples([0, 0.1, 0.3], [0, 1, 0.5], units="levels", degrees_per_level=PSI)
    assert float(p(0.05)) == pytest.approx(0.5 * PSI)
    assert float(p.derivative(0.2)) == pytest.approx(-0.5 * PSI / 0.2)
    c = Profile.from_callable(lambda t: np.sin(t), duration=1.0)
    assert float(c.derivative(0.3)) == pytest.approx(np.cos(0.3), rel=1e-8)


@pytest.mark.parametrize(
    ("spec", "match"),
    [
        ({"shape": "zigzag"}, "shape.*not one of"),
        ({"shape": "ramp", "amplitud": 1}, "unknown key.*amplitud"),
        ({"shape": "ramp", "units": "radians"}, "units"),
        ({"shape": "constant_velocity"}, "velocity"),
        ({"shape": "ramp", "velocity": 1}, "only applies"),
        ({"shape": "samples", "times": [0, 0.1], "values": [0, 1]}, "duration_s"),
        ({"shape": "samples", "times": [0.1, 0.2], "values": [0, 1]}, "start at 0"),
    ],
)
def test_spec_errors_name_the_field(spec, match):
    with pytest.raises(ValueError, match=match):
        Profile.from_spec(spec, duration=0.5, degrees_per_level=PSI, where="task.profile")


def test_all_shapes_listed():
    assert set(SHAPES) == {"ramp", "half_triangle", "half_sine", "abs_sine",
                           "constant_velocity", "samples"}
    with pytest.raises(ValueError, match="duration"):
        Profile.named("ramp", duration=0.0)
