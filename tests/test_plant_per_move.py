"""The one plant-per-move rule (§3.2.2, issue 8 finding 1): a large move sees the same
linear plant through every consumer — simulation, residual, metrics, sensitivity, export,
hardware emulation, eye_vision — and through the command line.

Before :meth:`Plant.for_command` the rule lived in about twelve call sites; the library's
``eye_vision.exposure_path`` applied none, so the blur extent of ``Timeline.step(0, 16)``
was 150.0 px there and 156.4 px through ``eye-vision motion``.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

import eye_vision as ev
import qcontrol as qc
from eye_vision.cli import main as vision_main
from qcontrol.cli import main as qcontrol_main
from qcontrol.export import quantization_report
from qcontrol.hardware.emulator import simulate_executed
from qcontrol.synth.saccade.sensitivity import sensitivity

PLANT = qc.Plant.thesis()                   # 14.4 Hz, 16.1 Hz for moves of >= 13 levels
LARGE = qc.Timeline.step(0, 16)             # no plant carried: the rule must come from PLANT
MOVED = PLANT.for_move(0, 16)               # the linear plant the thesis's rule picks
CAMERA = ev.Camera.from_field_of_view(640, 480, horizontal_fov_deg=60.0)


def test_the_rule_picks_the_large_stroke_frequency_and_is_idempotent():
    assert MOVED.natural_frequency_hz == 16.1 and MOVED.is_linear
    assert PLANT.for_command(LARGE) == MOVED
    assert MOVED.for_command(LARGE) is MOVED
    assert PLANT.for_command(qc.Timeline.step(0, 12)).natural_frequency_hz == 14.4
    down = qc.Timeline.step(16, 0)
    assert PLANT.for_command(down).natural_frequency_hz == 16.1


def test_simulation_and_residual_apply_the_rule():
    t = np.linspace(0.0, 0.3, 301)
    assert qc.Response(PLANT, LARGE).plant == MOVED
    np.testing.assert_array_equal(qc.simulate(PLANT, LARGE, t), qc.simulate(MOVED, LARGE, t))
    np.testing.assert_array_equal(qc.velocity(PLANT, LARGE, t), qc.velocity(MOVED, LARGE, t))
    assert qc.residual(PLANT, LARGE) == qc.residual(MOVED, LARGE)
    assert qc.residual(PLANT, LARGE).plant == MOVED
    # a 14.4 Hz evaluation would differ: the rule is not a no-op for this move
    lti = PLANT.replace(large_stroke_frequency_hz=None)
    assert not np.allclose(qc.simulate(lti, LARGE, t), qc.simulate(PLANT, LARGE, t))


@pytest.mark.parametrize("metric", ["settling_time", "overshoot", "peak_time", "rise_time",
                                    "peak_velocity", "residual_vibration"])
def test_metrics_apply_the_rule(metric):
    function = getattr(qc.metrics, metric)
    assert function(PLANT, LARGE) == function(MOVED, LARGE)
    assert qc.metrics.quiet_time(PLANT, LARGE, 0.01) == qc.metrics.quiet_time(MOVED, LARGE, 0.01)


def test_sensitivity_export_and_emulation_apply_the_rule():
    base, moved = sensitivity(PLANT, LARGE, errors=[-0.1, 0.0, 0.1]), sensitivity(MOVED, LARGE,
                                                                                  errors=[-0.1, 0.0, 0.1])
    np.testing.assert_array_equal(base.relative, moved.relative)
    report = quantization_report(LARGE, 1e-3, plant=PLANT)
    assert report.plant == MOVED
    rows = [(0, 0, unit, 1, unit) for unit in range(1, 17)]
    emulated = simulate_executed(PLANT, rows, tick_s=1e-5, initial_level=0)
    assert emulated["settling_time_s"] == pytest.approx(qc.metrics.settling_time(MOVED, LARGE), abs=1e-9)


def test_eye_vision_applies_the_rule():
    window = (0.0, 0.01)
    library = ev.exposure_path(PLANT, LARGE, window, CAMERA).extent_px
    assert library == ev.exposure_path(MOVED, LARGE, window, CAMERA).extent_px


def test_the_command_line_uses_the_same_plant(tmp_path, capsys):
    path = tmp_path / "large.json"
    path.write_text(LARGE.to_json(), encoding="utf-8")
    assert qcontrol_main(["simulate", str(path)]) == 0
    out = capsys.readouterr().out
    assert "16.1 Hz" in out and "16-level move" in out
    settling = qc.metrics.settling_time(MOVED, LARGE)
    assert f"{settling * 1e3:.3f} ms" in out or f"{settling * 1e3:.2f} ms" in out
    assert vision_main(["motion", str(path), "--exposure", "0", "0.01", "--hfov", "60"]) == 0
    out = capsys.readouterr().out
    cols = ev.exposure_path(PLANT, LARGE, (0.0, 0.01), CAMERA).extent_px[1]
    assert f"{cols:.2f} cols" in out
    json.loads(LARGE.to_json())  # the file the CLI read carries no plant: the rule came from the default
