"""Validation of the robot model document, its round trip and loading from files.

Every refused document must raise PlanningError with code INVALID_MODEL and a message naming the
arm, the row and the field; the expected texts are written out here from the contract, not
copied from a run.
"""

from __future__ import annotations

import copy
import json
import math
import tomllib
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from twinarm.planner import PlanningError, RobotModel, load_model, preset
from twinarm.planner._errors import INVALID_MODEL
from twinarm.planner._world import rpy_matrix

HALF_PI = math.pi / 2
EXACT = 1e-12
"""Agreement (dimensionless or model units) expected up to floating-point rounding."""
LEFT = "$.arms[0] ('left')"
RIGHT = "$.arms[1] ('right')"


def iiwa() -> dict[str, Any]:
    """A fresh dual-iiwa14 model document (arms 'left' and 'right')."""
    return preset("dual-iiwa14").to_document()


def refused(document: Any) -> PlanningError:
    """The INVALID_MODEL error that ``document`` must raise."""
    with pytest.raises(PlanningError) as caught:
        RobotModel.from_document(document)
    assert caught.value.code == INVALID_MODEL
    return caught.value


def edited(edit: Callable[[dict[str, Any]], None]) -> dict[str, Any]:
    document = iiwa()
    edit(document)
    return document


def set_dh(arm: int, row: int, column: int, value: float) -> Callable[[dict[str, Any]], None]:
    def edit(document: dict[str, Any]) -> None:
        document["arms"][arm]["dh"][row][column] = value

    return edit


# --- S-R-S rules (planner/_model.py _check_srs) --------------------------------------------------

SRS_CASES = [
    # Every a must be 0, on every row (here rows 1, 3 and 7).
    (
        set_dh(0, 0, 0, 0.1),
        f"{LEFT}.dh[0] (joint 1) a = 0.1: must be 0 for an S-R-S arm",
        "$.arms[0].dh[0]",
        "a",
    ),
    (
        set_dh(1, 2, 0, -0.05),
        f"{RIGHT}.dh[2] (joint 3) a = -0.05: must be 0 for an S-R-S arm",
        "$.arms[1].dh[2]",
        "a",
    ),
    (
        set_dh(0, 6, 0, 0.01),
        f"{LEFT}.dh[6] (joint 7) a = 0.01: must be 0 for an S-R-S arm",
        "$.arms[0].dh[6]",
        "a",
    ),
    # d of rows 2, 4, 6 must be 0: joints 1-3 meet at the shoulder, 3-5 at the elbow, 5-7 at the
    # wrist.
    *[
        (
            set_dh(0, row, 2, 0.02),
            f"{LEFT}.dh[{row}] (joint {row + 1}) d = 0.02: must be 0 (joint "
            "axes must meet at the shoulder, elbow and wrist) for an S-R-S arm",
            f"$.arms[0].dh[{row}]",
            "d",
        )
        for row in (1, 3, 5)
    ],
    # |alpha| = pi/2 on rows 1-6.
    *[
        (
            set_dh(1, row, 1, 1.0),
            f"{RIGHT}.dh[{row}] (joint {row + 1}) alpha = 1.0: must be +pi/2 "
            "or -pi/2 for an S-R-S arm",
            f"$.arms[1].dh[{row}]",
            "alpha",
        )
        for row in range(6)
    ],
    (
        set_dh(0, 2, 1, 0.0),
        f"{LEFT}.dh[2] (joint 3) alpha = 0.0: must be +pi/2 or -pi/2 for an S-R-S arm",
        "$.arms[0].dh[2]",
        "alpha",
    ),
    # The base-shoulder offset d_1 may be 0 but not negative.
    (
        set_dh(0, 0, 2, -0.36),
        f"{LEFT}.dh[0] (joint 1) d = -0.36: must not be negative for an S-R-S arm",
        "$.arms[0].dh[0]",
        "d",
    ),
    # Upper arm (d_3), forearm (d_5) and hand (d_7) lengths must be positive.
    (
        set_dh(0, 2, 2, 0.0),
        f"{LEFT}.dh[2] (joint 3) d = 0.0: the upper arm length must be positive for an S-R-S arm",
        "$.arms[0].dh[2]",
        "d",
    ),
    (
        set_dh(1, 4, 2, -0.4),
        f"{RIGHT}.dh[4] (joint 5) d = -0.4: the forearm length must be positive for an S-R-S arm",
        "$.arms[1].dh[4]",
        "d",
    ),
    (
        set_dh(1, 6, 2, 0.0),
        f"{RIGHT}.dh[6] (joint 7) d = 0.0: the hand length must be positive for an S-R-S arm",
        "$.arms[1].dh[6]",
        "d",
    ),
]


