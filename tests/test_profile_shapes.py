"""Rest-to-rest profile shapes and formulas (issue 9, item 19): closed forms, endpoints,
zero end velocities, symmetry, monotony; the expression form's whitelist; use from
qc.pursuit and from YAML scenarios."""

from __future__ import annotations

import numpy as np
import pytest

import qcontrol as qc
from qcontrol.expressions import MAX_CHARACTERS, MAX_NODES, compile_expression
from qcontrol.profiles import Profile

T, A = 0.36, 0.6407
REST_TO_REST = [("smoothstep", {}), ("minimum_jerk", {}), ("trapezoid", {}),
                ("trapezoid", {"accel_fraction": 0.1}), ("trapezoid", {"accel_fraction": 0.5}),
                ("s_curve", {}), ("s_curve", {"accel_fraction": 0.2, "jerk_fraction": 0.5}),
                ("s_curve", {"accel_fraction": 0.5, "jerk_fraction": 0.1})]
t = np.linspace(0.0, T, 20001)


@pytest.mark.parametrize(("shape", "fractions"), REST_TO_REST)
def test_rest_to_rest_endpoints_symmetry_monotony_and_rate(shape, fractions):
    p = Profile.named(shape, duration=T, amplitude=A, units="degrees", **fractions)
    y, v = p(t), p.derivative(t)
    assert float(p(0.0)) == pytest.approx(0.0, abs=1e-15) and float(p(T)) == pytest.approx(A, rel=1e-12)
    assert float(p.derivative(0.0)) == pytest.approx(0.0, abs=1e-9)  # starts at rest
    assert float(p.derivative(T)) == pytest.approx(0.0, abs=1e-9)  # and ends at rest
    np.testing.assert_allclose(y + y[::-1], A, atol=1e-12)  # point-symmetric about (T/2, A/2)
    np.testing.assert_allclose(v, v[::-1], atol=1e-9)
    assert np.all(np.diff(y) >= -1e-15) and np.all(v >= -1e-12)  # monotone
    np.testing.assert_allclose(np.trapezoid(v, t), A, rtol=1e-6)  # the rate integrates to it
    h = 1e-7
    inner = t[1:-1]
    np.testing.assert_allclose(p.derivative(inner), (p(inner + h) - p(inner - h)) / (2 * h),
                               rtol=1e-5, atol=1e-4)


def test_smoothstep_and_minimum_jerk_match_their_closed_forms():
    s = t / T
    np.testing.assert_allclose(Profile.named("smoothstep", duration=T, amplitude=A, units="degrees")(t),
                               A * (3 * s**2 - 2 * s**3), atol=1e-15)
    mj = Profile.named("minimum_jerk", duration=T, amplitude=A, units="degrees")
    np.testing.assert_allclose(mj(t), A * (10 * s**3 - 15 * s**4 + 6 * s**5), atol=1e-15)
    # minimum jerk: the acceleration is zero at both ends too (second difference of the rate)
    dt = 1e-6
    assert abs(float(mj.derivative(dt) - mj.derivative(0.0)) / dt) < 1e-3 * A / T**2


def test_trapezoid_is_constant_acceleration_cruise_and_deceleration():
    f = 0.25
    p = Profile.named("trapezoid", duration=T, amplitude=A, units="degrees", accel_fraction=f)
    ta, vmax = f * T, A / (T - f * T)
    accel, cruise, decel = t < ta, (t >= ta) & (t <= T - ta), t > T - ta
    np.testing.assert_allclose(p(t[accel]), 0.5 * vmax / ta * t[accel] ** 2, atol=1e-14)
    np.testing.assert_allclose(p.derivative(t[cruise]), vmax, rtol=1e-12)
    np.testing.assert_allclose(p(t[decel]), A - 0.5 * vmax / ta * (T - t[decel]) ** 2, atol=1e-14)


