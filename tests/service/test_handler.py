"""The handler's answer to every kind of bad query: a stable code and a message naming the field.

These run without Zenoh: the handler is bytes in, bytes out.
"""

from __future__ import annotations

import math

import msgspec
import pytest
from hostile_queries import DEGENERATE, THIN_DEGENERATE
from twinarm.planner import PlanningError, preset
from twinarm.planner._errors import OUT_OF_LIMITS
from twinarm.schemas import messages
from twinarm.schemas._codec import JSON, MSGPACK, decode, encode
from twinarm.service.handler import Handler

ZEROS = [0.0] * 14


def refusing_planner(*_args: object, **_kwargs: object) -> None:
    raise PlanningError(
        OUT_OF_LIMITS,
        "start: left_joint_2 = 3.0 rad is above its upper limit 2.094 rad",
        {"field": "start", "joint": 1},
    )


def crashing_planner(*_args: object, **_kwargs: object) -> None:
    raise ZeroDivisionError("float division by zero")


@pytest.fixture(scope="module")
def handler() -> Handler:
    return Handler(preset(), max_payload=1024, planner=refusing_planner)


def error_of(outcome) -> messages.ErrorReply:
    assert not outcome.ok
    return decode(outcome.payload, messages.ErrorReply, outcome.encoding)


def request(**fields: object) -> dict[str, object]:
    return {"start": ZEROS, "goal": ZEROS, **fields}


@pytest.mark.parametrize(
    "payload, declared, code, message",
    [
        (
            b"",
            None,
            "MALFORMED",
            "empty payload: a plan query carries a PlanRequest in JSON or MessagePack",
        ),
        (
            b"plan please",
            None,
            "MALFORMED",
            "payload is not valid JSON: JSON is malformed: invalid character (byte 0)",
        ),
        (
            b"\xc1",
            "application/msgpack",
            "MALFORMED",
            "payload is not valid MessagePack: MessagePack data is malformed: "
            "invalid opcode '\\xc1' (byte 0)",
        ),
        (
            b'{"start": [1, 2]}',
            "application/json",
            "INVALID_INPUT",
            "invalid plan request: Expected `array` of length >= 14 - at `$.start`",
        ),
        (b"[1, 2]", None, "INVALID_INPUT", "invalid plan request: Expected `object`, got `array`"),
        (
            b"{}",
            "application/cbor",
            "UNSUPPORTED_ENCODING",
            "unsupported encoding 'application/cbor': send application/json or application/msgpack",
        ),
        (
            b"{" + b" " * 2000 + b"}",
            None,
            "PAYLOAD_TOO_LARGE",
            "payload of 2002 bytes exceeds the limit of 1024 bytes",
        ),
    ],
)
def test_bad_payloads(
    handler: Handler, payload: bytes, declared: str | None, code: str, message: str
) -> None:
    error = error_of(handler.plan(payload, declared))
    assert (error.code, error.message) == (code, message)
    assert error.schema_version == messages.SCHEMA_VERSION


@pytest.mark.parametrize(
    "fields, message, path",
    [
        (
            {"goal": [*ZEROS[:5], "x", *ZEROS[6:]]},
            "invalid plan request: Expected `float`, got `str` - at `$.goal[5]`",
            "$.goal[5]",
        ),
        (
            {"start": [*ZEROS[:13], 1e300]},
            "invalid plan request: Expected `float` <= 100.0 - at `$.start[13]`",
            "$.start[13]",
        ),
        (
            {"options": {"sample_period": 0}},
            "invalid plan request: Expected `float` >= 0.001 - at `$.options.sample_period`",
            "$.options.sample_period",
        ),
        ({"colour": "red"}, "invalid plan request: Object contains unknown field `colour`", "$"),
    ],
)
def test_invalid_requests_name_the_field_and_echo_the_id(
    handler: Handler, fields, message, path
) -> None:
    error = error_of(handler.plan(encode(request(id="q7", **fields), JSON), JSON))
    assert (error.code, error.message, error.detail, error.id) == (
        "INVALID_INPUT",
        message,
        {"path": path},
        "q7",
    )


def test_nan_in_messagepack_is_refused_and_answered_in_messagepack(handler: Handler) -> None:
    start = list(ZEROS)
    start[2] = math.nan
    outcome = handler.plan(encode(request(start=start), MSGPACK), MSGPACK)
    assert outcome.encoding == MSGPACK
    error = error_of(outcome)
    assert error.message == "invalid plan request: Expected `float` >= -100.0 - at `$.start[2]`"


