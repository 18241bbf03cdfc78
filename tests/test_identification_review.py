"""qc.identify and ``qcontrol identify`` on inputs a new user tries (review of issue 14 item 3):
data the model cannot explain, well-damped plants, CSV dialects and units."""

from __future__ import annotations

import numpy as np
import pytest

import qcontrol as qc

T = np.arange(0.0, 1.0, 1e-3)
TRUTH = qc.Plant.second_order(14.4, 0.19)


def _noisy(plant, timeline, t=T, noise=0.01, seed=0):
    return qc.simulate(plant, timeline, t) + np.random.default_rng(seed).normal(0, noise, t.size)


def test_several_moves_fitted_as_one_step_are_refused_not_fitted_silently():
    y = _noisy(TRUTH, qc.Timeline(times=[0.1, 0.4, 0.7], deltas=[4, 4, -6]))
    with pytest.raises(ValueError, match=r"not the response to one step \(several moves"):
        qc.identify(T, y, step_levels=4)


def test_a_timeline_that_does_not_match_the_data_is_refused():
    y = _noisy(TRUTH, qc.Timeline.step(0, 4, at=0.1))
    with pytest.raises(ValueError, match="not the response to this timeline"):
        qc.identify(T, y, timeline=qc.Timeline.step(0, 4, at=0.6))


def test_small_model_errors_and_quantised_encoders_are_still_fitted():
    """A slow drift (the documented limitation) and a 0.005 deg encoder (zero noise estimate)."""
    step = qc.Timeline.step(0, 4, at=0.1)
    drift = qc.identify(T, _noisy(TRUTH, step) + 0.2 * T, step_levels=4)
    assert drift.natural_frequency_hz == pytest.approx(14.4, rel=0.02)
    encoder = np.round(qc.simulate(TRUTH, step, T) / 0.005) * 0.005
    fit = qc.identify(T, encoder, step_levels=4)
    assert fit.natural_frequency_hz == pytest.approx(14.4, rel=1e-3)


@pytest.mark.parametrize("fn, zeta", [(30.0, 0.5), (30.0, 0.7), (10.0, 0.6)])
def test_well_damped_plants_are_identified(fn, zeta):
    """Their lobes sink under the noise after one or two crossings of the final angle."""
    truth = qc.Plant.second_order(fn, zeta, degrees_per_level=0.5)
    fit = qc.identify(T, _noisy(truth, qc.Timeline.step(0, 4, at=0.1)), step_levels=4)
    assert fit.natural_frequency_hz == pytest.approx(fn, rel=0.01)
    assert fit.damping_ratio == pytest.approx(zeta, rel=0.01)
    assert fit.gain_deg_per_level == pytest.approx(0.5, rel=0.005)
    assert fit.start_time_s == pytest.approx(0.1, abs=1e-3)


def test_a_record_shorter_than_a_period_after_the_step_is_still_refused():
    truth = qc.Plant.second_order(10.0, 0.6)
    t = np.arange(0.0, 0.15, 1e-3)                       # 50 ms after the step; period 125 ms
    with pytest.raises(ValueError, match="at least one period of the oscillation after the step"):
        qc.identify(t, _noisy(truth, qc.Timeline.step(0, 4, at=0.1), t=t), step_levels=4)


STEP = qc.Timeline.step(0, 4, at=0.1)


