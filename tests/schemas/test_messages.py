"""The contract's Structs: what they accept and the exact errors for what they refuse."""

from __future__ import annotations

import math

import msgspec
import pytest
from twinarm.schemas import messages
from twinarm.schemas.codec import JSON, MSGPACK, decode, encode

ZEROS = [0.0] * 14


def request(**fields: object) -> dict[str, object]:
    return {"start": list(ZEROS), "goal": list(ZEROS), **fields}


@pytest.mark.parametrize("encoding", [JSON, MSGPACK])
def test_a_request_decodes_the_same_from_both_encodings(encoding: str) -> None:
    data = encode(request(id="r1", options={"velocity_scale": 0.5}), encoding)
    decoded = decode(data, messages.PlanRequest, encoding)
    assert decoded.id == "r1"
    assert decoded.start == ZEROS
    assert decoded.options == messages.PlanOptions(velocity_scale=0.5)
    assert decoded.schema_version == messages.SCHEMA_VERSION


def test_omitted_options_stay_absent_when_encoded() -> None:
    data = encode(messages.PlanRequest(start=ZEROS, goal=ZEROS), JSON)
    assert data == b'{"start":' + encode(ZEROS, JSON) + b',"goal":' + encode(ZEROS, JSON) + b"}"


@pytest.mark.parametrize(
    "value, text",
    [
        (math.nan, "Expected `float` >= -100.0 - at `$.start[3]`"),
        (math.inf, "Expected `float` <= 100.0 - at `$.start[3]`"),
        (-math.inf, "Expected `float` >= -100.0 - at `$.start[3]`"),
    ],
)
def test_messagepack_non_finite_joints_are_refused(value: float, text: str) -> None:
    start = list(ZEROS)
    start[3] = value
    with pytest.raises(msgspec.ValidationError) as error:
        decode(encode(request(start=start), MSGPACK), messages.PlanRequest, MSGPACK)
    assert str(error.value) == text


@pytest.mark.parametrize("literal", [b"NaN", b"Infinity", b"-Infinity"])
def test_json_non_finite_literals_are_refused(literal: bytes) -> None:
    data = (
        b'{"start":[0,0,0,'
        + literal
        + b',0,0,0,0,0,0,0,0,0,0],"goal":'
        + encode(ZEROS, JSON)
        + b"}"
    )
    with pytest.raises(msgspec.DecodeError, match="JSON is malformed"):
        decode(data, messages.PlanRequest, JSON)


def test_json_overflowing_number_is_refused() -> None:
    data = b'{"start":[0,0,0,1e999,0,0,0,0,0,0,0,0,0,0],"goal":' + encode(ZEROS, JSON) + b"}"
    with pytest.raises(msgspec.ValidationError) as error:
        decode(data, messages.PlanRequest, JSON)
    assert str(error.value) == "Number out of range - at `$.start[3]`"


@pytest.mark.parametrize(
    "fields, text",
    [
        ({"start": [0.0] * 13}, "Expected `array` of length >= 14 - at `$.start`"),
        ({"goal": [0.0] * 15}, "Expected `array` of length <= 14 - at `$.goal`"),
        ({"start": [*ZEROS[:13], "x"]}, "Expected `float`, got `str` - at `$.start[13]`"),
        ({"start": [*ZEROS[:13], True]}, "Expected `float`, got `bool` - at `$.start[13]`"),
        ({"shape": 1}, "Object contains unknown field `shape`"),
        ({"options": {"speed": 1}}, "Object contains unknown field `speed` - at `$.options`"),
        (
            {"options": {"velocity_scale": 0.0}},
            "Expected `float` >= 0.001 - at `$.options.velocity_scale`",
        ),
        (
            {"options": {"velocity_scale": 5e-324}},
            "Expected `float` >= 0.001 - at `$.options.velocity_scale`",
        ),
        (
            {"options": {"sample_period": 2e-5}},
            "Expected `float` >= 0.001 - at `$.options.sample_period`",
        ),
        (
            {"options": {"acceleration_scale": 1.5}},
            "Expected `float` <= 1.0 - at `$.options.acceleration_scale`",
        ),
        (
            {"options": {"safety_distance": -0.1}},
            "Expected `float` >= 0.0 - at `$.options.safety_distance`",
        ),
        ({"schema_version": 2}, "Expected `int` <= 1 - at `$.schema_version`"),
        ({"id": "x" * 257}, "Expected `str` of length <= 256 - at `$.id`"),
    ],
)
def test_bad_requests_name_the_field(fields: dict[str, object], text: str) -> None:
    with pytest.raises(msgspec.ValidationError) as error:
        decode(encode(request(**fields), JSON), messages.PlanRequest, JSON)
    assert str(error.value) == text


