"""``qcontrol identify DATA.csv``: the library's fit from a CSV; bad CSVs are one line naming
the file (exit 2)."""

from __future__ import annotations

import json

import numpy as np
import pytest

import qcontrol as qc
from qcontrol.cli import main

T = np.arange(0.0, 1.0, 1e-3)
STEP = qc.Timeline.step(0, 4, at=0.1)


def _write(path, t, y, header="time_s,angle_deg"):
    np.savetxt(path, np.column_stack((t, y)), delimiter=",", header=header, comments="",
               fmt="%.9g")
    return str(path)


@pytest.fixture
def step_csv(tmp_path):
    y = qc.simulate(qc.Plant.thesis(), STEP, T) + np.random.default_rng(0).normal(0, 0.01, T.size)
    return _write(tmp_path / "step.csv", T, y), y


def test_json_is_the_library_fit(step_csv, capsys):
    path, y = step_csv
    assert main(["identify", path, "--json", "--step-levels", "4"]) == 0
    data = json.loads(capsys.readouterr().out)
    columns = np.loadtxt(path, delimiter=",", skiprows=1)
    fit = qc.identify(columns[:, 0], columns[:, 1], step_levels=4)
    assert data["natural_frequency_hz"] == pytest.approx(fit.natural_frequency_hz, rel=1e-12)
    assert data["damping_ratio"] == pytest.approx(0.19, rel=0.01)
    assert data["gain_deg_per_level"] == pytest.approx(0.6407, rel=0.005)
    lo, hi = data["intervals"]["natural_frequency_hz"]
    assert lo < 14.4 < hi
    assert qc.Plant.from_dict(data["plant"]).natural_frequency_hz == data["natural_frequency_hz"]


@pytest.mark.slow
def test_text_report_timeline_order_and_plot(tmp_path, capsys):
    p3 = qc.Plant.thesis(order=3)
    command = qc.saccade(qc.Plant.thesis(), 0, 4).shifted(0.05)
    y = qc.simulate(p3, command, T) + np.random.default_rng(1).normal(0, 0.01, T.size)
    data = str(tmp_path / "saccade.csv")  # any column order
    np.savetxt(data, np.column_stack((y, T)), delimiter=",", header="angle,time", comments="")
    timeline = tmp_path / "command.json"
    timeline.write_text(command.to_json())
    plot = tmp_path / "fit.png"
    assert main(["identify", data, "--timeline", str(timeline), "--order", "3",
                 "--plot", str(plot)]) == 0
    out = capsys.readouterr().out
    assert "order 3" in out and "time constant:" in out and "step start" not in out
    assert plot.stat().st_size > 10_000
    frequency = float(out.split("natural frequency: ")[1].split(" Hz")[0])
    assert frequency == pytest.approx(11.4, rel=0.01)


def test_no_header_means_time_then_angle(tmp_path, capsys):
    y = qc.simulate(qc.Plant.thesis(), STEP, T)
    path = tmp_path / "bare.csv"
    np.savetxt(path, np.column_stack((T, y)), delimiter=",")
    assert main(["identify", str(path), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["gain_deg_per_level"] == pytest.approx(4 * 0.6407)


@pytest.mark.parametrize(("content", "message"), [
    ("", "no data (expected columns time, angle)"),
    ("time,value\n0,1\n", "no 'angle' column in the header (columns: time, value)"),
    ("time,angle\n", "no data rows after the header"),
    ("time,angle\n0,0\n0.001\n", "line 3: 1 column(s), need at least 2"),
    ("time,angle\n0,0\n0.001,abc\n", "line 3: '0.001,abc' is not two numbers"),
    ("time,angle\n0,0\n0.001,nan\n", "line 3: time 0.001, angle nan must be finite"),
    ("time,angle\n0,0\n0.002,0\n0.001,0\n", "line 4: time 0.001 s is not after the previous"),
])
def test_bad_csv_is_one_line_naming_the_file(tmp_path, capsys, content, message):
    path = tmp_path / "bad.csv"
    path.write_text(content)
    assert main(["identify", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err == f"qcontrol: error: {path}: {message}" or (
        err.startswith(f"qcontrol: error: {path}: {message}") and "\n" not in err), err


def test_binary_short_and_flat_data(tmp_path, capsys):
    binary = tmp_path / "binary.csv"
    binary.write_bytes(bytes(range(128, 256)))
    short = _write(tmp_path / "short.csv", T[T < 0.16], qc.simulate(qc.Plant.thesis(), STEP, T[T < 0.16]))
    flat = _write(tmp_path / "flat.csv", T, np.zeros(T.size))
    tiny = _write(tmp_path / "tiny.csv", T[:5], np.zeros(5))
    for path, message in ((str(binary), "not a text CSV file"),
                          (short, "at least one period of the oscillation"),
                          (flat, "no step found"), (tiny, "times has 5 samples; at least 20")):
        assert main(["identify", path]) == 2
        err = capsys.readouterr().err
        assert err.startswith(f"qcontrol: error: {path}: ") and message in err, err
        assert err.count("\n") == 1


def test_missing_file_and_bad_plot_suffix(tmp_path, step_csv, capsys):
    assert main(["identify", str(tmp_path / "none.csv")]) == 2
    assert "none.csv" in capsys.readouterr().err
    assert main(["identify", step_csv[0], "--plot", str(tmp_path / "fit.xyz")]) == 2
    assert "--plot" in capsys.readouterr().err


@pytest.mark.slow
def test_several_moves_print_both_frequencies_and_the_level_table(tmp_path, capsys):
    from qcontrol.identification.moves import predict, split_moves

    command = qc.Timeline(times=[0.1, 0.8, 1.5, 2.2], deltas=[4, -4, 16, -8])
    t = np.arange(0.0, 2.9, 1e-3)
    y = predict(qc.Plant.thesis(), command, split_moves(command, 0.1), 0.3, t)
    data = _write(tmp_path / "moves.csv", t, y + np.random.default_rng(2).normal(0, 0.01, t.size))
    timeline = tmp_path / "moves.json"
    timeline.write_text(command.to_json())
    assert main(["identify", data, "--timeline", str(timeline)]) == 0
    out = capsys.readouterr().out
    large = float(out.split("large-stroke frequency (§3.2.2): ")[1].split(" Hz")[0])
    assert large == pytest.approx(16.1, rel=0.002)
    table = out.split("level table (rest levels fitted, the others interpolated): ")[1]
    assert table.startswith("4: 2.56") and "16: 10.25" in table
    assert main(["identify", data, "--timeline", str(timeline), "--json"]) == 0
    plant = qc.Plant.from_dict(json.loads(capsys.readouterr().out)["plant"])
    assert plant.level_angles_deg is not None and plant.large_stroke_frequency_hz is not None


def test_json_is_strict_json_when_a_parameter_is_undetermined(tmp_path, capsys):
    """order 3 on a 2nd-order step: τ's interval is unbounded, printed as null, not Infinity."""
    y = qc.simulate(qc.Plant.second_order(14.4, 0.19), STEP, T) + \
        np.random.default_rng(0).normal(0, 0.01, T.size)
    assert main(["identify", _write(tmp_path / "s.csv", T, y), "--json", "--order", "3",
                 "--step-levels", "4"]) == 0
    data = json.loads(capsys.readouterr().out, parse_constant=lambda name: pytest.fail(name))
    assert data["intervals"]["time_constant_s"] == [None, None]
    assert data["standard_errors"]["time_constant_s"] is None
    assert None not in data["intervals"]["natural_frequency_hz"]