@pytest.mark.parametrize(("edit", "message", "path", "field"), SRS_CASES)
def test_non_srs_arms_are_refused(edit, message, path, field) -> None:
    error = refused(edited(edit))
    assert error.message == message
    assert error.detail == {"path": path, "field": field}


@pytest.mark.parametrize(
    "edit",
    [
        set_dh(0, 6, 1, 0.3),  # the last alpha is free
        set_dh(0, 0, 2, 0.0),  # d_1 = 0: shoulder at the base (the paper's arms)
        set_dh(0, 1, 1, -HALF_PI),  # either sign of alpha
        set_dh(0, 3, 3, 0.7),  # theta offsets are free
        set_dh(0, 2, 0, 0.5e-9),  # within SRS_LENGTH_TOLERANCE = 1e-9
        set_dh(0, 1, 1, HALF_PI + 0.5e-9),  # within SRS_ANGLE_TOLERANCE = 1e-9
    ],
)
def test_srs_variants_are_accepted(edit) -> None:
    RobotModel.from_document(edited(edit))


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (set_dh(0, 2, 0, 2e-9), f"{LEFT}.dh[2] (joint 3) a = 2e-09: must be 0 for an S-R-S arm"),
        (
            set_dh(0, 1, 1, HALF_PI + 2e-9),
            f"{LEFT}.dh[1] (joint 2) alpha = {HALF_PI + 2e-9!r}: "
            "must be +pi/2 or -pi/2 for an S-R-S arm",
        ),
    ],
)
def test_srs_tolerances_are_tight(edit, message) -> None:
    assert refused(edited(edit)).message == message


# --- shapes, values, limits ---------------------------------------------------------------------


def setter(*keys: Any, value: Any) -> Callable[[dict[str, Any]], None]:
    """An edit that sets document[k0][k1]... = value."""

    def edit(document: dict[str, Any]) -> None:
        target = document
        for key in keys[:-1]:
            target = target[key]
        target[keys[-1]] = value

    return edit


def deleter(*keys: Any) -> Callable[[dict[str, Any]], None]:
    def edit(document: dict[str, Any]) -> None:
        target = document
        for key in keys[:-1]:
            target = target[key]
        del target[keys[-1]]

    return edit


