"""The pursuit figure: desired vs achieved, levels, and one raster row per toggled unit."""

from __future__ import annotations

import numpy as np
import pytest

import qcontrol as qc
from qcontrol.plots.pursuit import pursuit_figure
from qcontrol.profiles import Profile

P2 = qc.Plant.thesis()


def test_panels_lines_and_raster_rows():
    profile = Profile.named("ramp", duration=0.229)
    ours = qc.pursuit(P2, profile, pulses=12)
    pwm = qc.pwm_open_loop(P2, profile, pulses=12)
    fig = pursuit_figure([("proposed", P2, ours), ("pwm", P2, pwm)], reference=profile,
                         title="slow ramp")
    ax_angle, ax_level, ax_units = fig.axes
    assert [line.get_label() for line in ax_angle.get_lines()] == ["desired", "proposed", "pwm"]
    achieved = ax_angle.get_lines()[1]
    t_ms, angle = achieved.get_data()
    np.testing.assert_allclose(angle, qc.simulate(P2, ours, np.asarray(t_ms) / 1e3), atol=1e-12)
    labels = [tick.get_text() for tick in ax_units.get_yticklabels()]
    assert labels == [f"proposed: +1 ({ours.n_switches})", f"pwm: +1 ({pwm.n_switches})"]
    ticks = sum(len(c.get_segments()) for c in ax_units.collections)
    assert ticks == ours.n_switches + pwm.n_switches  # one mark per unit toggle
    shaded = [p for p in ax_angle.patches]
    assert len(shaded) == 1  # the exposure window of the timeline


def test_empty_entries_are_refused():
    with pytest.raises(ValueError, match="entries must hold at least one"):
        pursuit_figure([])


@pytest.mark.parametrize("horizon", [0.0, -1.0, float("nan"), float("inf")])
def test_a_horizon_that_is_not_positive_is_refused(horizon):
    # review 5b: 0 or -1 only warned and drew a degenerate figure
    tl = qc.Timeline.from_steps([0.0, 0.01], [1, -1])
    with pytest.raises(ValueError, match=r"horizon=.* must be a finite number of seconds > 0"):
        pursuit_figure([("x", P2, tl)], horizon=horizon)
    assert pursuit_figure([("x", P2, tl)], horizon=0.1).axes[2].get_xlim()[1] == pytest.approx(100.0)
