"""Output file names never collide (issue 9, item 7)."""

from __future__ import annotations

import pytest

from qcontrol.scenario import ScenarioError, parse_scenario

BASE = """
version: 1
plant: {preset: thesis}
task: %s
methods: %s
"""


@pytest.mark.parametrize(("first", "second"), [("A B", "a_b"), ("x/y", "X Y"), ("!!", "??"),
                                               ("0->4", "0-4")])
def test_method_labels_that_normalise_to_one_file_name_are_refused(first, second):
    methods = f"[{{name: step, label: {first!r}}}, {{name: msdsvs, label: {second!r}}}]"
    with pytest.raises(ScenarioError, match=r"methods: method labels .* give the same file name"):
        parse_scenario(BASE % ("{kind: saccade, target_level: 4}", methods))


def test_case_labels_that_normalise_to_one_file_name_are_refused():
    task = ("{kind: saccade, cases: [{label: 'Up 4', target_level: 4}, "
            "{label: 'up_4', target_level: 3}]}")
    with pytest.raises(ScenarioError, match=r"task.cases: case labels 'Up 4' and 'up_4' give the "
                                            r"same file name 'up_4'"):
        parse_scenario(BASE % (task, "[step]"))


def test_distinct_names_still_load():
    s = parse_scenario(BASE % ("{kind: saccade, target_level: 4}",
                               "[{name: step, label: A B}, {name: msdsvs, label: A-B}]"))
    assert [m.label for m in s.methods] == ["A B", "A-B"]