def test_a_planning_error_keeps_its_code_message_and_detail(handler: Handler) -> None:
    error = error_of(handler.plan(encode(request(id="p1"), JSON), JSON))
    assert msgspec.structs.asdict(error) == {
        "schema_version": 2,
        "id": "p1",
        "code": "OUT_OF_LIMITS",
        "message": "start: left_joint_2 = 3.0 rad is above its upper limit 2.094 rad",
        "detail": {"field": "start", "joint": 1},
    }


def test_an_unexpected_exception_becomes_internal() -> None:
    handler = Handler(preset(), planner=crashing_planner)
    error = error_of(handler.plan(encode(request(id="c"), MSGPACK), MSGPACK))
    assert (error.code, error.message, error.id) == (
        "INTERNAL",
        "internal error: ZeroDivisionError: float division by zero",
        "c",
    )


def test_options_reach_the_planner_with_defaults_kept() -> None:
    seen = []

    def recording_planner(model, start, goal, options, deadline=None):
        seen.append((list(start), list(goal), options))
        raise PlanningError(OUT_OF_LIMITS, "stop here")

    handler = Handler(preset(), planner=recording_planner)
    handler.plan(encode(request(goal=[0.5] * 14, options={"velocity_scale": 0.25}), JSON), JSON)
    from twinarm.planner._result import PlanOptions

    assert seen == [(ZEROS, [0.5] * 14, PlanOptions(velocity_scale=0.25))]


@pytest.mark.parametrize("declared, encoding", [(None, JSON), ("application/msgpack", MSGPACK)])
def test_model_document_in_the_asked_encoding(handler: Handler, declared, encoding) -> None:
    outcome = handler.model_document(declared)
    assert outcome.ok and outcome.encoding == encoding
    document = decode(outcome.payload, messages.ModelDocument, encoding)
    assert msgspec.to_builtins(document) == preset().to_document()


def test_a_messagepack_reply_is_the_generic_encoding_of_the_json_one(planner) -> None:
    from sample_requests import SAMPLE_GOAL, SAMPLE_START
    from twinarm.planner._result import PlanOptions

    plan = planner(preset(), SAMPLE_START, SAMPLE_GOAL, PlanOptions())
    handler = Handler(preset(), planner=lambda *_args, **_kwargs: plan)
    asked = request(start=SAMPLE_START, goal=SAMPLE_GOAL, id="same")
    as_json = handler.plan(encode(asked, JSON), JSON)
    as_msgpack = handler.plan(encode(asked, MSGPACK), MSGPACK)
    assert as_json.ok and as_msgpack.ok
    reply = decode(as_json.payload, messages.PlanReply, JSON)
    assert as_msgpack.payload == msgspec.msgpack.encode(reply)


# --- the degenerate class -----------------------------------------------------------------------


@pytest.fixture(scope="module")
def planning_handler() -> Handler:
    """A handler of the default model with the real planner."""
    return Handler(preset())


def answer_code(outcome) -> str | None:
    """The error code of an outcome, ``None`` for a plan."""
    return None if outcome.ok else error_of(outcome).code


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
@pytest.mark.parametrize("query", DEGENERATE, ids=[q.name for q in DEGENERATE])
def test_a_degenerate_request_gets_its_code(planning_handler: Handler, query) -> None:
    from hostile_queries import degenerate_request

    payload = encode(degenerate_request(id=query.name, options=query.options), MSGPACK)
    assert answer_code(planning_handler.plan(payload, MSGPACK)) in query.allowed()


@pytest.fixture(scope="module")
def thin_handler() -> Handler:
    """A handler of dual-iiwa14's thin arms alone with the real planner."""
    from thin_arms import arms_alone

    return Handler(arms_alone())


@pytest.mark.parametrize("query", THIN_DEGENERATE, ids=[q.name for q in THIN_DEGENERATE])
def test_a_degenerate_request_of_the_thin_arms_gets_its_code(thin_handler: Handler, query) -> None:
    from hostile_queries import request

    payload = encode(request(id=query.name, options=query.options), MSGPACK)
    outcome = thin_handler.plan(payload, MSGPACK)
    assert answer_code(outcome) in query.allowed()
    if query.code == "WORK_LIMIT":
        error = error_of(outcome)
        assert "options.safety_distance" in error.message
        assert error.detail["field"] == "options.safety_distance"


REPORTED_24_GB = {
    "safety_distance": 0.7,
    "strategy": "direct",
    "velocity_scale": 0.01,
    "acceleration_scale": 0.01,
}
"""The options of the hardening report's 24 GB request (with the sample motion); its 0.7 m was
then the columns' axis distance."""