def test_missing_goal_is_named() -> None:
    with pytest.raises(msgspec.ValidationError) as error:
        decode(b'{"start":' + encode(ZEROS, JSON) + b"}", messages.PlanRequest, JSON)
    assert str(error.value) == "Object missing required field `goal`"


def sample_reply() -> messages.PlanReply:
    row = [0.25] * 14
    waypoint = messages.Waypoint(
        path_parameter=0.5,
        time=0.4,
        wrist=[0.1, 0.2, 0.3],
        elbow=[0.0, 0.1, 0.2],
        hand=[0.3, 0.2, 0.1],
    )
    return messages.PlanReply(
        id="r1",
        trajectory=messages.Trajectory(
            joint_names=[f"j{i}" for i in range(14)],
            time_from_start=[0.0, 0.01],
            positions=[row, row],
            velocities=[row, row],
            accelerations=[row, row],
        ),
        report=messages.Report(
            clearance=messages.Clearance(
                distance=0.2,
                time=0.01,
                links=["hand", "forearm"],
                points=[[0.0, 0.0, 0.0], [0.0, 0.2, 0.0]],
            ),
            safety_distance=0.14,
            intermediate_points=[[waypoint], []],
            pushes=1,
            push_distance=0.01,
            duration=0.01,
            goal_transition=[False, False],
            arm_angle_adjusted=[False, True],
            planner_version="0.1.0",
            timing=messages.Timing(total=0.0004, stages={"wrists": 0.0001}),
            method="paper",
            tried=[
                messages.Attempt(
                    method="direct", outcome="NO_COLLISION_FREE_PATH", message="links collide"
                ),
                messages.Attempt(method="paper", outcome="VERIFIED", duration=0.01),
            ],
        ),
    )


@pytest.mark.parametrize("encoding", [JSON, MSGPACK])
def test_a_reply_round_trips_through_both_encodings(encoding: str) -> None:
    reply = sample_reply()
    assert decode(encode(reply, encoding), messages.PlanReply, encoding) == reply


def test_a_reply_row_of_the_wrong_width_is_refused() -> None:
    document = msgspec.to_builtins(sample_reply())
    document["trajectory"]["velocities"][1] = [0.0] * 13
    with pytest.raises(msgspec.ValidationError) as error:
        msgspec.convert(document, messages.PlanReply)
    assert str(error.value) == (
        "Expected `array` of length >= 14 - at `$.trajectory.velocities[1]`"
    )


def test_the_model_document_of_every_preset_fits_the_struct() -> None:
    from twinarm.planner import PRESETS, preset

    for name in PRESETS:
        document = preset(name).to_document()
        assert msgspec.to_builtins(msgspec.convert(document, messages.ModelDocument)) == document


def test_the_hand_forearm_limit_round_trips_through_the_struct() -> None:
    """Set on one arm it survives convert and encode in both encodings; absent it stays absent
    (never written as null)."""
    from twinarm.planner import RobotModel, preset

    document = preset("dual-iiwa14").to_document()
    document["arms"][0]["min_hand_forearm_angle"] = 1.2
    struct = msgspec.convert(document, messages.ModelDocument)
    assert struct.arms[0].min_hand_forearm_angle == 1.2
    assert struct.arms[1].min_hand_forearm_angle is msgspec.UNSET
    for to_bytes, from_bytes in (
        (msgspec.json.encode, msgspec.json.decode),
        (msgspec.msgpack.encode, msgspec.msgpack.decode),
    ):
        plain = from_bytes(to_bytes(struct))
        assert plain == document
        assert RobotModel.from_document(plain).to_document() == document


@pytest.mark.parametrize(
    ("value", "text"),
    [
        (0.0, "Expected `float` > 0.0"),
        (3.5, "Expected `float` <= 3.141592653589793"),
        (None, "Expected `float`, got `null`"),
    ],
)
def test_a_bad_hand_forearm_limit_is_refused_by_the_struct(value: object, text: str) -> None:
    from twinarm.planner import preset

    document = preset("paper").to_document()
    document["arms"][1]["min_hand_forearm_angle"] = value
    with pytest.raises(msgspec.ValidationError) as error:
        msgspec.convert(document, messages.ModelDocument)
    assert str(error.value) == f"{text} - at `$.arms[1].min_hand_forearm_angle`"


def test_an_error_code_must_be_an_upper_case_word() -> None:
    with pytest.raises(msgspec.ValidationError) as error:
        msgspec.convert({"code": "bad code", "message": "m"}, messages.ErrorReply)
    assert str(error.value) == "Expected `str` matching regex '^[A-Z][A-Z_]*$' - at `$.code`"
