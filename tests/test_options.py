"""Options declared once, numbers checked by one set of rules (issue 8, finding 2).

Before: pursuit's ``tolerance`` was declared in the signature, in the registry ``Option``
and in an ``options.get(..., 0.001)``; saccade options in four places; integers were
checked about ten ways, so ``qc.saccade(p, np.int64(0), 4)`` worked while
``SaccadeTask(np.int64(0), 4)`` and ``ev.Camera(np.int64(640), ...)`` raised.
"""

from __future__ import annotations

import ast
import dataclasses
import inspect
import warnings
from pathlib import Path

import numpy as np
import pytest

import eye_vision as ev
import qcontrol as qc
from qcontrol.synth import METHODS
from qcontrol.synth.base import PursuitTask, SaccadeTask, ScanTask
from qcontrol.synth.options import Options
from qcontrol.synth.pursuit.options import PursuitOptions
from qcontrol.synth.pwm.options import LqrOptions, OpenLoopOptions
from qcontrol.synth.saccade.options import SaccadeOptions

ROOT = Path(__file__).resolve().parents[1]
USER_FUNCTIONS = [
    (qc.saccade, SaccadeOptions), (qc.design_saccade, SaccadeOptions),
    (qc.pursuit, PursuitOptions), (qc.design_pursuit, PursuitOptions),
    (qc.pwm_open_loop, OpenLoopOptions), (qc.pwm_lqr, LqrOptions),
]


@pytest.mark.parametrize(("function", "options_type"), USER_FUNCTIONS,
                         ids=[f.__name__ for f, _ in USER_FUNCTIONS])
def test_user_functions_show_every_option_in_their_real_signature(function, options_type):
    parameters = inspect.signature(function).parameters
    for spec in options_type.declared():
        parameter = parameters[spec.name]
        assert parameter.kind is inspect.Parameter.KEYWORD_ONLY
        assert parameter.default == spec.default
    assert "options" not in parameters and "kwargs" not in parameters


@pytest.mark.parametrize(("function", "options_type"), USER_FUNCTIONS,
                         ids=[f.__name__ for f, _ in USER_FUNCTIONS])
def test_user_function_docstrings_document_every_option(function, options_type):
    doc = inspect.getdoc(function) or ""
    if "Same parameters as" in doc or "Same options as" in doc:
        return  # design_pursuit / design_saccade's twin documents them
    missing = [spec.name for spec in options_type.declared() if f"{spec.name} :" not in doc
               and f"{spec.name}," not in doc and f", {spec.name}" not in doc]
    assert not missing, f"{function.__name__} does not document {missing}"


def test_the_registry_lists_the_options_classes_declaration():
    for method in METHODS:
        if method.options_type is None:
            assert method.options == ()
            continue
        assert issubclass(method.options_type, Options)
        assert method.options == method.options_type.declared()
        fields = [f.name for f in dataclasses.fields(method.options_type)]
        assert [o.name for o in method.options] == fields


def test_design_code_never_re_reads_options_with_defaults():
    """``options.get("x", default)`` re-declares a default; design code reads attributes."""
    offenders = []
    for path in sorted((ROOT / "qcontrol" / "synth").rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
                    and node.func.attr == "get" and isinstance(node.func.value, ast.Name)
                    and node.func.value.id == "options"):
                offenders.append(f"{path.relative_to(ROOT)}:{node.lineno}")
    assert not offenders, offenders


def test_an_option_value_is_checked_in_one_place_with_one_message():
    expected = "objective: 'fast' is not allowed; choose one of 'min_switches', 'min_time'"
    with pytest.raises(ValueError, match=expected):
        qc.saccade(qc.Plant.thesis(), 0, 4, objective="fast")
    with pytest.raises(ValueError, match=expected):
        qc.synth.get_method("msdsvs")(qc.Plant.thesis(), SaccadeTask(0, 4), objective="fast")
    with pytest.raises(ValueError, match=expected):
        SaccadeOptions(objective="fast")
    with pytest.raises(TypeError, match="unexpected keyword argument 'objectve'"):
        qc.saccade(qc.Plant.thesis(), 0, 4, objectve="min_time")


def test_options_objects_are_frozen_mappings():
    options = PursuitOptions(tolerance=0.01)
    assert dict(options)["tolerance"] == 0.01 and options["tail"] is True
    with pytest.raises(dataclasses.FrozenInstanceError):
        options.tolerance = 1.0  # type: ignore[misc]
    with pytest.raises(ValueError, match="tolerance: -1.0 must be >= 0.0"):
        options.replace(tolerance=-1.0)


NUMPY_INTEGERS = [np.int8(3), np.int32(3), np.int64(3), np.uint16(3)]


@pytest.mark.parametrize("three", NUMPY_INTEGERS, ids=lambda v: type(v).__name__)
def test_numpy_integers_are_integers_everywhere(three):
    plant = qc.Plant.thesis()
    assert qc.saccade(plant, three - three, three).final_level == 3
    assert SaccadeTask(three - three, three).target_level == 3
    assert type(SaccadeTask(three - three, three).target_level) is int
    assert ScanTask((three - three, three), 0.033, 0.06).levels == (0, 3)
    assert qc.Timeline.step(three - three, three).final_level == 3
    assert ev.Camera(np.int64(640), np.int32(480), np.float32(554.3)).width == 640
    assert qc.saccade(plant, 0, 4, max_switches=np.int64(6)).n_switches <= 6
    assert qc.pursuit(plant, "ramp", duration_s=np.float64(0.36), pulses=np.int64(20)).final_level == 1


@pytest.mark.parametrize("bad", [True, 4.5, 4.0, "4", None])
def test_non_integers_are_refused_everywhere_naming_the_argument(bad):
    with pytest.raises(ValueError, match="target_level="):
        qc.Timeline.step(0, bad)
    with pytest.raises(ValueError, match="target_level="):
        SaccadeTask(0, bad)
    with pytest.raises(ValueError, match="target_level="):
        qc.saccade(qc.Plant.thesis(), 0, bad)
    with pytest.raises(ValueError, match="width="):
        ev.Camera(bad, 480, 554.3)


def test_pursuit_task_durations_use_the_shared_seconds_rule():
    profile = qc.profiles.Profile.named("ramp", duration=0.36)
    assert type(PursuitTask(profile, np.float64(0.36)).duration) is float
    for bad in ("0.36", -1.0, float("nan"), True):
        with pytest.raises(ValueError, match="duration="):
            PursuitTask(profile, bad)


def test_duration_is_a_deprecated_alias_of_duration_s():
    plant = qc.Plant.thesis()
    new = qc.pursuit(plant, "ramp", duration_s=0.36, pulses=20)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        old = qc.pursuit(plant, "ramp", duration=0.36, pulses=20)
    assert old == new
    assert [w.category for w in caught] == [DeprecationWarning]
    assert "duration_s" in str(caught[0].message) and caught[0].filename == __file__
    with pytest.raises(TypeError, match="both duration_s and its deprecated alias"):
        qc.pwm_lqr(plant, "ramp", duration_s=0.36, duration=0.36)