def test_the_reported_24_gb_request_is_refused_at_once_as_in_collision(
    planning_handler: Handler,
) -> None:
    """In contract version 2 its 0.7 m is a surface gap no pair of the start keeps."""
    from hostile_queries import request as sample

    payload = encode(sample(options=REPORTED_24_GB), JSON)
    error = error_of(planning_handler.plan(payload, JSON))
    assert (error.code, error.message) == (
        "IN_COLLISION",
        "start: left.column against left.forearm: gap 0.156 m (least allowed 0.700 m)",
    )
    assert error.detail["which"] == "start"
    assert error.detail["bodies"] == ["left.column", "left.forearm"]
    assert error.detail["safety_distance"] == 0.7


def test_the_reported_24_gb_request_is_refused_naming_the_option() -> None:
    """The report's request at the columns' gap of the thin arms alone (whose least gap it is,
    and the shoulders'): refused before any candidate, naming the option, the pair and the
    fixed gap (the check between samples would refuse it too, with bounded work:
    tests/planner/test_verification_bounded.py)."""
    from hostile_queries import request as sample
    from thin_arms import COLUMNS, arms_alone

    options = {**REPORTED_24_GB, "safety_distance": COLUMNS}
    error = error_of(Handler(arms_alone()).plan(encode(sample(options=options), JSON), JSON))
    assert (error.code, error.message) == (
        "WORK_LIMIT",
        "options.safety_distance = 0.58 m is too close to the fixed gap 0.58 m between "
        "left.upper_arm and right.upper_arm (the gap of their parts that no joint moves, which "
        "they never exceed): the check between samples cannot show that a motion from start to "
        "goal, which moves them, keeps it; choose a safety distance below 0.579998014 m (the "
        "farther below, the less the check subdivides)",
    )
    assert error.detail["field"] == "options.safety_distance"
    assert error.detail["bodies"] == ["left.upper_arm", "right.upper_arm"]


@pytest.mark.parametrize("timeout", [0.0, 600.5])
def test_a_timeout_out_of_bounds_is_invalid(handler: Handler, timeout: float) -> None:
    error = error_of(handler.plan(encode(request(options={"timeout": timeout}), JSON), JSON))
    bound = "> 0.0" if timeout == 0.0 else "<= 600.0"
    assert (error.code, error.message) == (
        "INVALID_INPUT",
        f"invalid plan request: Expected `float` {bound} - at `$.options.timeout`",
    )


def test_a_safety_distance_of_zero_plans(planning_handler: Handler) -> None:
    from hostile_queries import request as sample

    outcome = planning_handler.plan(encode(sample(options={"safety_distance": 0.0}), JSON), JSON)
    assert outcome.ok
    reply = decode(outcome.payload, messages.PlanReply, JSON)
    assert reply.report.safety_distance == 0.0


def test_a_query_past_its_deadline_is_refused_unplanned_naming_the_timeout() -> None:
    import time

    calls: list[object] = []

    def planner(*args: object, **_kwargs: object) -> None:
        calls.append(args)
        refusing_planner()

    handler = Handler(preset(), planner=planner, deadline_s=30.0)
    data = encode({"id": "late", "start": ZEROS, "goal": ZEROS}, MSGPACK)
    in_time = handler.plan(data, MSGPACK, arrival=time.monotonic() - 29.0)
    late = handler.plan(data, MSGPACK, arrival=time.monotonic() - 31.0)
    assert error_of(in_time).code == "OUT_OF_LIMITS" and len(calls) == 1
    error = error_of(late)
    assert (error.id, error.code, error.detail["path"], error.detail["timeout"]) == (
        "late",
        "DEADLINE_EXCEEDED",
        "$.options.timeout",
        30.0,
    )
    assert 31.0 <= error.detail["waited"] < 40.0
    assert error.message.startswith("not planned: the query waited 31")
    assert len(calls) == 1  # the late one was not planned


@pytest.mark.parametrize("same", [True, False])
def test_a_reply_limit_below_any_plan_names_the_service_setting_not_the_sample_period(
    planner, same
) -> None:
    from sample_requests import SAMPLE_GOAL, SAMPLE_START

    handler = Handler(preset(), max_reply=10_000)  # as an old log's limit, replayed
    goal = SAMPLE_START if same else SAMPLE_GOAL
    error = error_of(handler.plan(encode({"start": SAMPLE_START, "goal": goal}, JSON), JSON))
    assert error.code == "REPLY_TOO_LARGE"
    assert error.message.endswith(
        "(0 samples); ask the operator to raise the service's --max-reply-mb"
    )
    assert "sample_period to" not in error.message
    assert error.detail["min_sample_period"] is None


# --- the collision world through the handler ----------------------------------------------------

WORLD_START = [0.0, 0.4, 0.0, -1.6, 0.0, 1.0, 0.0] * 2
"""The sample start: both arms bent forward over the table."""
WORLD_GOAL = [0.3, 0.6, 0.0, -1.4, 0.0, 1.0, 0.0, -0.3, 0.6, 0.0, -1.4, 0.0, 1.0, 0.0]


