"""The contract's Structs: what they accept and the exact errors for what they refuse."""

from __future__ import annotations

import math

import msgspec
import pytest
from twinarm.schemas import messages
from twinarm.schemas._codec import JSON, MSGPACK, decode, encode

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
        ({"schema_version": 3}, "Expected `int` <= 2 - at `$.schema_version`"),
        (
            {"obstacles": [{"type": "sphere", "name": "s", "center": [0, 0, 0], "radius": 0}]},
            "Expected `float` > 0.0 - at `$.obstacles[0].radius`",
        ),
        (
            {"obstacles": [{"type": "cone", "name": "c"}]},
            "Invalid value 'cone' - at `$.obstacles[0].type`",
        ),
        (
            {"held": [[{"type": "plane", "name": "p", "point": [0, 0, 0], "normal": [0, 0, 1]}]]},
            "Invalid value 'plane' - at `$.held[0][0].type`",
        ),
        ({"held": [[]]}, "Expected `array` of length >= 2 - at `$.held`"),
        ({"id": "x" * 257}, "Expected `str` of length <= 256 - at `$.id`"),
    ],
)
def test_bad_requests_name_the_field(fields: dict[str, object], text: str) -> None:
    with pytest.raises(msgspec.ValidationError) as error:
        decode(encode(request(**fields), JSON), messages.PlanRequest, JSON)
    assert str(error.value) == text


def test_obstacles_and_held_objects_decode_as_tagged_shapes() -> None:
    obstacles = [
        {"type": "box", "name": "box", "center": [0.5, 0, 0.2], "half_sizes": [0.1, 0.1, 0.1]},
        {"type": "sphere", "name": "ball", "center": [0.4, 0.2, 0.3], "radius": 0.05},
        {"type": "capsule", "name": "bar", "a": [0, 0, 0], "b": [0, 0, 1], "radius": 0.02},
        {"type": "plane", "name": "wall", "point": [1, 0, 0], "normal": [-1, 0, 0]},
    ]
    held = [[{"type": "sphere", "name": "cup", "center": [0, 0, 0.1], "radius": 0.04}], []]
    decoded = decode(
        encode(request(obstacles=obstacles, held=held), JSON), messages.PlanRequest, JSON
    )
    assert [type(shape).__name__ for shape in decoded.obstacles] == [
        "Box",
        "Sphere",
        "Capsule",
        "Plane",
    ]
    assert decoded.obstacles[0].rpy == [0.0, 0.0, 0.0]  # rpy defaults to none
    assert msgspec.to_builtins(decoded.held) == held


def test_missing_goal_is_named() -> None:
    with pytest.raises(msgspec.ValidationError) as error:
        decode(b'{"start":' + encode(ZEROS, JSON) + b"}", messages.PlanRequest, JSON)
    assert str(error.value) == "Object missing required field `goal` (or `goal_poses`) - at `$`"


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
                kind="arm_arm",
                gap=0.2,
                time=0.01,
                bodies=["left.hand", "right.forearm"],
                points=[[0.0, 0.0, 0.0], [0.0, 0.2, 0.0]],
            ),
            clearances=[
                messages.Clearance(
                    kind="arm_arm",
                    gap=0.2,
                    time=0.01,
                    bodies=["left.hand", "right.forearm"],
                    points=[[0.0, 0.0, 0.0], [0.0, 0.2, 0.0]],
                ),
                messages.Clearance(
                    kind="world",
                    gap=0.3,
                    time=0.0,
                    bodies=["left.hand", "obstacle.box"],
                    points=[[0.0, 0.0, 0.0], [0.3, 0.0, 0.0]],
                ),
            ],
            safety_distance=0.02,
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
