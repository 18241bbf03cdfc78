"""Malformed input is refused, by name: every leaf of shipped scenarios and of a timeline
document is replaced by values of the wrong type or range, and the reader must refuse each
with a ``ValueError`` (which the CLI turns into one line) whose message names the key —
unless the value is listed below as one that is right at that key. A reader that accepted
everything, or refused with a message that does not say where, fails here."""

from __future__ import annotations

import copy
import json
import re

import pytest
import yaml

import qcontrol as qc
from qcontrol.scenario import parse_scenario, shipped_scenarios

WRONG = [[1], {"a": 1}, -1, 0, "x", None, 1e300, True, 2.5, []]
HUGE = [10**30, -(10**30), float("nan")]  # also tried on the timeline document

# ---------------------------------------------------------------------- what is right
# The values of WRONG that are valid at a key, per document; every other one is refused.
# Paths as in the messages: keys joined by ".", list items as "[i]", "[*]" for any item.
NUMBER = (2.5, 1e300)  # a positive finite number where any is allowed
INTEGRAL = (1e300, 10**30)  # large numbers where any real is allowed (1e300 is a float)
INTEGER = (10**30,)  # a level or count is an int: 1e300 is a float, refused (qcontrol.validate)
COMMON = {
    "name": ("x",), "description": ("x",), "methods[*].label": ("x",),
    "metrics": (None,),  # `metrics:` left empty: the defaults
    "task.start_level": (0,),  # the value it has
}
ACCEPTED = {
    "step_fig9": {
        "task.target_level": ([1],),  # a list of targets
        "task.frames": (None,),  # no frames
        "task.frames.rate_hz": (2.5,),  # 0.01-s exposures fit in a 0.4-s frame period
    },
    "table14_tests5_10": {
        # the ramp fits any duration up to the 60-s pursuit bound (1e300 is refused, naming
        # the key); the pulse-based designs then refuse a control frequency below 2 fn
        "task.duration_s": (2.5,), "task.cases[*].duration_s": (2.5,),
        "task.pulses": (None,), "task.cases[*].pulses": (None,),  # optional
        "task.cases": (None,),  # no cases: the task block alone
        "task.cases[*].label": ("x",),
        "task.cases[*].exposure": (None,), "task.cases[*].exposure.start": (0,),
        "methods[1].tail": (True,),  # the other boolean
        "metrics.include": (None,),  # all columns
    },
    "saccade_tick": {
        "task.target_level": ([1],),
        "methods[1].tick_s": (None, *NUMBER),  # no tick, or any tick
    },
    "tracking_8deg_s": {
        "task.profile.velocity": (None, 0, 2.5),  # deg/s inside the increment; None: one level
        "task.exposure": (None,), "task.exposure.start": (0,), "task.pulses": (None,),
        "metrics.include": (None,),
    },
    "scan_fig53": {
        "task.levels[0]": (0,),
        # any dwell up to the 60-s scan bound (1e300 is refused, naming the key)
        "task.exposure_s": (2.5,), "task.move_time_s": (2.5,),
        "metrics.still_threshold_deg": NUMBER,
    },
}
# A refusal by a rule between two keys may name the other key.
ALSO_NAMED = {("tracking_8deg_s", "task.duration_s"): "task.profile"}  # velocity x duration

TIMELINE_ACCEPTED = {
    "initial_level": (0,),
    "min_level": (-1, 0, -(10**30)), "max_level": INTEGER,
    "events": ([],), "exposures": ([],), "plant": (None,),
    # switch instants within +-1e6 s (Timeline's bound), still increasing
    "events[0].t": (-1, 0), "events[1].t": (2.5,),
    "events[1].delta": (-1,),  # 2 then 1: level 1
    "exposures[0].start": (-1, 0, -(10**30)), "exposures[0].end": (2.5, *INTEGRAL),
    # plant parameters within Plant's physical ranges (1e-3..1e6 Hz, 1e-9..1e3 deg/level, ...)
    "plant.natural_frequency_hz": (2.5,), "plant.degrees_per_level": (None, 2.5),
    "plant.time_constant_s": (2.5,), "plant.min_level": (-1, 0),
    "plant.units_per_actuator": INTEGER, "plant.name": ("x",),
    "meta": ({"a": 1}, None),  # any JSON object, or none
    "meta.method": (*WRONG, *HUGE[:2]),  # any JSON value
}
TIMELINE_NAMES = {"t": ("t", "times"), "delta": ("delta", "deltas")}  # JSON key, argument


# ---------------------------------------------------------------------- helpers
def _leaf_paths(node, path=()):
    if path:
        yield path
    if isinstance(node, dict):
        for key, value in node.items():
            yield from _leaf_paths(value, (*path, key))
    elif isinstance(node, list):
        for i, value in enumerate(node[:2]):  # the first two entries of long sample lists
            yield from _leaf_paths(value, (*path, i))


