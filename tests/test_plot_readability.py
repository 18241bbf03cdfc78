"""Plots a user can read (issue 9, item 17), checked on the matplotlib Figure objects: a
distinct look per line beyond 10 methods, the legend off the transient, a time axis sized
by the designs rather than by a slow step, a readable pursuit level panel with the desired
curve on top, and titled, named ``simulate --plot`` / ``sensitivity -o`` figures."""

from __future__ import annotations

import json

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

import qcontrol as qc
from qcontrol import metrics
from qcontrol.plots import pursuit_figure, response_figure
from qcontrol.plots.style import line_styles, running_mean_level
from qcontrol.profiles import Profile

P2, P3 = qc.Plant.thesis(), qc.Plant.thesis(order=3)


def _twelve():
    designs = [("step", qc.Timeline.step(0, 4))]
    for objective in ("min_switches", "min_time"):
        designs.append((objective, qc.saccade(P2, 0, 4, objective=objective)))
    for k in range(9):  # two-step staircases, 1..9 ms apart (cheap stand-ins for methods)
        designs.append((f"staircase {k + 1} ms", qc.Timeline(times=[0.0, 0.001 * (k + 1)],
                                                              deltas=[2, 2])))
    return [(label, P2, command) for label, command in designs]


def _angle_lines(ax):
    return [line for line in ax.get_lines() if line.get_label() != "desired"]


def test_twelve_methods_get_twelve_distinct_colours_and_looks():
    fig = response_figure(_twelve())
    lines = _angle_lines(fig.axes[1])
    assert len(lines) == 12
    looks = {(line.get_color() if isinstance(line.get_color(), str) else tuple(line.get_color()),
              line.get_linestyle()) for line in lines}
    colours = {look[0] for look in looks}
    assert len(looks) == 12 and len(colours) == 12


@pytest.mark.parametrize("n", [1, 10, 11, 20, 21, 40])
def test_line_styles_never_repeat_a_colour(n):
    styles = line_styles(n)
    assert len(styles) == n
    assert len({tuple(s["color"]) for s in styles}) == n


def _extent(artist, fig):
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    return artist.get_window_extent(canvas.get_renderer())


def test_the_legend_does_not_cover_the_transient():
    fig = response_figure(_twelve())
    ax_level, ax_angle = fig.axes
    legends = fig.legends + [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None]
    assert len(legends) == 1
    box = _extent(legends[0], fig)
    for ax in (ax_level, ax_angle):
        assert not box.overlaps(ax.get_window_extent()), "the legend sits on a data panel"
    assert [t.get_text() for t in legends[0].get_texts()][1] == "min_switches"


def test_a_slow_step_does_not_set_the_time_axis():
    step = qc.Timeline.step(0, 4)
    designs = [qc.saccade(P3, 0, 4, objective=o) for o in ("min_switches", "min_time")]
    entries = [("step", P3, step)] + [(f"d{k}", P3, d) for k, d in enumerate(designs)]
    fig = response_figure(entries)
    right = fig.axes[1].get_xlim()[1]  # ms
    slowest_design = max(metrics.quiet_time(P3, d, 0.01) for d in designs)
    step_end = metrics.quiet_time(P3, step, 0.01)
    assert step_end * 1e3 > 3 * right  # the step runs on off the axis
    assert right >= 1e3 * slowest_design  # every design is shown until it is still
    label = _angle_lines(fig.axes[1])[0].get_label()
    assert label == f"step (off the axis: rings until {step_end * 1e3:.0f} ms)"
    # with the designs alone (or a horizon given) nothing is cut
    fig = response_figure(entries[1:])
    assert all("off the axis" not in line.get_label() for line in fig.axes[1].get_lines())
    assert response_figure(entries, horizon=1.0).axes[1].get_xlim()[1] == pytest.approx(1000.0)


@pytest.fixture(scope="module")
def pursuit_with_lqr():
    profile = Profile.named("ramp", duration=0.229)
    ours = qc.pursuit(P3, profile, pulses=12)
    lqr = qc.pwm_lqr(P3, profile, duration_s=0.229)
    assert lqr.n_switches > 200  # the busy case of the issue
    start = float(P3.angle_of_level(0))
    fig = pursuit_figure([("proposed", P3, ours), ("PWM-LQR", P3, lqr)],
                         reference=lambda t: start + profile(t))
    return fig, ours, lqr


def test_the_desired_curve_is_drawn_on_top(pursuit_with_lqr):
    fig, _, _ = pursuit_with_lqr
    ax_angle = fig.axes[0]
    (desired,) = [line for line in ax_angle.get_lines() if line.get_label() == "desired"]
    others = [line.get_zorder() for line in ax_angle.get_lines() if line is not desired]
    assert desired.get_visible() and desired.get_zorder() > max(others)
    assert desired.get_linestyle() == "--" and desired.get_linewidth() >= 1.2


