"""Malformed input never crashes the readers: every leaf of shipped scenarios and of a
timeline document is replaced by values of the wrong type or range, and the readers must
either accept the result or raise ``ValueError`` (which the CLI turns into one line)."""

from __future__ import annotations

import copy
import json

import pytest
import yaml

import qcontrol as qc
from qcontrol.scenario import parse_scenario, shipped_scenarios

WRONG = [[1], {"a": 1}, -1, 0, "x", None, 1e300, True, 2.5, []]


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


def _accepts_or_refuses(read, document):
    try:
        read(document)
    except ValueError:
        pass  # a clear refusal; anything else (TypeError, ZeroDivisionError, ...) fails


@pytest.mark.parametrize("name", ["step_fig9", "table14_tests5_10", "saccade_tick",
                                  "tracking_8deg_s", "scan_fig53"])
def test_scenario_parser_refuses_wrong_values_cleanly(name):
    data = yaml.safe_load(shipped_scenarios()[name].read_text(encoding="utf-8"))
    for path in _leaf_paths(data):
        for value in WRONG:
            text = yaml.safe_dump(_replaced(data, path, value))
            _accepts_or_refuses(lambda t: parse_scenario(t, source=name), text)


def test_timeline_reader_refuses_wrong_values_cleanly():
    timeline = qc.Timeline([0.0, 0.01], [2, 1], exposures=[(0.02, 0.03)],
                           plant=qc.Plant.thesis(order=3), meta={"method": "demo"})
    data = json.loads(timeline.to_json())
    for path in _leaf_paths(data):
        for value in WRONG + [10**30, -(10**30), float("nan")]:
            _accepts_or_refuses(qc.Timeline.from_dict, _replaced(data, path, value))