SEVEN_BY_FOUR = [[0.0, HALF_PI, 0.1, 0.0]] * 7
FIELD_CASES = [
    # Wrong row counts.
    (
        setter("arms", 0, "dh", value=SEVEN_BY_FOUR[:6]),
        f"{LEFT}.dh must have shape [7, 4], got [6, 4]",
        "$.arms[0].dh",
    ),
    (
        setter("arms", 1, "dh", value=[*SEVEN_BY_FOUR, [0.0, 0.0, 0.1, 0.0]]),
        f"{RIGHT}.dh must have shape [7, 4], got [8, 4]",
        "$.arms[1].dh",
    ),
    (
        setter("arms", 0, "dh", value=[row[:3] for row in SEVEN_BY_FOUR]),
        f"{LEFT}.dh must have shape [7, 4], got [7, 3]",
        "$.arms[0].dh",
    ),
    (
        setter("arms", 0, "dh", value=[[0.0, HALF_PI, 0.1], *SEVEN_BY_FOUR[1:]]),
        f"{LEFT}.dh must be numbers of shape [7, 4]",
        "$.arms[0].dh",
    ),
    (
        setter("arms", 0, "position_limits", value=[[-1.0, 1.0]] * 8),
        f"{LEFT}.position_limits must have shape [7, 2], got [8, 2]",
        "$.arms[0].position_limits",
    ),
    (
        setter("arms", 1, "velocity_limits", value=[1.0] * 6),
        f"{RIGHT}.velocity_limits must have shape [7], got [6]",
        "$.arms[1].velocity_limits",
    ),
    (
        setter("arms", 1, "acceleration_limits", value=3.0),
        f"{RIGHT}.acceleration_limits must have shape [7], got []",
        "$.arms[1].acceleration_limits",
    ),
    (
        deleter("arms", 0, "velocity_limits"),
        f"{LEFT}.velocity_limits must have shape [7], got []",
        "$.arms[0].velocity_limits",
    ),
    (
        setter("arms", 0, "base", "xyz", value=[0.0, 0.35]),
        f"{LEFT}.base.xyz must have shape [3], got [2]",
        "$.arms[0].base.xyz",
    ),
    (
        deleter("arms", 1, "base", "rpy"),
        f"{RIGHT}.base must be {{'xyz': [3], 'rpy': [3]}}",
        "$.arms[1].base",
    ),
    # Inverted or empty position ranges.
    (
        setter("arms", 0, "position_limits", 2, value=[1.0, -1.0]),
        f"{LEFT}.position_limits[2] (joint 3): lower limit 1.0 is not below upper limit -1.0",
        "$.arms[0].position_limits[2]",
    ),
    (
        setter("arms", 1, "position_limits", 6, value=[0.5, 0.5]),
        f"{RIGHT}.position_limits[6] (joint 7): lower limit 0.5 is not below upper limit 0.5",
        "$.arms[1].position_limits[6]",
    ),
    # Non-finite values.
    (
        setter("arms", 0, "dh", 4, 2, value=math.nan),
        f"{LEFT}.dh[4][2] must be finite, got nan",
        "$.arms[0].dh[4][2]",
    ),
    (
        setter("arms", 1, "position_limits", 0, 0, value=-math.inf),
        f"{RIGHT}.position_limits[0][0] must be finite, got -inf",
        "$.arms[1].position_limits[0][0]",
    ),
    (
        setter("arms", 0, "velocity_limits", 3, value=math.inf),
        f"{LEFT}.velocity_limits[3] must be finite, got inf",
        "$.arms[0].velocity_limits[3]",
    ),
    (
        setter("arms", 0, "base", "rpy", 1, value=math.nan),
        f"{LEFT}.base.rpy[1] must be finite, got nan",
        "$.arms[0].base.rpy[1]",
    ),
    (
        setter("arms", 1, "links", 2, "radius", value=math.nan),
        "$.arms[1].links[2].radius must be finite, got nan",
        "$.arms[1].links[2].radius",
    ),
    (
        setter("safety_distance", value=math.inf),
        "$.safety_distance must be finite, got inf",
        "$.safety_distance",
    ),
    # Non-positive limits, radius and safety distance.
    (
        setter("arms", 0, "velocity_limits", 1, value=0.0),
        f"{LEFT}.velocity_limits[1] (joint 2) must be positive, got 0.0",
        "$.arms[0].velocity_limits[1]",
    ),
    (
        setter("arms", 1, "acceleration_limits", 6, value=-2),
        f"{RIGHT}.acceleration_limits[6] (joint 7) must be positive, got -2.0",
        "$.arms[1].acceleration_limits[6]",
    ),
    (
        setter("arms", 1, "links", 0, "radius", value=0),
        "$.arms[1].links[0].radius must be in (0, 1e4], got 0.0",
        "$.arms[1].links[0].radius",
    ),
    (
        setter("safety_distance", value=-0.14),
        "$.safety_distance (the least surface gap) must be >= 0, got -0.14",
        "$.safety_distance",
    ),
    # Values of the wrong type.
    (
        setter("safety_distance", value="0.14"),
        "$.safety_distance must be a number, got '0.14'",
        "$.safety_distance",
    ),
    (
        setter("safety_distance", value=True),
        "$.safety_distance must be a number, got True",
        "$.safety_distance",
    ),
    (
        deleter("safety_distance"),
        "$.safety_distance must be a number, got None",
        "$.safety_distance",
    ),
    (
        setter("arms", 0, "links", 1, "radius", value=[0.06]),
        "$.arms[0].links[1].radius must be a number, got [0.06]",
        "$.arms[0].links[1].radius",
    ),
    (
        setter("arms", 0, "base", "xyz", 1, value=True),
        f"{LEFT}.base.xyz[1] must be a number, got True",
        "$.arms[0].base.xyz[1]",
    ),
    (
        setter("arms", 1, "velocity_limits", 2, value="1.5"),
        f"{RIGHT}.velocity_limits[2] must be a number, got '1.5'",
        "$.arms[1].velocity_limits[2]",
    ),
    (
        setter("arms", 0, "dh", value="dh"),
        f"{LEFT}.dh must be numbers of shape [7, 4]",
        "$.arms[0].dh",
    ),
    # Names.
    (setter("name", value=""), "$.name must be a non-empty string", "$.name"),
    (deleter("units"), "$.units must be a non-empty string", "$.units"),
    (
        setter("arms", 1, "name", value=7),
        "$.arms[1].name must be a non-empty string",
        "$.arms[1].name",
    ),
    (setter("arms", 1, "name", value="left"), "the two arms must have different names", "$.arms"),
    # Arm count and shape of the document.
    (setter("arms", value=[]), "$.arms must list exactly 2 arms", "$.arms"),
    (lambda d: d["arms"].pop(), "$.arms must list exactly 2 arms", "$.arms"),
    (
        lambda d: d["arms"].append(copy.deepcopy(d["arms"][0])),
        "$.arms must list exactly 2 arms",
        "$.arms",
    ),
    (setter("arms", value={"left": {}, "right": {}}), "$.arms must list exactly 2 arms", "$.arms"),
    (setter("arms", 1, value=["right"]), "$.arms[1] must be an object", "$.arms[1]"),
    # Joint names.
    (
        lambda d: d["joint_names"].pop(),
        "$.joint_names must list 14 non-empty names",
        "$.joint_names",
    ),
    (
        setter("joint_names", 3, value=""),
        "$.joint_names must list 14 non-empty names",
        "$.joint_names",
    ),
    (
        setter("joint_names", 9, value=9),
        "$.joint_names must list 14 non-empty names",
        "$.joint_names",
    ),
    (
        setter("joint_names", value="left_joint_1"),
        "$.joint_names must list 14 non-empty names",
        "$.joint_names",
    ),
    (
        setter("joint_names", 13, value="left_joint_1"),
        "$.joint_names must be unique",
        "$.joint_names",
    ),
    # Unknown fields.
    (setter("colour", value="blue"), "unknown model field(s) ['colour']", "$"),
    (setter("arms", 0, "mass", value=30.0), "$.arms[0]: unknown field(s) ['mass']", "$.arms[0]"),
    (
        setter("arms", 1, "base", "quat", value=[0, 0, 0, 1]),
        f"{RIGHT}.base must be {{'xyz': [3], 'rpy': [3]}}",
        "$.arms[1].base",
    ),
    # The optional hand-forearm limit: rad in (0, pi].
    (
        setter("arms", 0, "min_hand_forearm_angle", value=0.0),
        f"{LEFT}.min_hand_forearm_angle must be in (0, pi] rad, got 0.0",
        "$.arms[0].min_hand_forearm_angle",
    ),
    (
        setter("arms", 1, "min_hand_forearm_angle", value=-0.5),
        f"{RIGHT}.min_hand_forearm_angle must be in (0, pi] rad, got -0.5",
        "$.arms[1].min_hand_forearm_angle",
    ),
    (
        setter("arms", 1, "min_hand_forearm_angle", value=3.2),
        f"{RIGHT}.min_hand_forearm_angle must be in (0, pi] rad, got 3.2",
        "$.arms[1].min_hand_forearm_angle",
    ),
    (
        setter("arms", 0, "min_hand_forearm_angle", value=90),
        f"{LEFT}.min_hand_forearm_angle must be in (0, pi] rad, got 90.0",
        "$.arms[0].min_hand_forearm_angle",
    ),
    (
        setter("arms", 0, "min_hand_forearm_angle", value=math.nan),
        f"{LEFT}.min_hand_forearm_angle must be finite, got nan",
        "$.arms[0].min_hand_forearm_angle",
    ),
    (
        setter("arms", 1, "min_hand_forearm_angle", value="1.57"),
        f"{RIGHT}.min_hand_forearm_angle must be a number, got '1.57'",
        "$.arms[1].min_hand_forearm_angle",
    ),
    (
        setter("arms", 0, "min_hand_forearm_angle", value=None),
        f"{LEFT}.min_hand_forearm_angle must be a number, got None",
        "$.arms[0].min_hand_forearm_angle",
    ),
    (
        setter("arms", 0, "min_hand_forearm_angle", value=True),
        f"{LEFT}.min_hand_forearm_angle must be a number, got True",
        "$.arms[0].min_hand_forearm_angle",
    ),
]


