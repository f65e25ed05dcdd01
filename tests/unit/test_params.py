"""Unit tests of uavland.vehicle.params: the paper's defaults and the validation of every field."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

import numpy as np
import pytest

from uavland.errors import ParameterError
from uavland.paper import targets as paper_targets
from uavland.vehicle.params import LEG_CORNERS, N_LEGS, VehicleParams, check_leg

# Total mass: a sum of a dozen short decimals, each addition within half an ulp of ~32 (3.6e-15);
# 1e-12 leaves a margin of a few hundred ulp and is far below any real error (>= 0.1 kg).
MASS_SUM_TOL = 1e-12

# Paper key (section [vehicle] of paper_targets.toml) -> VehicleParams field.
PAPER_FIELD = {
    "fuselage_mass_kg": "fuselage_mass",
    "hip_arm_mass_kg": "hip_arm_mass",
    "femur_arm_mass_kg": "femur_mass",
    "tibia_arm_mass_kg": "tibia_mass",
    "metatarsus_arm_mass_kg": "metatarsus_mass",
    "shock_absorber_mass_kg": "absorber_mass",
    "footpad_mass_kg": "footpad_mass",
    "motor_mass_kg": "motor_mass",
    "W_m": "footpad_w",
    "L_m": "footpad_l",
    "H_m": "footpad_h",
    "max_height_difference_m": "max_height_difference",
    "max_slope_deg": "max_slope_deg",
}

DEFAULTS = VehicleParams()
ALL_FIELDS = dataclasses.fields(VehicleParams)
# Derived from the dataclass, so that a new field is covered without editing this file.
NUMERIC_FIELDS = [f.name for f in ALL_FIELDS if f.type in ("float", float)]
TUPLE_FIELDS = [f.name for f in ALL_FIELDS if str(f.type).startswith("tuple")]
LIMIT_FIELDS = [name for name in TUPLE_FIELDS if name.endswith("_limits_deg")]

# The exceptions to "every number must be > 0". A new numeric field is held to > 0 until it is
# listed here, on purpose: allowing zero or a negative value must be a decision.
ZERO_ALLOWED = {"max_height_difference", "max_slope_deg", "hip_attach_z", "fuselage_com_z"}
NEGATIVE_ALLOWED = {"hip_attach_z", "ankle_rest_deg", "fuselage_com_z"}

KNOWN_BUGS: dict[tuple[str, str], str] = {}


def _paper_vehicle() -> Mapping[str, Any]:
    """Table 1 and section 3.1, from the project's transcription of the paper's figures."""
    return paper_targets()["vehicle"]


def _bad_values(name: str) -> list[tuple[str, Any]]:
    default = getattr(DEFAULTS, name)
    values: list[tuple[str, Any]] = [
        ("nan", math.nan),
        ("inf", math.inf),
        ("minus-inf", -math.inf),
        ("string", "abc"),
        ("numeric-string", "0.1"),
        ("none", None),
    ]
    if name not in NEGATIVE_ALLOWED:
        values.append(("negative", -abs(default) if default else -1.0))
    if name not in ZERO_ALLOWED:
        values.append(("zero", 0.0))
    return values


def _numeric_cases() -> list[Any]:
    cases = []
    for name in NUMERIC_FIELDS:
        for label, value in _bad_values(name):
            reason = KNOWN_BUGS.get((name, label))
            marks = (
                [pytest.mark.xfail(strict=True, raises=TypeError, reason=reason)] if reason else []
            )
            cases.append(pytest.param(name, value, id=f"{name}-{label}", marks=marks))
    return cases


def _raises_on(name: str, value: Any, **others: Any) -> ParameterError:
    with pytest.raises(ParameterError) as info:
        VehicleParams(**{name: value}, **others)
    return info.value


# ------------------------------------------------------------------------------------------
# Defaults: the paper's Table 1 and section 3.1
# ------------------------------------------------------------------------------------------


def test_field_lists_are_not_empty() -> None:
    # Guards the derivation from dataclasses.fields (e.g. against a change of annotations).
    assert len(NUMERIC_FIELDS) >= 20
    assert set(LIMIT_FIELDS) == {
        "hip1_limits_deg",
        "hip2_limits_deg",
        "knee_limits_deg",
        "ankle_limits_deg",
    }
    assert ZERO_ALLOWED <= set(NUMERIC_FIELDS)
    assert NEGATIVE_ALLOWED <= set(NUMERIC_FIELDS)


@pytest.mark.parametrize(("paper_key", "field_name"), sorted(PAPER_FIELD.items()))
def test_default_equals_paper_exactly(paper_key: str, field_name: str) -> None:
    assert getattr(DEFAULTS, field_name) == _paper_vehicle()[paper_key]


def test_total_mass_is_paper_total() -> None:
    paper = _paper_vehicle()
    assert DEFAULTS.total_mass == pytest.approx(32.8, abs=MASS_SUM_TOL)
    assert DEFAULTS.total_mass == pytest.approx(paper["total_mass_kg"], abs=MASS_SUM_TOL)
    # Table 1 itself adds up: one fuselage, four of each leg part and twelve motors.
    leg_parts = sum(
        paper[k]
        for k in PAPER_FIELD
        if k.endswith("_mass_kg") and k not in ("fuselage_mass_kg", "motor_mass_kg")
    )
    table_total = (
        paper["fuselage_mass_kg"] + N_LEGS * leg_parts + 3 * N_LEGS * paper["motor_mass_kg"]
    )
    assert table_total == pytest.approx(paper["total_mass_kg"], abs=MASS_SUM_TOL)


def test_mass_table_rows_are_table_1() -> None:
    paper = _paper_vehicle()
    expected = [
        ("Fuselage", 1, paper["fuselage_mass_kg"]),
        ("Hip arm", 4, paper["hip_arm_mass_kg"]),
        ("Femur arm", 4, paper["femur_arm_mass_kg"]),
        ("Tibia arm", 4, paper["tibia_arm_mass_kg"]),
        ("Metatarsus arm", 4, paper["metatarsus_arm_mass_kg"]),
        ("Shock absorber", 4, paper["shock_absorber_mass_kg"]),
        ("Footpad", 4, paper["footpad_mass_kg"]),
        ("Motor", 12, paper["motor_mass_kg"]),
    ]
    assert DEFAULTS.mass_table() == expected
    total = sum(n * m for _, n, m in DEFAULTS.mass_table())
    assert total == pytest.approx(DEFAULTS.total_mass, abs=MASS_SUM_TOL)


@pytest.mark.parametrize("leg", range(1, N_LEGS + 1))
def test_nominal_sole_is_at_the_papers_corner(leg: int) -> None:
    sx, sy = LEG_CORNERS[leg - 1]
    assert DEFAULTS.footpad_sole_nominal(leg) == (sx * 0.2, sy * 0.3, -0.4)
    # Legs 1 and 2 are on the -y side (the low side of a slope rising towards +y).
    assert (sy < 0) == (leg in (1, 2))
    hx, hy, hz = DEFAULTS.hip_attach_point(leg)
    assert math.hypot(hx, hy) == pytest.approx(DEFAULTS.hip_attach_radius, abs=MASS_SUM_TOL)
    assert (np.sign(hx), np.sign(hy)) == (sx, sy)
    assert hz == DEFAULTS.hip_attach_z


def test_legs_run_counter_clockwise_from_above() -> None:
    corners = np.array(LEG_CORNERS, dtype=float)
    # Shoelace formula: a positive signed area means counter-clockwise order.
    x, y = corners[:, 0], corners[:, 1]
    assert 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) > 0.0


# ------------------------------------------------------------------------------------------
# Validation of numeric fields
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize(("name", "value"), _numeric_cases())
def test_bad_numeric_value_raises_naming_the_field(name: str, value: Any) -> None:
    error = _raises_on(name, value)
    assert error.field == name
    assert name in str(error)
    assert repr(value) in str(error), "the message must show the offending value"


@pytest.mark.parametrize("name", sorted(ZERO_ALLOWED))
def test_zero_is_accepted_where_allowed(name: str) -> None:
    assert getattr(VehicleParams(**{name: 0.0}), name) == 0.0


@pytest.mark.parametrize("name", sorted(NEGATIVE_ALLOWED))
def test_negative_is_accepted_where_allowed(name: str) -> None:
    value = getattr(DEFAULTS, name) * 1.01 if getattr(DEFAULTS, name) < 0.0 else -0.01
    assert getattr(VehicleParams(**{name: value}), name) == value


def test_bool_is_not_a_number() -> None:
    _raises_on("fuselage_mass", True)


@pytest.mark.parametrize("value", [60.0, 75.0])
def test_max_slope_must_be_below_60_deg(value: float) -> None:
    assert _raises_on("max_slope_deg", value).field == "max_slope_deg"


def test_footpad_radius_must_be_below_h() -> None:
    error = _raises_on("footpad_radius", DEFAULTS.footpad_h)
    assert error.field == "footpad_radius"


def test_link_radius_must_be_below_half_the_shortest_arm() -> None:
    error = _raises_on("link_radius", 0.5 * DEFAULTS.femur_length)
    assert error.field == "link_radius"


# ------------------------------------------------------------------------------------------
# Validation of tuple fields
# ------------------------------------------------------------------------------------------


def _wrong_length_cases() -> list[Any]:
    cases = []
    for name in TUPLE_FIELDS:
        default = getattr(DEFAULTS, name)
        for length in (0, len(default) - 1, len(default) + 1):
            marks = []
            value = (default * 2)[:length]
            cases.append(pytest.param(name, value, id=f"{name}-len{length}", marks=marks))
    return cases


@pytest.mark.parametrize(("name", "value"), _wrong_length_cases())
def test_tuple_of_wrong_length_raises(name: str, value: tuple[float, ...]) -> None:
    error = _raises_on(name, value)
    assert error.field == name
    assert name in str(error)


def _bad_element_cases() -> list[Any]:
    cases = []
    for name in TUPLE_FIELDS:
        for index in range(len(getattr(DEFAULTS, name))):
            for label, bad in (("nan", math.nan), ("inf", math.inf), ("string", "x")):
                marks = []
                cases.append(
                    pytest.param(name, index, bad, id=f"{name}[{index}]-{label}", marks=marks)
                )
    return cases


@pytest.mark.parametrize(("name", "index", "bad"), _bad_element_cases())
def test_tuple_with_bad_element_raises(name: str, index: int, bad: Any) -> None:
    value = list(getattr(DEFAULTS, name))
    value[index] = bad
    error = _raises_on(name, tuple(value))
    assert error.field == name
    assert name in str(error)


@pytest.mark.parametrize("name", TUPLE_FIELDS)
@pytest.mark.parametrize("value", [None, 1.0, object()], ids=["none", "scalar", "object"])
def test_tuple_field_rejects_non_sequences(name: str, value: Any) -> None:
    assert _raises_on(name, value).field == name


@pytest.mark.parametrize(
    ("name", "text"),
    [("fuselage_size", "123"), ("hip1_limits_deg", "12"), ("knee_limits_deg", "01")],
)
def test_tuple_field_rejects_a_string(name: str, text: str) -> None:
    assert _raises_on(name, text).field == name


@pytest.mark.parametrize("index", range(3))
@pytest.mark.parametrize("bad", [0.0, -0.1])
def test_fuselage_size_must_be_positive(index: int, bad: float) -> None:
    size = list(DEFAULTS.fuselage_size)
    size[index] = bad
    assert _raises_on("fuselage_size", tuple(size)).field == "fuselage_size"


def test_tuples_are_normalised_to_tuples_of_floats() -> None:
    params = VehicleParams(hip1_limits_deg=[-30, 30], fuselage_size=np.array([0.3, 0.3, 0.1]))
    assert params.hip1_limits_deg == (-30.0, 30.0)
    assert isinstance(params.hip1_limits_deg, tuple)
    assert all(type(v) is float for v in params.fuselage_size)


@pytest.mark.parametrize("name", LIMIT_FIELDS)
@pytest.mark.parametrize("how", ["swapped", "equal", "below-180", "above-180"])
def test_limits_need_lower_below_upper_within_180(name: str, how: str) -> None:
    lo, hi = getattr(DEFAULTS, name)
    value = {
        "swapped": (hi, lo),
        "equal": (lo, lo),
        "below-180": (-181.0, hi),
        "above-180": (lo, 181.0),
    }[how]
    error = _raises_on(name, value)
    assert error.field == name
    assert name in str(error)


@pytest.mark.parametrize("rest", [-44.9, -95.1, 0.0, -180.0])
def test_ankle_rest_outside_ankle_limits_raises(rest: float) -> None:
    error = _raises_on("ankle_rest_deg", rest)
    assert error.field == "ankle_rest_deg"
    assert "ankle_limits_deg" in str(error)


@pytest.mark.parametrize("limits", [(-40.0, -10.0), (-70.0, -60.0)])
def test_ankle_limits_that_exclude_the_rest_angle_raise(limits: tuple[float, float]) -> None:
    assert _raises_on("ankle_limits_deg", limits).field == "ankle_rest_deg"


@pytest.mark.parametrize("rest", [-95.0, -45.0])
def test_ankle_rest_on_a_limit_is_accepted(rest: float) -> None:
    assert VehicleParams(ankle_rest_deg=rest).ankle_rest_deg == rest


@pytest.mark.parametrize(
    ("name", "arm"),
    [
        ("absorber_tibia_attach", "tibia_length"),
        ("absorber_metatarsus_attach", "metatarsus_length"),
    ],
)
@pytest.mark.parametrize("factor", [1.0, 1.5])
def test_absorber_attachment_beyond_the_arm_raises(name: str, arm: str, factor: float) -> None:
    offset = getattr(DEFAULTS, name)[1]
    error = _raises_on(name, (factor * getattr(DEFAULTS, arm), offset))
    assert error.field == name
    assert arm in str(error)


@pytest.mark.parametrize(
    ("name", "arm"),
    [
        ("absorber_tibia_attach", "tibia_length"),
        ("absorber_metatarsus_attach", "metatarsus_length"),
    ],
)
def test_shortening_the_arm_below_the_attachment_raises(name: str, arm: str) -> None:
    along = getattr(DEFAULTS, name)[0]
    assert _raises_on(arm, 0.9 * along).field == name


@pytest.mark.parametrize("name", ["absorber_tibia_attach", "absorber_metatarsus_attach"])
@pytest.mark.parametrize("along", [0.0, -0.01])
def test_absorber_attachment_distance_must_be_positive(name: str, along: float) -> None:
    assert _raises_on(name, (along, 0.01)).field == name


# ------------------------------------------------------------------------------------------
# from_dict, to_dict, replace, check_leg
# ------------------------------------------------------------------------------------------


def test_from_dict_round_trips_to_dict() -> None:
    data = DEFAULTS.to_dict()
    assert set(data) == {f.name for f in ALL_FIELDS}
    assert VehicleParams.from_dict(data) == DEFAULTS


def test_from_dict_rejects_an_unknown_key_by_name() -> None:
    with pytest.raises(ParameterError) as info:
        VehicleParams.from_dict({"footpad_w": 0.2, "wheel_radius": 0.1})
    assert info.value.field == "wheel_radius"
    assert "wheel_radius" in str(info.value)


def test_from_dict_validates_values() -> None:
    with pytest.raises(ParameterError) as info:
        VehicleParams.from_dict({"footpad_h": -1.0})
    assert info.value.field == "footpad_h"


def test_replace_changes_one_field_and_keeps_the_original() -> None:
    changed = DEFAULTS.replace(footpad_w=0.25)
    assert changed.footpad_w == 0.25
    assert DEFAULTS.footpad_w == 0.2
    assert dataclasses.replace(changed, footpad_w=0.2) == DEFAULTS


def test_replace_validates_again() -> None:
    with pytest.raises(ParameterError) as info:
        DEFAULTS.replace(motor_mass=-0.9)
    assert info.value.field == "motor_mass"


def test_params_are_frozen() -> None:
    with pytest.raises(dataclasses.FrozenInstanceError):
        DEFAULTS.footpad_w = 0.3  # type: ignore[misc]


def test_replace_with_an_unknown_field_is_a_type_error() -> None:
    with pytest.raises(TypeError):
        DEFAULTS.replace(wheel_radius=0.1)


@pytest.mark.parametrize("leg", range(1, N_LEGS + 1))
def test_check_leg_returns_a_valid_leg(leg: int) -> None:
    assert check_leg(leg) == leg


@pytest.mark.parametrize("leg", [0, 5, -1, 1.0, 2.5, "1", True, None])
def test_check_leg_rejects(leg: Any) -> None:
    with pytest.raises(ParameterError) as info:
        check_leg(leg)
    assert info.value.field == "leg"
    assert repr(leg) in str(info.value)


def test_check_leg_accepts_numpy_integers() -> None:
    assert check_leg(np.int64(2)) == 2


@pytest.mark.parametrize("method", ["footpad_sole_nominal", "leg_azimuth", "hip_attach_point"])
def test_per_leg_methods_check_the_leg(method: str) -> None:
    with pytest.raises(ParameterError) as info:
        getattr(DEFAULTS, method)(0)
    assert info.value.field == "leg"


def test_provenance_must_be_a_string() -> None:
    assert _raises_on("provenance", 3).field == "provenance"