def _replaced(data, path, value):
    out = copy.deepcopy(data)
    node = out
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    return out


def _dotted(path, *, wildcard=False):
    text = ""
    for key in path:
        if isinstance(key, int):
            text += "[*]" if wildcard else f"[{key}]"
        else:
            text += f".{key}" if text else str(key)
    return text


def _same(a, b):
    """Equal and of the same type (True is not 1, [] is not None)."""
    return type(a) is type(b) and a == b


def _accepted(table, path):
    values = table.get(_dotted(path), ()) + table.get(_dotted(path, wildcard=True), ())
    return values


def _names_path(dotted, message):
    """The message names the key path: each key in order as a word, each list index that
    is not the leaf right after its key (``task.cases[1].exposure: ... end=``)."""
    position = 0
    for key, index, more in re.findall(r"([^.\[\]]+)(\[\d+\])?(?=(\.|\[|$))", dotted):
        pattern = r"\b" + re.escape(key) + r"\b" + (re.escape(index) if index and more else "")
        match = re.compile(pattern).search(message, position)
        if match is None:
            return False
        position = match.end()
    return True


def _refusal(read, document):
    """The ValueError message of ``read(document)``, or None when accepted."""
    try:
        read(document)
    except ValueError as error:
        return str(error)
    return None  # anything else (TypeError, ZeroDivisionError, ...) fails the test


# ---------------------------------------------------------------------- the tests
@pytest.mark.parametrize("name", [  # the pursuit with cases: 3.2 s, so in `pytest -m slow`
    pytest.param(name, marks=pytest.mark.slow) if name == "table14_tests5_10" else name
    for name in ACCEPTED])
def test_scenario_parser_refuses_each_wrong_value_by_name(name):
    data = yaml.safe_load(shipped_scenarios()[name].read_text(encoding="utf-8"))
    table = {**COMMON, **ACCEPTED[name]}
    problems = []
    for path in _leaf_paths(data):
        dotted = _dotted(path)
        allowed = _accepted(table, path)
        for value in WRONG:
            message = _refusal(lambda t: parse_scenario(t, source=name),
                               yaml.safe_dump(_replaced(data, path, value)))
            right = any(_same(value, ok) for ok in allowed)
            if message is None:
                if not right:
                    problems.append(f"{dotted}: {value!r} was accepted")
            elif right:
                problems.append(f"{dotted}: {value!r} is valid but was refused: {message}")
            elif not message.startswith(f"{name}: ") or not (
                    _names_path(dotted, message)
                    or _names_path(ALSO_NAMED.get((name, dotted), dotted), message)):
                problems.append(f"{dotted}: {value!r} refused without naming the file and key: "
                                f"{message}")
    assert not problems, "\n".join(problems)


def test_timeline_reader_refuses_each_wrong_value_by_name():
    timeline = qc.Timeline([0.0, 0.01], [2, 1], exposures=[(0.02, 0.03)],
                           plant=qc.Plant.thesis(order=3), meta={"method": "demo"})
    data = json.loads(timeline.to_json())
    problems = []
    for path in _leaf_paths(data):
        dotted = _dotted(path)
        allowed = _accepted(TIMELINE_ACCEPTED, path)
        key = path[-1] if isinstance(path[-1], str) else path[-2]
        for value in WRONG + HUGE:
            message = _refusal(qc.Timeline.from_dict, _replaced(data, path, value))
            right = any(_same(value, ok) for ok in allowed)
            if message is None:
                if not right:
                    problems.append(f"{dotted}: {value!r} was accepted")
            elif right:
                problems.append(f"{dotted}: {value!r} is valid but was refused: {message}")
            elif not any(re.search(rf"\b{re.escape(word)}\b", message)
                         for word in TIMELINE_NAMES.get(key, (key,))):
                problems.append(f"{dotted}: {value!r} refused without naming {key!r}: {message}")
    assert not problems, "\n".join(problems)


def test_the_name_check_is_strict():
    """The helper the tests rely on: a message naming a sibling or a parent only fails."""
    assert _names_path("task.cases[1].exposure.end", "s: task.cases[1].exposure: end=-1 ...")
    assert not _names_path("task.cases[1].exposure.end", "s: task.cases[0].exposure: end=-1")
    assert not _names_path("task.frames.rate_hz", "s: task.frames.exposure_s: too long")
    assert not _names_path("plant.max_level", "s: plant: must be a mapping")
    assert _names_path("methods[1].tick_s", "s: methods[1]: tick_s=-1 must be positive")