@pytest.mark.parametrize(("edit", "message", "path"), FIELD_CASES)
def test_bad_fields_are_refused_with_exact_messages(edit, message, path) -> None:
    error = refused(edited(edit))
    assert error.message == message
    assert error.detail["path"] == path
    assert str(error) == f"INVALID_MODEL: {message}"


@pytest.mark.parametrize("document", [None, [], "model", 3])
def test_a_document_that_is_not_an_object_is_refused(document) -> None:
    error = refused(document)
    assert error.message == "the model document must be an object"
    assert error.detail == {"path": "$"}


# --- round trip, properties ---------------------------------------------------------------------


@pytest.mark.parametrize("name", ["paper", "dual-iiwa14"])
def test_document_round_trip(name: str) -> None:
    document = preset(name).to_document()
    again = RobotModel.from_document(document).to_document()
    assert again == document
    assert json.loads(json.dumps(again)) == again  # plain JSON values only


@pytest.mark.parametrize("limit", [1e-6, 1.2, math.pi])
def test_hand_forearm_limit_is_read_per_arm_and_written_back(limit: float) -> None:
    document = iiwa()
    document["arms"][1]["min_hand_forearm_angle"] = limit
    model = RobotModel.from_document(document)
    assert (model.arms[0].min_hand_forearm_angle, model.arms[1].min_hand_forearm_angle) == (
        None,
        limit,
    )
    again = model.to_document()
    assert "min_hand_forearm_angle" not in again["arms"][0]
    assert again["arms"][1]["min_hand_forearm_angle"] == limit
    assert again == document