def test_a_busy_level_trace_is_thinned_under_its_running_mean(pursuit_with_lqr):
    fig, ours, lqr = pursuit_with_lqr
    ax_level = fig.axes[1]
    lines = ax_level.get_lines()
    assert len(lines) == 3  # proposed staircase; PWM-LQR staircase and its mean
    proposed, busy, mean = lines
    assert busy.get_alpha() is not None and busy.get_alpha() <= 0.5 and busy.get_linewidth() < 1
    assert proposed.get_alpha() in (None, 1.0) and proposed.get_zorder() > busy.get_zorder()
    assert mean.get_color() == busy.get_color() and mean.get_linewidth() > 1
    t_ms, values = mean.get_data()
    t = np.asarray(t_ms) / 1e3
    lane = busy.get_ydata()[0] - lqr.initial_level  # its lane's offset in the panel
    assert lane > 0 and proposed.get_ydata()[0] == ours.initial_level  # first lane at the bottom
    values = np.asarray(values) - lane
    # independent: the level sampled every microsecond, averaged over the 5 ms window
    for k in (len(t) // 4, len(t) // 2, 3 * len(t) // 4):
        dense = np.linspace(t[k] - 0.0025, t[k] + 0.0025, 50001)
        assert values[k] == pytest.approx(float(np.mean(lqr.levels_at(dense))), abs=2e-3)


def test_several_commands_get_a_lane_each_in_the_level_panel(pursuit_with_lqr):
    fig, ours, lqr = pursuit_with_lqr
    proposed, busy, _ = fig.axes[1].get_lines()
    gap = np.min(busy.get_ydata()) - np.max(proposed.get_ydata())
    assert gap > 0  # the lanes do not overlap
    labels = [tick.get_text() for tick in fig.axes[1].get_yticklabels()]
    assert labels == ["0", "1", "0", "1"]  # true levels, per lane
    single = pursuit_figure([("proposed", P3, ours)])
    np.testing.assert_array_equal(single.axes[1].get_lines()[0].get_ydata(),
                                  ours.levels_at(single.axes[1].get_lines()[0].get_xdata() / 1e3))


def test_running_mean_of_a_step_and_of_a_square_wave():
    step = qc.Timeline.step(0, 4)
    t = np.array([-0.01, -0.001, 0.0, 0.001, 0.01])
    np.testing.assert_allclose(running_mean_level(step, t, 0.004), [0, 1, 2, 3, 4], atol=1e-12)
    square = qc.Timeline(times=np.arange(0, 0.02, 0.001), deltas=[2, -2] * 10)
    np.testing.assert_allclose(running_mean_level(square, np.array([0.005, 0.0105]), 0.002),
                               [1.0, 1.0], atol=1e-12)


def _captured_figures(monkeypatch) -> list[Figure]:
    figures: list[Figure] = []
    real = Figure.savefig

    def capture(self, *args, **kwargs):
        figures.append(self)
        return real(self, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", capture)
    return figures


def test_simulate_plot_has_a_title_and_names_the_timeline(tmp_path, monkeypatch):
    from qcontrol.cli import main

    path = tmp_path / "move_0_4.timeline.json"
    path.write_text(qc.saccade(P2, 0, 4).to_json(), encoding="utf-8")
    figures = _captured_figures(monkeypatch)
    assert main(["simulate", str(path), "--plot", str(tmp_path / "x.png")]) == 0
    (fig,) = figures
    assert fig._suptitle is not None and "move_0_4.timeline.json" in fig._suptitle.get_text()
    texts = [t.get_text() for legend in fig.legends for t in legend.get_texts()]
    assert texts == ["move_0_4"]  # the file, not the word "timeline"


@pytest.mark.slow
def test_sensitivity_plots_have_a_title_and_name_the_timeline(tmp_path, monkeypatch):
    from qcontrol.cli import main

    path = tmp_path / "zv_move.json"
    data = json.loads(qc.saccade(P2, 0, 4).to_json())
    path.write_text(json.dumps(data), encoding="utf-8")
    figures = _captured_figures(monkeypatch)
    assert main(["sensitivity", str(path), "-o", str(tmp_path / "s.png"),
                 "--vectors", str(tmp_path / "v.png")]) == 0
    curves, vectors = figures
    assert "zv_move.json" in curves._suptitle.get_text()
    texts = [t.get_text() for legend in curves.legends for t in legend.get_texts()]
    assert texts == ["zv_move"]
    assert "zv_move.json" in vectors.axes[0].get_title()