def test_s_curve_has_piecewise_constant_jerk_and_a_bounded_continuous_acceleration():
    f, r = 0.4, 0.25
    p = Profile.named("s_curve", duration=T, amplitude=A, units="degrees", accel_fraction=f,
                      jerk_fraction=r)
    ta, vmax = f * T, A / (T - f * T)
    tj = r * ta
    amax = vmax / (ta * (1 - r))  # the acceleration's plateau: V rises by vmax over T_a(1 - r)
    acc = np.gradient(p.derivative(t), t)
    assert np.max(np.abs(acc)) == pytest.approx(amax, rel=1e-3)
    plateau = (t > tj + 1e-4) & (t < ta - tj - 1e-4)
    np.testing.assert_allclose(acc[plateau], amax, rtol=1e-6)
    ramp = (t > 1e-4) & (t < tj - 1e-4)
    np.testing.assert_allclose(acc[ramp], amax / tj * t[ramp], rtol=1e-3, atol=1e-6 * amax)
    assert np.max(np.abs(np.diff(acc))) < 1e-2 * amax  # continuous: no acceleration step


@pytest.mark.parametrize(("fractions", "match"), [
    ({"accel_fraction": 0.6}, r"accel_fraction=0.6 must be in \(0, 0.5\]"),
    ({"accel_fraction": 0.0}, r"accel_fraction=0.0 must be in"),
    ({"jerk_fraction": -1}, r"jerk_fraction=-1.0 must be in"),
])
def test_fractions_out_of_range_are_refused(fractions, match):
    with pytest.raises(ValueError, match=match):
        Profile.named("s_curve", duration=T, **fractions)


def test_a_fraction_for_a_shape_without_one_is_refused():
    with pytest.raises(ValueError, match=r"jerk_fraction=0.2 does not apply to 'trapezoid'"):
        Profile.named("trapezoid", duration=T, jerk_fraction=0.2)
    with pytest.raises(ValueError, match=r"accel_fraction=0.2 does not apply to 'smoothstep'"):
        Profile.named("smoothstep", duration=T, accel_fraction=0.2)


# ---------------------------------------------------------------- the expression form
def test_expression_matches_the_formula_and_its_derivative():
    p = Profile.from_expression("8*t - 2*sin(2*pi*t)", duration=0.5)
    np.testing.assert_allclose(p(t), 8 * t - 2 * np.sin(2 * np.pi * t), atol=1e-12)
    inner = t[(t > 0.001) & (t < 0.359)]
    np.testing.assert_allclose(p.derivative(inner), 8 - 4 * np.pi * np.cos(2 * np.pi * inner),
                               rtol=1e-6, atol=1e-6)
    levels = Profile.from_expression("t / 0.5", duration=0.5, units="levels", degrees_per_level=A)
    assert float(levels(0.5)) == pytest.approx(A)


@pytest.mark.parametrize(("text", "token"), [
    ("__import__('os').system('true')", "__import__('os').system"),
    ("open('x')", "open"), ("t.real", "t.real"), ("x + 1", "x"), ("t[0]", "t[0]"),
    ("[t for t in ()]", "[t for t in ()]"), ("lambda: 0", "lambda: 0"), ("'text'", "'text'"),
    ("True", "True"), ("t if t else 0", "t if t else 0"), ("1j * t", "1j"), ("t < 1", "t < 1"),
    ("sin(*t)", "*t"), ("eval('1')", "eval"),
])
def test_anything_off_the_whitelist_is_refused_naming_the_token(text, token):
    with pytest.raises(ValueError) as error:
        compile_expression(text, where="task.profile.expression")
    message = str(error.value)
    assert message.startswith(f"task.profile.expression: {token!r} is not allowed")
    assert "\n" not in message


@pytest.mark.parametrize(("text", "match"), [
    ("sin(t, t)", r"sin\(\) takes 1 argument\(s\), got 2"),  # a ufunc's 2nd argument is `out`
    ("sin(x=t)", r"keyword argument 'x' is not allowed"),
    ("8*t +", r"invalid formula"),
    ("t" + "+t" * 150, r"the formula has 603 syntax nodes, over the limit of 200"),
    ("1" * (MAX_CHARACTERS + 1), rf"the formula has 501 characters, over the limit of {MAX_CHARACTERS}"),
    (12, r"must be a formula in t as a string"),
])
def test_malformed_or_oversized_formulas_are_refused(text, match):
    with pytest.raises(ValueError, match=r"^task.profile.expression: " + match):
        compile_expression(text, where="task.profile.expression")
    assert MAX_NODES == 200