def test_absent_hand_forearm_limit_stays_absent() -> None:
    model = RobotModel.from_document(iiwa())
    assert [arm.min_hand_forearm_angle for arm in model.arms] == [None, None]
    assert all("min_hand_forearm_angle" not in arm for arm in model.to_document()["arms"])


def test_integers_are_accepted_and_become_floats() -> None:
    document = iiwa()
    document["arms"][0]["base"]["xyz"] = [0, 1, 0]
    document["arms"][0]["links"][0]["radius"] = 1
    arm = RobotModel.from_document(document).to_document()["arms"][0]
    assert arm["base"]["xyz"] == [0.0, 1.0, 0.0] and isinstance(arm["base"]["xyz"][1], float)
    assert arm["links"][0]["radius"] == 1.0 and isinstance(arm["links"][0]["radius"], float)


def test_the_model_does_not_alias_the_document() -> None:
    document = iiwa()
    model = RobotModel.from_document(document)
    document["arms"][0]["dh"][2][2] = 99.0
    document["joint_names"][0] = "changed"
    assert model.arms[0].upper_arm == 0.42
    assert model.joint_names[0] == "left_joint_1"


def elementary_rpy(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """Rz(yaw) Ry(pitch) Rx(roll) as a product of elementary rotations."""

    def rot(axis: int, angle: float) -> np.ndarray:
        c, s = math.cos(angle), math.sin(angle)
        i, j = [k for k in range(3) if k != axis]
        r = np.eye(3)
        r[i, i], r[i, j], r[j, i], r[j, j] = c, -s, s, c
        if axis == 1:  # about y the sine signs are the other way round
            r[i, j], r[j, i] = s, -s
        return r

    return rot(2, yaw) @ rot(1, pitch) @ rot(0, roll)


def test_rpy_matrix_is_fixed_axis_rz_ry_rx() -> None:
    # Hand values: Rx(pi/2) e_z = (0, -1, 0); Ry(pi/2) e_z = (1, 0, 0); Rz(pi/2) e_x = (0, 1, 0).
    np.testing.assert_allclose(
        rpy_matrix(np.array([HALF_PI, 0, 0])) @ [0, 0, 1], [0, -1, 0], atol=EXACT
    )
    np.testing.assert_allclose(
        rpy_matrix(np.array([0, HALF_PI, 0])) @ [0, 0, 1], [1, 0, 0], atol=EXACT
    )
    np.testing.assert_allclose(
        rpy_matrix(np.array([0, 0, HALF_PI])) @ [1, 0, 0], [0, 1, 0], atol=EXACT
    )
    # Roll first, about the fixed x axis, then yaw: e_z -> (0, -1, 0) -> (1, 0, 0).
    np.testing.assert_allclose(
        rpy_matrix(np.array([HALF_PI, 0, HALF_PI])) @ [0, 0, 1], [1, 0, 0], atol=EXACT
    )
    rng = np.random.default_rng(2)
    for rpy in rng.uniform(-math.pi, math.pi, size=(20, 3)):
        np.testing.assert_allclose(rpy_matrix(rpy), elementary_rpy(*rpy), atol=EXACT)


def test_arm_properties_come_from_the_dh_rows() -> None:
    model = RobotModel.from_document(iiwa())
    left, right = model.arms
    assert (left.shoulder_offset, left.upper_arm, left.forearm, left.hand) == (
        0.36,
        0.42,
        0.40,
        0.126,
    )
    # Shoulder = base + d_1 along the base z axis (world +z here).
    np.testing.assert_allclose(left.shoulder, [0, 0.35, 0.36], atol=EXACT)
    np.testing.assert_allclose(right.shoulder, [0, -0.35, 0.36], atol=EXACT)
    assert model.position_limits.shape == (14, 2)
    assert model.velocity_limits.shape == model.acceleration_limits.shape == (14,)
    np.testing.assert_allclose(
        model.position_limits[7], [-math.radians(170), math.radians(170)], atol=EXACT
    )


def test_shoulder_follows_a_tilted_base() -> None:
    # Base pitched by pi/2: its z axis is world +x, so the shoulder is 0.36 along +x.
    document = iiwa()
    document["arms"][0]["base"] = {"xyz": [1.0, 2.0, 3.0], "rpy": [0.0, HALF_PI, 0.0]}
    shoulder = RobotModel.from_document(document).arms[0].shoulder
    np.testing.assert_allclose(shoulder, [1.36, 2.0, 3.0], atol=EXACT)


# --- loading from files -------------------------------------------------------------------------


def toml_value(value: Any) -> str:
    """A TOML inline value for floats, ints, strings, (nested) lists and tables."""
    if isinstance(value, str):
        return json.dumps(value)  # a JSON string of plain text is a TOML basic string
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k} = {toml_value(v)}" for k, v in value.items()) + "}"
    if isinstance(value, list):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, float) and not math.isfinite(value):
        return {math.inf: "inf", -math.inf: "-inf"}.get(value, "nan")
    return repr(value)