@pytest.fixture(scope="module")
def planning() -> Handler:
    """A handler with the real planner."""
    return Handler(preset(), max_payload=1 << 16)


def world_request(**fields: object) -> bytes:
    return encode({"id": "w", "start": WORLD_START, "goal": WORLD_GOAL, **fields}, JSON)


def test_a_request_with_obstacles_plans_around_them_end_to_end(planning: Handler) -> None:
    obstacles = [
        {"type": "box", "name": "crate", "center": [0.9, 0.0, 0.2], "half_sizes": [0.1, 0.3, 0.2]},
        {"type": "sphere", "name": "ball", "center": [0.2, 0.9, 0.3], "radius": 0.1},
    ]
    outcome = planning.plan(world_request(obstacles=obstacles), JSON)
    assert outcome.ok, outcome.payload
    reply = decode(outcome.payload, messages.PlanReply, JSON)
    kinds = [c.kind for c in reply.report.clearances]
    assert kinds == ["arm_arm", "world", "self"]
    world = reply.report.clearances[1]
    assert world.gap >= reply.report.safety_distance == 0.02
    assert world.bodies[1] in {"world.table", "obstacle.crate", "obstacle.ball"}
    assert reply.report.clearance.gap == min(c.gap for c in reply.report.clearances)


def test_a_goal_inside_an_obstacle_is_refused_naming_it(planning: Handler) -> None:
    """The left hand ends inside a box around its goal: IN_COLLISION, with both bodies."""
    from twinarm.planner._kinematics import pair_points

    hand = pair_points(preset(), __import__("numpy").array([WORLD_GOAL]))[0, 0, 4]
    box = {"type": "box", "name": "box", "center": hand.tolist(), "half_sizes": [0.05] * 3}
    outcome = planning.plan(world_request(obstacles=[box]), JSON)
    error = error_of(outcome)
    assert error.code == "IN_COLLISION"
    assert error.message.startswith("goal: left.")
    assert "against obstacle 'box': gap -" in error.message
    assert error.detail["which"] == "goal" and error.detail["bodies"][1] == "obstacle.box"


@pytest.mark.parametrize(
    ("obstacles", "path"),
    [
        (
            [{"type": "sphere", "name": "s", "center": [0, 0, 0], "radius": -1}],
            "$.obstacles[0].radius",
        ),
        (
            [{"type": "box", "name": "b", "center": [0, 0, math.nan], "half_sizes": [1, 1, 1]}],
            "$.obstacles[0].center[2]",
        ),
        ([{"type": "blob", "name": "b"}], "$.obstacles[0].type"),
        (
            [{"type": "plane", "name": "p", "point": [0, 0, 0], "normal": [0, 0, 0]}],
            "$.obstacles[0].normal",
        ),
        (
            [
                {"type": "sphere", "name": "twin", "center": [0, 0, 5], "radius": 0.1},
                {"type": "sphere", "name": "twin", "center": [0, 5, 5], "radius": 0.1},
            ],
            "$.obstacles[1].name",
        ),
        (
            [
                {"type": "sphere", "name": f"s{k}", "center": [9, 9, k], "radius": 0.1}
                for k in range(257)
            ],
            "$.obstacles",
        ),
    ],
)
def test_malformed_shapes_are_invalid_input_at_their_path(
    planning: Handler, obstacles: list, path: str
) -> None:
    data = world_request(obstacles=obstacles)  # NaN goes out as null, refused the same way
    error = error_of(planning.plan(data, JSON))
    assert error.code == "INVALID_INPUT"
    assert error.detail.get("path") == path, error.message
    assert planning.plan(world_request(), JSON).ok  # and it keeps serving


def test_schema_version_1_is_refused_saying_why(planning: Handler) -> None:
    error = error_of(planning.plan(world_request(schema_version=1), JSON))
    assert error.code == "INVALID_INPUT"
    assert error.detail["path"] == "$.schema_version"
    assert "axis-to-axis distance" in error.message and "surface gap" in error.message


@pytest.mark.parametrize("encoding", [JSON, MSGPACK])
def test_an_out_of_limits_goal_is_answered_with_its_joint_and_limits(encoding: str) -> None:
    # The real planner's refusal: its detail reaches the client as written, limits included.
    model = preset()
    goal = list(ZEROS)
    goal[3] = 3.1
    error = error_of(Handler(model).plan(encode(request(goal=goal), encoding), encoding))
    low, high = model.position_limits[3]
    assert (error.code, error.detail) == (
        "OUT_OF_LIMITS",
        {"field": "goal[3]", "joint": "left_joint_4", "value": 3.1, "limits": [low, high]},
    )