def test_a_formula_must_be_finite_over_the_duration():
    with pytest.raises(ValueError, match=r"^e: 'log\(t\)' is not finite at t = 0 s"):
        Profile.from_expression("log(t)", duration=0.3, where="e")
    with pytest.raises(ValueError, match=r"not finite"):
        Profile.from_expression("9**9**9 * t", duration=0.3)


def test_compiling_never_evaluates_python(monkeypatch):
    import builtins

    def no_eval(*args, **kwargs):
        raise AssertionError("eval/exec called")

    for name in ("eval", "exec"):  # (ast.parse itself compiles, to a tree only)
        monkeypatch.setattr(builtins, name, no_eval)
    assert float(compile_expression("2*t**2")(np.array(0.5))) == 0.5


# ---------------------------------------------------------------- API and scenarios
@pytest.mark.parametrize("shape", ["smoothstep", "minimum_jerk", "trapezoid", "s_curve"])
def test_new_shapes_design_a_pursuit_by_name(shape):
    plant = qc.Plant.thesis()
    command = qc.pursuit(plant, shape, duration_s=T, start_level=0, target_level=1, pulses=12)
    assert command.final_level == 1
    y = qc.simulate(plant, command, np.linspace(0.0, T, 50))
    assert np.all(np.isfinite(y))


def test_a_profile_object_with_a_fraction_and_a_formula_design_pursuits():
    plant = qc.Plant.thesis()
    trap = Profile.named("trapezoid", duration=T, accel_fraction=0.2, degrees_per_level=A)
    formula = Profile.from_expression(f"{A} * (t / {T})**2", duration=T)
    for profile in (trap, formula):
        assert qc.pursuit(plant, profile, start_level=0, target_level=1, pulses=12).final_level == 1


def _scenario(profile: str) -> str:
    return ("version: 1\nplant: {preset: thesis}\n"
            f"task: {{kind: pursuit, duration_s: 0.36, profile: {profile}, pulses: 12}}\n"
            "methods: [pursuit]\n")


@pytest.mark.parametrize("profile", [
    "{shape: smoothstep}", "{shape: minimum_jerk, amplitude: 0.8}",
    "{shape: trapezoid, accel_fraction: 0.25}",
    "{shape: s_curve, accel_fraction: 0.3, jerk_fraction: 0.5}",
    "{shape: expression, expression: '0.6407 * (t / 0.36)**2'}",
    "{shape: expression, expression: '(t / 0.36)**3', units: levels}",
])
def test_new_shapes_from_yaml_scenarios(profile):
    from qcontrol.scenario import parse_scenario

    result = qc.run_scenario(parse_scenario(_scenario(profile)))
    assert result.success, [r.message for r in result.results]


@pytest.mark.parametrize(("profile", "match"), [
    ("{shape: expression, expression: 'os.system(1)'}",
     r"task.profile.expression: 'os.system' is not allowed"),
    ("{shape: expression}", r"task.profile: the key 'expression' goes with shape: expression"),
    ("{shape: ramp, expression: 't'}", r"the key 'expression' goes with shape: expression"),
    ("{shape: trapezoid, accel_fraction: 0.7}", r"task.profile: accel_fraction=0.7 must be in"),
    ("{shape: ramp, jerk_fraction: 0.1}", r"task.profile: jerk_fraction=0.1 does not apply"),
])
def test_bad_profiles_in_yaml_name_the_key(profile, match, tmp_path):
    from qcontrol.scenario import parse_scenario

    with pytest.raises(ValueError, match=match):
        parse_scenario(_scenario(profile))


@pytest.mark.parametrize("literal", ["1" + "0" * 400, "1e999", "2" + "0" * 309 + ".5"])
def test_a_number_beyond_the_float_range_is_refused_naming_it(literal):
    # an integer literal too large for a float raised OverflowError (a traceback from the CLI);
    # a float literal beyond the range became inf silently
    with pytest.raises(ValueError, match=r"^task.profile.expression: the number '[0-9.e]{1,17}"
                                         r"(\.\.\.)?' is beyond the float range"):
        compile_expression(f"{literal} * t", where="task.profile.expression")