def to_toml(document: dict[str, Any]) -> str:
    """The model document as TOML: top-level keys, then one [[arms]] table per arm."""
    lines = [f"{key} = {toml_value(value)}" for key, value in document.items() if key != "arms"]
    for arm in document["arms"]:
        lines.append("\n[[arms]]")
        lines += [f"{key} = {toml_value(value)}" for key, value in arm.items() if key != "base"]
        lines.append("[arms.base]")
        lines += [f"{key} = {toml_value(value)}" for key, value in arm["base"].items()]
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize("name", ["paper", "dual-iiwa14"])
def test_load_model_from_json_and_toml(tmp_path: Path, name: str) -> None:
    document = preset(name).to_document()
    json_file = tmp_path / "model.json"
    json_file.write_text(json.dumps(document), encoding="utf-8")
    toml_file = tmp_path / "model.TOML"  # the suffix is matched without regard to case
    toml_file.write_text(to_toml(document), encoding="utf-8")
    assert tomllib.loads(toml_file.read_text(encoding="utf-8")) == document  # the writer is right
    assert load_model(json_file).to_document() == document
    assert load_model(str(toml_file)).to_document() == document


def test_load_model_reports_syntax_errors(tmp_path: Path) -> None:
    bad_json = tmp_path / "broken.json"
    bad_json.write_text('{"name": ', encoding="utf-8")
    with pytest.raises(json.JSONDecodeError) as expected:
        json.loads('{"name": ')
    with pytest.raises(PlanningError) as caught:
        load_model(bad_json)
    assert caught.value.code == INVALID_MODEL
    assert caught.value.message == f"broken.json: not valid json: {expected.value}"

    bad_toml = tmp_path / "broken.toml"
    bad_toml.write_text("name = \n", encoding="utf-8")
    with pytest.raises(tomllib.TOMLDecodeError) as expected_toml:
        tomllib.loads("name = \n")
    with pytest.raises(PlanningError) as caught:
        load_model(bad_toml)
    assert caught.value.message == f"broken.toml: not valid toml: {expected_toml.value}"


def test_load_model_validates_the_loaded_document(tmp_path: Path) -> None:
    document = iiwa()
    document["arms"][1]["dh"][3][2] = 0.05
    path = tmp_path / "model.json"
    path.write_text(json.dumps(document), encoding="utf-8")
    with pytest.raises(PlanningError) as caught:
        load_model(path)
    assert caught.value.message == (
        f"{RIGHT}.dh[3] (joint 4) d = 0.05: must be 0 (joint axes "
        "must meet at the shoulder, elbow and wrist) for an S-R-S arm"
    )
    # NaN is valid JSON for Python's parser but not a valid model value.
    path.write_text(
        json.dumps(iiwa()).replace('"safety_distance": 0.02', '"safety_distance": NaN'),
        encoding="utf-8",
    )
    with pytest.raises(PlanningError) as caught:
        load_model(path)
    assert caught.value.message == "$.safety_distance must be finite, got nan"
