"""SchoolParams: defaults, the field table, and every way a value can be wrong."""

import math
import pickle
import re

import numpy as np
import pytest

import shoal

FIELDS = shoal.SchoolParams.fields()


def test_defaults_match_table_and_are_valid():
    params = shoal.SchoolParams()
    params.validate()
    for row in FIELDS:
        assert getattr(params, row["name"]) == row["default"], row["name"]
        assert row["min"] <= row["default"] <= row["max"], row["name"]
        assert row["doc"], row["name"]


def test_contract_names_exist():
    names = {row["name"] for row in FIELDS}
    assert {"count", "seed", "body_length", "body_length_spread", "swimming_number"} <= names
    # Every coefficient of the seed's equation of motion has a keyword.
    assert {"drag", "cruise_speed", "alignment", "spacing", "attraction", "centring"} <= names


def test_keywords_set_fields_and_round_trip():
    params = shoal.SchoolParams(count=12, seed=5, body_length=0.5, boundary="sphere", boundary_size=(3, 3, 3))
    assert (params.count, params.seed, params.body_length, params.boundary) == (12, 5, 0.5, "sphere")
    assert params.boundary_size == (3.0, 3.0, 3.0)
    again = shoal.SchoolParams(**params.to_dict())
    assert again == params
    assert pickle.loads(pickle.dumps(params)) == params
    assert "count=12" in repr(params) and "drag" not in repr(params)
    assert params.replace(count=3).count == 3 and params.count == 12
    assert params != params.replace(seed=6)
    # Compared with anything else: unequal, not a TypeError.
    assert params != None and not params == 3 and params not in [None, "x", params.to_dict()]  # noqa: E711
    assert params in [None, again]


@pytest.mark.parametrize("row", FIELDS, ids=[r["name"] for r in FIELDS])
def test_out_of_range_values_name_the_parameter_and_range(row):
    name = row["name"]
    for value in [math.nan, math.inf, -math.inf, row["min"] - 1.0, row["max"] * 2 + 1.0]:
        with pytest.raises(ValueError, match=rf"^{name} must be in \[") as info:
            shoal.SchoolParams(**{name: value})
        assert "got" in str(info.value)


@pytest.mark.parametrize("name", [r["name"] for r in FIELDS if r["type"] != "real"])
def test_whole_number_parameters_reject_fractions_and_bools(name):
    with pytest.raises(ValueError, match=name):
        shoal.SchoolParams(**{name: 2.5})
    with pytest.raises(ValueError, match=name):
        shoal.SchoolParams(**{name: True})


def test_count_above_documented_maximum():
    with pytest.raises(ValueError, match=r"count must be in \[1, 1000000\]"):
        shoal.SchoolParams(count=shoal.MAX_COUNT + 1)


def test_setting_an_attribute_validates_and_keeps_the_old_value():
    params = shoal.SchoolParams()
    with pytest.raises(ValueError, match="drag"):
        params.drag = -1.0
    assert params.drag == 2.0
    with pytest.raises(ValueError, match="drag must be a number"):
        params.drag = "fast"


def test_unknown_keyword_is_a_type_error():
    with pytest.raises(TypeError, match="no parameter 'drgа'|no parameter"):
        shoal.SchoolParams(drgа=1.0)


@pytest.mark.parametrize(
    "kw, match",
    [
        (dict(min_speed=5.0, cruise_speed=2.0), "min_speed"),
        (dict(cruise_speed=12.0, max_speed=10.0), "cruise_speed"),
        (dict(min_tail_beat_frequency=10.0, max_tail_beat_frequency=5.0), "min_tail_beat_frequency"),
        (dict(collision_distance=3.0, perception_radius=2.0), "collision_distance"),
        (dict(optimal_distance=3.0, perception_radius=2.0), "optimal_distance"),
    ],
)
def test_inconsistent_pairs_are_rejected_when_the_school_is_made(kw, match):
    params = shoal.SchoolParams(**kw)
    with pytest.raises(ValueError, match=match):
        params.validate()
    with pytest.raises(ValueError, match=match):
        shoal.School(params)


