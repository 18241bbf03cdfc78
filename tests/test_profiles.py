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


@pytest.mark.parametrize("shape", ["ramp", "half_sine", "constant_velocity"])
@pytest.mark.parametrize("direction", [1, -1])
def test_the_default_size_is_one_level_in_either_unit(shape, direction):
    """Found by tests/test_input_fuzz.py: with units="degrees" an omitted amplitude or
    velocity gave one *degree*, not the documented one level (a scenario
    `{shape: constant_velocity, units: degrees}` left its increment)."""
    peak = {"ramp": 0.2, "half_sine": 0.1, "constant_velocity": 0.2}[shape]  # t of the peak
    for units in ("levels", "degrees"):
        p = Profile.named(shape, duration=0.2, units=units, degrees_per_level=0.833,
                          direction=direction)
        assert float(p(peak)) == pytest.approx(direction * 0.833)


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
        ({"shape": "constant_velocity", "amplitude": 1}, "does not apply to constant_velocity"),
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
                           "constant_velocity", "smoothstep", "minimum_jerk", "trapezoid",
                           "s_curve", "samples", "expression"}
    with pytest.raises(ValueError, match="duration"):
        Profile.named("ramp", duration=0.0)


@pytest.mark.parametrize(
    ("function", "match"),
    [
        (lambda t: np.asarray(t)[..., None], r"returned shape \(3, 1\) for times of shape \(3,\)"),
        (lambda t: np.array([0.3, 0.2]), r"returned shape \(2,\) for times of shape \(3,\)"),
        (lambda t: 0.3 + 0j * np.asarray(t), r"returned complex values"),
        (lambda t: complex(t, 0.0), r"returned complex values"),  # scalar-only, complex
        (lambda t: None, r"returned None, not numbers"),
        (lambda t: "a", r"returned 'a', not numbers"),
    ],
)
def test_callables_returning_anything_but_one_real_angle_per_time_are_refused(function, match):
    # review 5b: numpy's "setting an array element with a sequence.", or a ComplexWarning
    with pytest.raises(ValueError, match=r"^profile: the callable " + match):
        Profile.from_callable(function, duration=0.4)


def test_callable_outputs_are_checked_on_every_evaluation_too():
    fixed = Profile.from_callable(lambda t: np.zeros(3), duration=0.4)  # fits the 3-point probe
    with pytest.raises(ValueError, match=r"returned shape \(3,\) for times of shape \(5,\)"):
        fixed(np.linspace(0.0, 0.4, 5))
    rate = Profile.from_callable(lambda t: t, duration=0.4, derivative=lambda t: np.ones(3))
    with pytest.raises(ValueError, match=r"^profile derivative: the callable returned shape"):
        rate.derivative(np.linspace(0.0, 0.4, 7))
    # what is fine: scalars (broadcast), length-1 arrays, lists, scalar-only callables
    for ok in (lambda t: 0.3, lambda t: np.array([0.3]), lambda t: [0.3] * np.size(t),
               lambda t: min(float(t), 0.3)):
        np.testing.assert_allclose(Profile.from_callable(ok, duration=0.4)([0.35, 0.4]), 0.3)


@pytest.mark.parametrize("name", ["amplitude", "velocity"])
@pytest.mark.parametrize("value", [float("nan"), float("inf")])
def test_sizes_must_be_finite_and_the_error_names_the_parameter(name, value):
    # review 5b: amplitude=nan was reported as amplitude_deg=nan
    shape = "constant_velocity" if name == "velocity" else "ramp"
    with pytest.raises(ValueError, match=rf"^{name}={value!r} must be a finite number"):
        Profile.named(shape, duration=0.3, **{name: value})


def test_the_default_size_is_one_level_in_the_given_direction():
    down = Profile.named("half_sine", duration=0.4, direction=-1, degrees_per_level=0.8)
    assert float(down(0.2)) == pytest.approx(-0.8)
    cv = Profile.named("constant_velocity", duration=0.4, direction=-1, degrees_per_level=0.8)
    assert float(cv.derivative(0.1)) == pytest.approx(-0.8 / 0.4)  # one level over the duration
    assert Profile.named("ramp", duration=0.4).amplitude_deg == PSI  # up by default
    spec = Profile.from_spec({"shape": "abs_sine"}, duration=0.4, degrees_per_level=0.8,
                             direction=-1)
    assert spec.amplitude_deg == -0.8
    with pytest.raises(ValueError, match=r"direction=0 must be 1 or -1"):
        Profile.named("ramp", duration=0.4, direction=0)