def _csv_fit(tmp_path, text, capsys, name="data.csv", encoding="utf-8", flags=("--step-levels", "4")):
    import json

    from qcontrol.cli import main

    path = tmp_path / name
    path.write_bytes(text.encode(encoding))
    assert main(["identify", str(path), *flags, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


@pytest.mark.parametrize("header, sep, time_scale, angle_scale, decimal", [
    ("time;angle", ";", 1.0, 1.0, "."),                  # semicolons
    ("time;angle", ";", 1.0, 1.0, ","),                  # semicolons and decimal commas
    (None, "\t", 1.0, 1.0, "."),                         # tabs, no header
    (None, " ", 1.0, 1.0, "."),                          # blanks, no header
    ("time_ms,angle_deg", ",", 1e3, 1.0, "."),           # time in ms, said in the header
    ("t [ms],angle (rad)", ",", 1e3, np.pi / 180, "."),
    ("Zeit;Winkel", ";", 1.0, 1.0, ","),                 # two unrecognised names
])
def test_csv_dialects_and_header_units_give_the_same_fit(tmp_path, capsys, header, sep,
                                                         time_scale, angle_scale, decimal):
    y = _noisy(TRUTH, STEP)
    lines = [] if header is None else [header]
    lines += [f"{a * time_scale:.9g}{sep}{b * angle_scale:.9g}".replace(".", decimal)
              for a, b in zip(T, y, strict=True)]
    data = _csv_fit(tmp_path, "\r\n".join(lines) + "\r\n", capsys)
    fit = qc.identify(T, y, step_levels=4)
    assert data["natural_frequency_hz"] == pytest.approx(fit.natural_frequency_hz, rel=1e-6)
    assert data["gain_deg_per_level"] == pytest.approx(fit.gain_deg_per_level, rel=1e-6)


def test_a_byte_order_mark_is_not_part_of_the_header(tmp_path, capsys):
    y = _noisy(TRUTH, STEP)
    text = "time,angle\n" + "".join(f"{a:.9g},{b:.9g}\n" for a, b in zip(T, y, strict=True))
    data = _csv_fit(tmp_path, text, capsys, encoding="utf-8-sig")
    assert data["natural_frequency_hz"] == pytest.approx(14.4, rel=0.01)


def test_an_unknown_unit_in_the_header_is_one_line_naming_it(tmp_path, capsys):
    from qcontrol.cli import main

    path = tmp_path / "arcmin.csv"
    path.write_text("time [s],angle [arcmin]\n0,0\n0.001,1\n")
    assert main(["identify", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "arcmin.csv" in err and "'arcmin'" in err


def test_a_step_down_needs_no_step_levels_and_a_timeline_takes_none():
    y = _noisy(TRUTH, qc.Timeline.step(8, 4, at=0.1))
    fit = qc.identify(T, y)                                  # one level down: Ψ = the height
    assert fit.timeline.deltas.tolist() == [-1]
    assert fit.gain_deg_per_level == pytest.approx(4 * 0.6407, rel=0.005)
    assert qc.identify(T, y, step_levels=-4).gain_deg_per_level == pytest.approx(0.6407, rel=0.005)
    with pytest.raises(ValueError, match="step_levels=4 is only for a bare step"):
        qc.identify(T, y, timeline=qc.Timeline.step(8, 4, at=0.1), step_levels=4)


def test_cli_step_down_without_flags(tmp_path, capsys):
    y = _noisy(TRUTH, qc.Timeline.step(8, 4, at=0.1))
    data = _csv_fit(tmp_path, "time,angle\n" + "".join(
        f"{a:.9g},{b:.9g}\n" for a, b in zip(T, y, strict=True)), capsys, flags=())
    assert data["gain_deg_per_level"] == pytest.approx(4 * 0.6407, rel=0.005)


@pytest.mark.parametrize("levels, seeds", [(1, range(5)), (4, range(10))])
def test_heavy_noise_steps_are_identified(levels, seeds):
    """0.1 deg noise: a 1-level step is 6 noises high (refused before: '10 x the noise'), and
    4-level steps whose lobes sink into the noise band (an IndexError before)."""
    for seed in seeds:
        fit = qc.identify(T, _noisy(TRUTH, qc.Timeline.step(0, levels, at=0.1), noise=0.1,
                                    seed=seed), step_levels=levels)
        assert fit.natural_frequency_hz == pytest.approx(14.4, rel=0.05)
        assert fit.damping_ratio == pytest.approx(0.19, rel=0.15)
        assert fit.gain_deg_per_level == pytest.approx(0.6407, rel=0.05)
        assert fit.residual_rms_deg == pytest.approx(0.1, rel=0.1)


def test_pure_noise_is_still_no_step():
    for seed in range(5):
        with pytest.raises(ValueError, match="no step found"):
            qc.identify(T, np.random.default_rng(seed).normal(0.0, 0.1, T.size))


def test_a_record_starting_mid_motion_says_it_must_start_at_rest():
    t = np.arange(0.05, 1.0, 1e-3)                       # the step was at 0: past its peak
    y = _noisy(TRUTH, qc.Timeline.step(0, 4, at=0.0), t=t)
    with pytest.raises(ValueError, match="starts mid-motion: it must start at rest"):
        qc.identify(t, y, step_levels=4)
    fit = qc.identify(t, y, timeline=qc.Timeline.step(0, 4, at=0.0))   # with its command: fine
    assert fit.gain_deg_per_level == pytest.approx(0.6407, rel=0.01)


def test_a_timeline_after_the_data_is_named_as_such():
    y = _noisy(TRUTH, qc.Timeline.step(0, 4, at=0.1))
    with pytest.raises(ValueError, match="first event at 5 s is after the data's last sample"):
        qc.identify(T, y, timeline=qc.Timeline.step(0, 4, at=5.0))


def test_a_lag_the_data_does_not_show_gets_an_unbounded_interval_around_its_value(tmp_path, capsys):
    """Order 3 on a 2nd-order response: tau is pinned at its smallest value; its interval was
    zero-width and beside the reported value."""
    import json

    y = _noisy(TRUTH, qc.Timeline.step(0, 4, at=0.1))
    fit = qc.identify(T, y, order=3, step_levels=4)
    lo, hi = fit.intervals["time_constant_s"]
    assert lo <= fit.time_constant_s <= hi and hi - lo > fit.time_constant_s
    f_lo, f_hi = fit.intervals["natural_frequency_hz"]
    assert f_lo < 14.4 < f_hi and f_hi - f_lo < 0.1               # the others stay determined
    json.dumps(fit.to_dict(), allow_nan=False)                    # strict JSON for scripts