@pytest.mark.parametrize(
    "kw, match",
    [
        (dict(boundary="cube"), "boundary must be one of"),
        (dict(boundary=3), "boundary"),
        (dict(boundary_size=(1, 2)), "boundary_size must be 3 numbers"),
        (dict(boundary_size=(1, -2, 3)), r"boundary_size must be 3 positive numbers \(m\): a box's half-extents"),
        (dict(boundary="sphere", boundary_size=(0.5, 0, 0)), r"or a sphere's radius and two more, unused, got \(0.5, 0, 0\)"),
        (dict(boundary_center=(0, math.nan, 0)), "boundary_center must be finite"),
        (dict(boundary_center="abc"), "boundary_center"),
    ],
)
def test_bad_boundary(kw, match):
    with pytest.raises(ValueError, match=match):
        shoal.SchoolParams(**kw)


def python_number(value):
    """How a message should write a number: Python's repr, a whole number without '.0'."""
    text = repr(float(value))
    return text[:-2] if text.endswith(".0") else text


@pytest.mark.parametrize("row", FIELDS, ids=[r["name"] for r in FIELDS])
def test_messages_write_the_range_and_the_value_as_python_does(row):
    name, unit = row["name"], f" {row['unit']}" if row["unit"] else ""
    range_text = f"[{python_number(row['min'])}, {python_number(row['max'])}]{unit}"
    above = row["max"] + (0.1 if row["type"] == "real" else 1.0)
    for value in [math.nan, math.inf, -math.inf, 3.4028234663852886e38, above]:
        with pytest.raises(ValueError) as info:
            shoal.SchoolParams(**{name: value})
        assert str(info.value) == f"{name} must be in {range_text}, got {python_number(value)}"


@pytest.mark.parametrize("value, text", [(-0.001, "-0.001"), (-1e-5, "-1e-05"), (1000.5, "1000.5"), (3.4e38, "3.4e+38"),
                                         (math.inf, "inf"), (-math.inf, "-inf"), (math.nan, "nan"), (2.5e16, "2.5e+16"),
                                         (-12.0, "-12")])
def test_step_and_frame_rate_messages_write_numbers_shortest(value, text):
    school = shoal.School(shoal.SchoolParams(count=3))
    with pytest.raises(ValueError, match=rf"^fps must be in \[1/60, 1000\] \(a frame is one step, of at most 60 s\), got {re.escape(text)}$"):
        school.advance(1, value)
    with pytest.raises(ValueError, match=rf"^dt must be in \(0, 60\] s, got {re.escape(text)}$"):
        school.step(value)
    with pytest.raises(ValueError, match=rf"^fps must be in \[1/60, 1000\] \(a frame is one step, of at most 60 s\), got {re.escape(text)}$"):
        shoal.simulate(shoal.SchoolParams(count=3), 2, fps=value)


def test_a_float32_value_is_written_as_the_float_it_is():
    school = shoal.School(shoal.SchoolParams(count=3))
    zeros = np.zeros((1, 3), np.float32)
    with pytest.raises(ValueError, match=r"^predator radii must be in \[0, 10000\] m, got -0.1$"):
        school.set_predators(zeros, zeros, np.array([-0.1], np.float32))


@pytest.mark.parametrize(
    "kw, match",
    [
        # Sw 1.1 with the default spread of 0.05: the longest stride 1.1 x 1.15, about 1.26 L a beat.
        (dict(swimming_number=1.1), r"^swimming_number x \(1 \+ 3 swimming_number_spread\), the longest stride of "
                                    r"a fish \(1\.26 L a beat\), must be less than wavelength \(1 L\): the body wave"),
        (dict(wavelength=0.7), r"longest stride of a fish \(0\.805 L a beat\), must be less than wavelength \(0\.7 L\)"),
        (dict(swimming_number=0.8, swimming_number_spread=0.1, wavelength=1.04), r"\(1\.04 L a beat\).*\(1\.04 L\)"),
        (dict(max_tail_beat_frequency=5.0, wavelength=0.9),
         r"^max_speed \(16 L/s\) must be less than max_tail_beat_frequency x wavelength \(5 Hz x 0\.9 L = 4\.5 L/s\)"),
    ],
)
def test_the_body_wave_must_outrun_the_fish(kw, match):
    # Slip U / V = Sw L / wavelength must stay below 1 (Barrett et al. 1999): a wave slower than
    # the fish pushes no water back. Raised when a school is made from the parameters.
    params = shoal.SchoolParams(count=5, **kw)
    with pytest.raises(ValueError, match=match):
        params.validate()
    with pytest.raises(ValueError, match=match):
        shoal.School(params)
    # Just inside both limits is a school.
    shoal.School(params.replace(swimming_number=0.99 * params.wavelength / (1 + 3 * params.swimming_number_spread),
                                max_tail_beat_frequency=1.01 * params.max_speed / params.wavelength))
