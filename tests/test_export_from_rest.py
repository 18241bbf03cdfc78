"""``from_rest``: the designed move from level 0 prepended to a timeline that starts elsewhere
(a driver holds every unit OFF when a session starts), and ``--from-rest`` of ``qcontrol export``."""

from __future__ import annotations

import math

import numpy as np
import pytest
from test_export_timelines import pursuit_timeline

import qcontrol as qc
from qcontrol.cli import main
from qcontrol.export import build_table, from_rest, read_table
from qcontrol.synth.rest import describe_from_rest

TICK = 1e-5


def _split(joined: qc.Timeline, offset: float) -> tuple[qc.Timeline, qc.Timeline]:
    """The prefix (switches before ``offset``) and the rest, shifted back to its own time base."""
    before = joined.times < offset - 1e-12
    prefix = qc.Timeline(times=joined.times[before], deltas=joined.deltas[before], min_level=joined.min_level,
                         max_level=joined.max_level)
    rest = qc.Timeline(times=joined.times[~before] - offset, deltas=joined.deltas[~before],
                       initial_level=prefix.final_level, min_level=joined.min_level, max_level=joined.max_level)
    return prefix, rest


@pytest.mark.parametrize(("start", "target", "pair"),
                         [(4, 8, False), (13, 2, False), (-3, 5, True), (1, 0, False)])
def test_the_move_from_rest_ends_at_rest_and_the_timeline_follows_unchanged(start, target, pair):
    plant = qc.Plant.thesis(pair=pair)
    original = qc.Timeline(times=[0.0, 0.0123], deltas=[target - start, start - target], initial_level=start,
                           min_level=plant.min_level, plant=plant, exposures=[(0.001, 0.02)],
                           meta={"method": "hand-made"})
    joined = from_rest(original)
    note = joined.meta["from_rest"]
    offset = note["offset_s"]
    assert joined.initial_level == 0 and joined.final_level == original.final_level
    assert joined.plant == plant and joined.meta["method"] == "hand-made"
    prefix, rest = _split(joined, offset)
    # the prefix is a move 0 -> start whose residual vibration is zero on the design model (eqs 62-63),
    # computed here independently of the design's own claim
    assert prefix.final_level == start and list(note["move"]) == [0, start]
    assert qc.residual(plant.for_move(0, start), prefix).amplitude < 1e-9
    assert note["residual_levels"] < 1e-9 and note["switches"] == prefix.n_switches
    # the timeline itself follows unchanged, on a whole tick, at least the minimum interval later
    assert np.allclose(rest.times, original.times, atol=1e-12)
    assert rest.deltas.tolist() == original.deltas.tolist()
    assert offset >= note["last_switch_s"] + 0.9e-3 - 1e-12
    assert abs(offset / TICK - round(offset / TICK)) < 1e-9 and offset - note["last_switch_s"] < 0.9e-3 + TICK
    (exposure,) = joined.exposures
    assert (exposure.start - offset, exposure.end - offset) == pytest.approx((0.001, 0.02))
    # and it exports: the table starts from all units OFF, every unit interval met
    table = build_table(joined)
    assert table.initial_units == () and table.to_timeline().final_level == original.final_level


def test_a_timeline_from_level_0_is_returned_as_it_is():
    tl = pursuit_timeline()
    assert from_rest(tl) is tl and describe_from_rest(tl.meta) == ""


def test_gap_tick_and_design_options_are_honoured():
    step = qc.Timeline.step(4, 8, plant=qc.Plant.thesis())
    at_once = from_rest(step, min_interval_s=0, tick_s="1ms")
    note = at_once.meta["from_rest"]
    assert note["offset_s"] == math.ceil(note["last_switch_s"] / 1e-3) * 1e-3
    fast = from_rest(step, objective="min_time", levels="actuator")
    assert fast.meta["from_rest"]["last_switch_s"] < from_rest(step).meta["from_rest"]["last_switch_s"]
    assert "min_time" in fast.meta["from_rest"]["method"]


def test_from_rest_errors_name_what_is_missing():
    with pytest.raises(ValueError, match=r"from_rest needs a plant to design the move 0 -> 4: give plant= "):
        from_rest(qc.Timeline.step(4, 8))
    with pytest.raises(ValueError, match=r"the initial level -3 is outside the plant's bounds \[0, 16\]"):
        from_rest(qc.Timeline.step(-3, 0, min_level=-16), qc.Plant.thesis())
    with pytest.raises(ValueError, match=r"min_interval_s='soon' must be a duration"):
        from_rest(qc.Timeline.step(4, 8, plant=qc.Plant.thesis()), min_interval_s="soon")


def test_cli_export_from_rest(tmp_path, capsys):
    source = tmp_path / "step.json"
    source.write_text(qc.Timeline.step(4, 8, plant=qc.Plant.thesis()).to_json())
    out = tmp_path / "step.csv"
    assert main(["export", str(source), "--from-rest", "-o", str(out)]) == 0
    text = capsys.readouterr().out
    assert ("from rest: prepended qc.saccade (msdsvs, min_switches) 0 -> 4 (4 switches, last at 43.364 ms); "
            "the timeline runs from t=44.27 ms") in text
    table = read_table(out)
    assert table.initial_level == 0 and table.initial_units == () and table.final_level == 8
    assert table.timeline_meta["from_rest"]["offset_s"] == 0.04427
    assert int(table.tick[-1]) == 4427  # the step itself, on its tick
    # without it the table keeps the timeline's start (firmware may have other means)
    assert main(["export", str(source), "-o", str(out)]) == 0
    assert read_table(out).initial_level == 4 and "from rest" not in capsys.readouterr().out
