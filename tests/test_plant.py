"""Plant: validation, gains, modes, python-control conversions, amplitude rule."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest

import qcontrol as qc


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"natural_frequency_hz": -1.0, "damping_ratio": 0.19}, "natural_frequency_hz"),
        ({"natural_frequency_hz": float("nan"), "damping_ratio": 0.19}, "natural_frequency_hz"),
        ({"natural_frequency_hz": 14.4, "damping_ratio": 1.0}, "damping_ratio.*underdamped"),
        ({"natural_frequency_hz": 14.4, "damping_ratio": 0.0}, "damping_ratio"),
        ({"natural_frequency_hz": 14.4, "damping_ratio": "x"}, "damping_ratio"),
        ({"natural_frequency_hz": 14.4, "damping_ratio": 0.19, "degrees_per_level": 0},
         "degrees_per_level"),
        ({"natural_frequency_hz": 14.4, "damping_ratio": 0.19, "time_constant_s": -0.005},
         "time_constant_s"),
        ({"natural_frequency_hz": 14.4, "damping_ratio": 0.19, "max_level": 17},
         "level bounds"),
        ({"natural_frequency_hz": 14.4, "damping_ratio": 0.19, "min_level": 1},
         "level bounds"),
        ({"natural_frequency_hz": 14.4, "damping_ratio": 0.19, "max_level": 2.5}, "max_level"),
        ({"natural_frequency_hz": 14.4, "damping_ratio": 0.19, "level_angles_deg": (0.0, 1.0)},
         "level_angles_deg"),
        ({"natural_frequency_hz": 14.4, "damping_ratio": 0.19, "large_stroke_fraction": 0},
         "large_stroke_fraction"),
    ],
)
def test_bad_parameters_name_the_field(kwargs, match):
    with pytest.raises(ValueError, match=match):
        qc.Plant(**kwargs)


def test_level_table_rules():
    table = [0.6 * k for k in range(17)]
    qc.Plant.thesis().replace(level_angles_deg=tuple(table))
    with pytest.raises(ValueError, match="level 0"):
        qc.Plant.thesis().replace(level_angles_deg=tuple(v + 0.1 for v in table))
    table[5] = table[4]
    with pytest.raises(ValueError, match="increase"):
        qc.Plant.thesis().replace(level_angles_deg=tuple(table))


def test_residue_and_degrees_per_level_are_one_gain():
    plant = qc.Plant.second_order(14.4, 0.19, residue=6650.3)
    wn = 2 * math.pi * 14.4
    assert plant.degrees_per_level == pytest.approx(6650.3 / wn**2)
    assert plant.residue == pytest.approx(6650.3)
    with pytest.raises(ValueError, match="not both"):
        qc.Plant.second_order(14.4, 0.19, residue=6650.3, degrees_per_level=0.64)


@pytest.mark.parametrize("order", [2, 3])
def test_python_control_models(order):
    plant = qc.Plant.thesis(order=order)
    ss, tf = plant.to_state_space(), plant.to_transfer_function()
    assert control.dcgain(ss) == pytest.approx(plant.degrees_per_level)
    assert control.dcgain(tf) == pytest.approx(plant.degrees_per_level)
    np.testing.assert_allclose(np.sort_complex(control.poles(ss)),
                               np.sort_complex(np.array(plant.poles())), rtol=1e-9)
    # the modes reproduce the python-control step response
    t = np.linspace(0, 0.4, 801)
    reference = control.step_response(ss, t).outputs / plant.degrees_per_level
    np.testing.assert_allclose(plant.step_response(t), reference, atol=1e-6)


def test_modes_start_from_rest():
    for order in (2, 3):
        modes = qc.Plant.thesis(order=order).modes()
        assert 1 + sum(m.coefficient.real for m in modes) == pytest.approx(0.0, abs=1e-12)
        assert sum(1 for m in modes if m.oscillatory) == 1


def test_amplitude_dependent_frequency_rule():
    plant = qc.Plant.thesis()
    assert plant.for_move(0, 12).natural_frequency_hz == 14.4   # 75 % of 16 levels
    assert plant.for_move(0, 13).natural_frequency_hz == 16.1   # 81 %
    assert plant.for_move(16, 3).natural_frequency_hz == 16.1
    assert plant.for_move(0, 16).large_stroke_frequency_hz is None  # plain LTI afterwards
    assert qc.Plant.thesis(order=3).for_move(0, 16).natural_frequency_hz == 11.4


def test_dict_round_trip_and_presets():
    for plant in (qc.Plant.thesis(), qc.Plant.thesis(order=3), qc.Plant.thesis(pair=True)):
        assert qc.Plant.from_dict(plant.to_dict()) == plant
    custom = qc.Plant.from_dict({"preset": "thesis", "damping_ratio": 0.2})
    assert custom.damping_ratio == 0.2 and custom.natural_frequency_hz == 14.4
    third = qc.Plant.from_dict({"preset": "thesis_third_order"})
    assert third.order == 3


@pytest.mark.parametrize(
    ("data", "match"),
    [
        ({"preset": "thesis", "dampng_ratio": 0.2}, "unknown key.*dampng_ratio"),
        ({"natural_frequency_hz": 14.4}, "missing required key damping_ratio"),
        ({"preset": "nope"}, "preset"),
        ({"order": 3, "natural_frequency_hz": 14.4, "damping_ratio": 0.19}, "time_constant_s"),
        ({"order": 4, "natural_frequency_hz": 14.4, "damping_ratio": 0.19}, "order"),
        ({"natural_frequency_hz": 14.4, "damping_ratio": 2}, "plant: damping_ratio"),
    ],
)
def test_from_dict_errors(data, match):
    with pytest.raises(ValueError, match=match):
        qc.Plant.from_dict(data)


def test_plant_is_immutable():
    plant = qc.Plant.thesis()
    with pytest.raises(AttributeError):
        plant.damping_ratio = 0.3  # type: ignore[misc]


# ---------------------------------------------------------------------- physically meaningful ranges
OUT_OF_RANGE = [
    ({"natural_frequency_hz": 1e150}, "natural_frequency_hz=1e+150 must be within [0.001, 1e+06] Hz"),
    ({"natural_frequency_hz": 1e-4}, "natural_frequency_hz=0.0001 must be within"),
    ({"damping_ratio": 1e-5}, "damping_ratio=1e-05 must be within [0.0001, 0.999]"),
    ({"damping_ratio": 1.0 - 1e-9}, "damping_ratio=.* must be within"),
    ({"degrees_per_level": 5e-324}, "degrees_per_level=5e-324 must be within [1e-09, 1000] deg/level"),
    ({"degrees_per_level": 1e308}, "degrees_per_level=1e+308 must be within"),
    ({"time_constant_s": 1e-8}, "time_constant_s=1e-08 must be within [1e-07, 1000] s"),
    ({"time_constant_s": 1e4}, "time_constant_s=10000.0 must be within"),
    ({"time_constant_s": 1e-5}, "time_constant_s=1e-05 must be within [0.001, 1000] periods of "),
    ({"large_stroke_frequency_hz": 1e150}, "large_stroke_frequency_hz=1e+150 must be within"),
    ({"level_angles_deg": [1e300 * k for k in range(17)]}, "level_angles_deg reaches 1.6e+301 deg"),
]


@pytest.mark.parametrize(("changes", "match"), OUT_OF_RANGE)
def test_parameters_outside_their_physical_range_are_refused_on_every_path(changes, match, tmp_path):
    """fn 1e150 Hz or 5e-324 deg/level passed the old checks and broke the simulation later
    ("Maximum allowed size exceeded", OverflowError in metrics): Plant itself refuses them, so a
    plant file, a timeline's plant and Plant.from_dict (the emulator's WRITE) all do, one ValueError."""
    import json

    from qcontrol.scenario import load_plant

    match = match.replace("[", r"\[").replace("]", r"\]").replace("+", r"\+")
    base = qc.Plant.thesis(order=3 if "time_constant_s" in changes else 2).to_dict()
    with pytest.raises(ValueError, match=match):
        qc.Plant(**{"natural_frequency_hz": 14.4, "damping_ratio": 0.19, **changes})
    with pytest.raises(ValueError, match=match):
        qc.Plant.from_dict({**base, **changes})
    path = tmp_path / "plant.json"
    path.write_text(json.dumps({**base, **changes}))
    with pytest.raises(ValueError, match=match):
        load_plant(path)
    timeline = qc.Timeline.step(0, 1).to_dict()
    timeline["plant"] = {**base, **changes}
    with pytest.raises(ValueError, match=match):
        qc.Timeline.from_dict(timeline)


def test_a_residue_is_converted_only_within_the_ranges():
    with pytest.raises(ValueError, match=r"natural_frequency_hz=1e-300 must be within"):
        qc.Plant.second_order(1e-300, 0.19, residue=6650.3)  # was a ZeroDivisionError patched in from_dict
    with pytest.raises(ValueError, match=r"residue=6650.3 with natural_frequency_hz=1000000.0 gives "
                                         r"degrees_per_level=.* must be within \[1e-09, 1000\]"):
        qc.Plant.second_order(1e6, 0.19, residue=6650.3)


def test_the_range_ends_and_the_shipped_plants_are_accepted():
    low, high = qc.plant.FREQUENCY_RANGE_HZ
    tau_low, tau_high = qc.plant.TIME_CONSTANT_RANGE_S
    for fn in (low, high, 11.4, 14.4, 16.1):
        for zeta in (*qc.plant.DAMPING_RANGE, 0.19):
            qc.Plant(fn, zeta, degrees_per_level=qc.plant.DEGREES_PER_LEVEL_RANGE[0])
            for periods in qc.plant.TIME_CONSTANT_PERIODS:
                tau = min(max(periods / fn, tau_low), tau_high)
                qc.Plant(fn, zeta, degrees_per_level=qc.plant.DEGREES_PER_LEVEL_RANGE[1], time_constant_s=tau)
    assert qc.Plant.thesis(order=3).time_constant_s == 0.005
