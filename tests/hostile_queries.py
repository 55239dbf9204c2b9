"""Hostile plan queries: the exact inputs of the hardening report, and a seeded fuzzer.

:data:`REPORTED` holds each input that once broke the service (an ``INTERNAL`` error, a query
dropped without a reply, a reply of 134 MB, a duplicate key obeyed, a terminal escape echoed)
with the coded answer it must get now. :func:`fuzz_queries` generates, from a seed, queries of
the same classes and random mutations of valid requests.
"""

from __future__ import annotations

import math
import random
import struct
from collections.abc import Iterator
from dataclasses import dataclass

import msgspec
from sample_requests import SAMPLE_GOAL, SAMPLE_START
from thin_arms import COLUMNS as THIN_COLUMNS

JSON = "application/json"
MSGPACK = "application/msgpack"
NESTING = 1000
"""Nesting depth of the deeply nested payloads (msgspec's recursion limit is about 990)."""


@dataclass(frozen=True)
class HostileQuery:
    """A plan query and the answer it must get: ``code`` and the exact ``message``."""

    name: str
    payload: bytes
    declared: str
    code: str
    message: str


def request(**fields: object) -> dict[str, object]:
    """The sample request (a plannable motion of the default model) with ``fields`` set."""
    return {"start": list(SAMPLE_START), "goal": list(SAMPLE_GOAL), **fields}


OUTWARD_START = [
    math.pi / 2,
    0.4,
    0.0,
    -1.6,
    0.0,
    1.0,
    0.0,
    -math.pi / 2,
    0.4,
    0.0,
    -1.6,
    0.0,
    1.0,
    0.0,
]
"""rad: both arms of the default model turned outward (away from each other), so that the
nearest bodies of the two arms are their fixed parts: the base columns, and the upper arms at
their shoulders."""
OUTWARD_GOAL = [
    math.pi / 2,
    0.7,
    0.0,
    -1.3,
    0.0,
    0.9,
    0.0,
    -math.pi / 2,
    0.7,
    0.0,
    -1.3,
    0.0,
    0.9,
    0.0,
]
"""rad: the outward start with both arms lowered a little."""


def degenerate_request(**fields: object) -> dict[str, object]:
    """A request of the degenerate class: the outward motion with ``fields`` set."""
    return {"start": list(OUTWARD_START), "goal": list(OUTWARD_GOAL), **fields}


def with_goal(index: int, value: float) -> dict[str, object]:
    goal = list(SAMPLE_GOAL)
    goal[index] = value
    return request(goal=goal)


SAMPLE_QUATERNION = [0.0, 1.0, 0.0, 0.0]
"""A unit quaternion [x, y, z, w]: the flange pointing down."""
SAMPLE_POSE = {"position": [0.2, 0.3, 0.5], "orientation": SAMPLE_QUATERNION}


def pose_request(quaternion: list[float]) -> dict[str, object]:
    """A pose-goal request whose second pose has ``quaternion``."""
    second = {"position": [0.2, -0.3, 0.5], "orientation": quaternion}
    return {"start": list(SAMPLE_START), "goal_poses": [SAMPLE_POSE, second]}


def _json(value: object) -> bytes:
    return msgspec.json.encode(value)


def _msgpack(value: object) -> bytes:
    return msgspec.msgpack.encode(value)


def _subnormal(value: float, path: str) -> str:
    return (
        f"invalid plan request: {value!r} is subnormal (nonzero and smaller than "
        f"2.2250738585072014e-308 in magnitude): send 0 or a normal number - at `{path}`"
    )


def _below(path: str, bound: str = "0.001") -> str:
    return f"invalid plan request: Expected `float` >= {bound} - at `{path}`"


_START, _GOAL = _json(SAMPLE_START), _json(SAMPLE_GOAL)
_UNKNOWN_EXTRA = "invalid plan request: Object contains unknown field `extra`"

REPORTED: list[HostileQuery] = [
    # 1. subnormal numbers once made the time law's duration NaN: INTERNAL
    HostileQuery(
        "subnormal-goal-json",
        _json(with_goal(13, 5e-324)),
        JSON,
        "INVALID_INPUT",
        _subnormal(5e-324, "$.goal[13]"),
    ),
    HostileQuery(
        "subnormal-goal-msgpack",
        _msgpack(with_goal(13, 5e-324)),
        MSGPACK,
        "INVALID_INPUT",
        _subnormal(5e-324, "$.goal[13]"),
    ),
    HostileQuery(
        "subnormal-goal-1e-310",
        _json(with_goal(13, 1e-310)),
        JSON,
        "INVALID_INPUT",
        _subnormal(1e-310, "$.goal[13]"),
    ),
    HostileQuery(
        "subnormal-velocity-scale",
        _json(request(options={"velocity_scale": 5e-324})),
        JSON,
        "INVALID_INPUT",
        _below("$.options.velocity_scale"),
    ),
    HostileQuery(
        "subnormal-acceleration-scale",
        _msgpack(request(options={"acceleration_scale": 1e-310})),
        MSGPACK,
        "INVALID_INPUT",
        _below("$.options.acceleration_scale"),
    ),
    # 2. nesting past msgspec's recursion limit once dropped the query unanswered
    HostileQuery(
        "deep-json",
        b"[" * NESTING + b"]" * NESTING,
        JSON,
        "INVALID_INPUT",
        "invalid plan request: Expected `object`, got `array`",
    ),
    HostileQuery(
        "deep-msgpack",
        b"\x91" * NESTING + b"\x90",
        MSGPACK,
        "INVALID_INPUT",
        "invalid plan request: Expected `object`, got `array`",
    ),
    HostileQuery(
        "deep-json-sniffed",
        b"[" * NESTING + b"]" * NESTING,
        "zenoh/bytes",
        "INVALID_INPUT",
        "invalid plan request: Expected `object`, got `array`",
    ),
    HostileQuery(
        "deep-json-in-a-field",
        b'{"id": "deep", "start": ' + b"[" * NESTING + b"]" * NESTING + b"}",
        JSON,
        "INVALID_INPUT",
        "invalid plan request: Expected `float`, got `array` - at `$.start[0]`",
    ),
    HostileQuery(
        "deep-json-in-an-unknown-field",
        b'{"id": "deep", "extra": ' + b"[" * NESTING + b"]" * NESTING + b"}",
        JSON,
        "INVALID_INPUT",
        _UNKNOWN_EXTRA,
    ),
    HostileQuery(
        "deep-msgpack-in-an-unknown-field",
        b"\x82\xa2id\xa4deep\xa5extra" + b"\x91" * NESTING + b"\x90",
        MSGPACK,
        "INVALID_INPUT",
        _UNKNOWN_EXTRA,
    ),
    # 5. a 184-byte request once gave a 134 MB reply
    HostileQuery(
        "tiny-sample-period",
        _json(request(options={"sample_period": 2e-5})),
        JSON,
        "INVALID_INPUT",
        _below("$.options.sample_period"),
    ),
    # 6. duplicate keys were accepted, the last one winning
    HostileQuery(
        "duplicate-start-json",
        b'{"start": ' + _START + b', "start": ' + _GOAL + b', "goal": ' + _GOAL + b"}",
        JSON,
        "INVALID_INPUT",
        "invalid plan request: key `start` given twice - at `$`",
    ),
    HostileQuery(
        "duplicate-start-msgpack",
        b"\x83\xa5start"
        + _msgpack(SAMPLE_START)
        + b"\xa5start"
        + _msgpack(SAMPLE_GOAL)
        + b"\xa4goal"
        + _msgpack(SAMPLE_GOAL),
        MSGPACK,
        "INVALID_INPUT",
        "invalid plan request: key `start` given twice - at `$`",
    ),
    HostileQuery(
        "duplicate-option-json",
        b'{"start": '
        + _START
        + b', "goal": '
        + _GOAL
        + b', "options": {"velocity_scale": 0.5, "velocity_scale": 1.0}}',
        JSON,
        "INVALID_INPUT",
        "invalid plan request: key `velocity_scale` given twice - at `$.options`",
    ),
    # 7. control characters of a field name were echoed raw
    HostileQuery(
        "escape-in-a-field-name",
        _json(request(**{"\x1b[31mred\x1b[0m": 1})),
        JSON,
        "INVALID_INPUT",
        "invalid plan request: Object contains unknown field `\\x1b[31mred\\x1b[0m`",
    ),
    HostileQuery(
        "bidi-override-in-a-field-name",
        _msgpack(request(**{"a\u202eb\r\n": 1})),
        MSGPACK,
        "INVALID_INPUT",
        "invalid plan request: Object contains unknown field `a\\u202eb\\x0d\\x0a`",
    ),
    # 8. pose goals (issue 19): a non-unit or NaN quaternion, a pose with a joint goal, one arm
    HostileQuery(
        "non-unit-quaternion",
        _json(pose_request([0.0, 0.0, 0.0, 2.0])),
        JSON,
        "INVALID_INPUT",
        "goal_poses[1].orientation must be a unit quaternion [x, y, z, w] (norm within 1e-06 of "
        "1), got norm 2",
    ),
    HostileQuery(
        "nan-quaternion",
        _msgpack(pose_request([0.0, 0.0, 0.0, math.nan])),
        MSGPACK,
        "INVALID_INPUT",
        "invalid plan request: Expected `float` >= -1000000000000.0 - at "
        "`$.goal_poses[1].orientation[3]`",
    ),
    HostileQuery(
        "pose-with-a-joint-goal",
        _json({**pose_request(SAMPLE_QUATERNION), "goal": list(SAMPLE_GOAL)}),
        JSON,
        "INVALID_INPUT",
        "invalid plan request: give exactly one of `goal` (14 joints) and `goal_poses` (one pose "
        "per arm), not both - at `$.goal_poses`",
    ),
    HostileQuery(
        "one-pose-for-two-arms",
        _json({**pose_request(SAMPLE_QUATERNION), "goal_poses": [SAMPLE_POSE]}),
        JSON,
        "INVALID_INPUT",
        "invalid plan request: Expected `array` of length >= 2 - at `$.goal_poses`",
    ),
]
"""The reported inputs, each with the answer it must get."""


# --- the fuzzer -------------------------------------------------------------------------------

_ODD_NUMBERS = [
    0.0,
    -0.0,
    5e-324,
    -5e-324,
    1e-310,
    2.2250738585072014e-308,
    1e-300,
    1e300,
    1.7976931348623157e308,
    math.inf,
    -math.inf,
    math.nan,
    100.0,
    100.00000000000001,
    -100.0,
    1e-3,
    0.000999,
    2e-5,
    1.0,
    1.0000000000000002,
    3.0,
    2**53,
    2**64,
    -(2**63),
    10**30,
]
_ODD_TEXT = ["", "\x1b[2J", "\x00", "\u202e", "\ud7ff", "x" * 300, "é" * 40, "\r\n", "$.start"]
_ENCODINGS = [
    JSON,
    MSGPACK,
    None,
    "zenoh/bytes",
    "text/plain",
    "application/cbor",
    "application/json;schema=x",
    "APPLICATION/MSGPACK",
]
_FIELDS = ["id", "start", "goal", "options", "schema_version", "goal_poses"]
_OPTIONS = ["safety_distance", "velocity_scale", "acceleration_scale", "sample_period"]


def _odd_value(rng: random.Random, depth: int = 0) -> object:
    kind = rng.randrange(8 if depth < 3 else 4)
    if kind == 0:
        return rng.choice(_ODD_NUMBERS)
    if kind == 1:
        return rng.choice(_ODD_TEXT)
    if kind == 2:
        return rng.choice([None, True, False, rng.randrange(-5, 5)])
    if kind == 3:
        return rng.uniform(-200, 200)
    if kind in (4, 5):
        return [_odd_value(rng, depth + 1) for _ in range(rng.choice([0, 1, 13, 14, 15]))]
    return {
        rng.choice(_FIELDS + _OPTIONS + _ODD_TEXT): _odd_value(rng, depth + 1)
        for _ in range(rng.randrange(4))
    }


def _changed_request(rng: random.Random) -> dict[str, object]:
    """A request with one field, joint or option set to an odd value."""
    fields = request(id=f"fuzz-{rng.randrange(10**6)}")
    choice = rng.randrange(5)
    if choice == 0:
        fields[rng.choice(_FIELDS)] = _odd_value(rng)
    elif choice in (1, 2):
        joints = list(fields[rng.choice(["start", "goal"])])  # type: ignore[call-overload]
        joints[rng.randrange(14)] = rng.choice(_ODD_NUMBERS)
        fields[rng.choice(["start", "goal"])] = joints
    elif choice == 3:
        fields["options"] = {rng.choice(_OPTIONS): rng.choice(_ODD_NUMBERS)}
    else:
        fields[rng.choice([*_ODD_TEXT, "speed"])] = _odd_value(rng)
    return fields


def _encode(rng: random.Random, value: object, encoding: str) -> bytes:
    try:
        return _json(value) if encoding == JSON else _msgpack(value)
    except (TypeError, ValueError, OverflowError):
        return _json(request()) if encoding == JSON else _msgpack(request())


def _mutated(rng: random.Random, data: bytes) -> bytes:
    """``data`` with a few bytes flipped, inserted, deleted, or cut short."""
    buffer = bytearray(data)
    for _ in range(rng.randrange(1, 4)):
        if not buffer:
            break
        at = rng.randrange(len(buffer))
        action = rng.randrange(4)
        if action == 0:
            buffer[at] = rng.randrange(256)
        elif action == 1:
            buffer.insert(at, rng.randrange(256))
        elif action == 2:
            del buffer[at]
        else:
            del buffer[at:]
    return bytes(buffer)


def _duplicated(rng: random.Random, encoding: str) -> bytes:
    key = rng.choice(["start", "goal", "id"])
    value = {"start": SAMPLE_GOAL, "goal": SAMPLE_START, "id": "twice"}[key]
    if encoding == JSON:
        return (
            b'{"start": '
            + _START
            + b', "goal": '
            + _GOAL
            + b', "'
            + key.encode()
            + b'": '
            + _json(value)
            + b"}"
        )
    return (
        b"\x83\xa5start"
        + _msgpack(SAMPLE_START)
        + b"\xa4goal"
        + _msgpack(SAMPLE_GOAL)
        + _msgpack(key)
        + _msgpack(value)
    )


def _nested(rng: random.Random, encoding: str) -> bytes:
    depth = rng.choice([10, 500, 989, 990, 991, 1000, 5000])
    if encoding == JSON:
        inner = b"[" * depth + b"]" * depth
        return inner if rng.random() < 0.5 else b'{"goal": ' + inner + b"}"
    inner = b"\x91" * depth + b"\x90"
    return inner if rng.random() < 0.5 else b"\x81\xa4goal" + inner


def _raw_float(rng: random.Random) -> bytes:
    """A MessagePack request whose joint is an arbitrary float64 bit pattern (NaN payloads,
    subnormals, infinities)."""
    bits = struct.pack(">Q", rng.getrandbits(64))
    joints = b"\xdc\x00\x0e" + (b"\xcb" + bits) + b"\x00" * 13
    return b"\x82\xa5start" + joints + b"\xa4goal" + _msgpack(SAMPLE_GOAL)


def fuzz_queries(seed: int, count: int) -> Iterator[tuple[bytes, str | None]]:
    """``count`` hostile plan queries ``(payload, declared encoding)`` drawn from ``seed``:
    random mutations of valid requests, odd values in every field, duplicate keys, deep
    nesting, raw float64 patterns, random bytes, and odd declared encodings."""
    rng = random.Random(seed)
    for _ in range(count):
        encoding = rng.choice([JSON, MSGPACK])
        kind = rng.randrange(10)
        if kind <= 2:
            payload = _mutated(rng, _encode(rng, request(id="m"), encoding))
        elif kind <= 4:
            payload = _encode(rng, _changed_request(rng), encoding)
        elif kind == 5:
            payload = _duplicated(rng, encoding)
        elif kind == 6:
            payload = _nested(rng, encoding)
        elif kind == 7:
            payload, encoding = _raw_float(rng), MSGPACK
        else:
            payload = rng.randbytes(rng.randrange(64))
        declared = encoding if rng.random() < 0.8 else rng.choice(_ENCODINGS)
        yield payload, declared


# --- degenerate options -------------------------------------------------------------------------

COLUMNS = 0.7 - 2 * 0.150
"""m: a fixed gap of the default model (dual-iiwa14): between its two base columns (0.7 m apart,
radius 0.150 m), which no joint changes."""
SHOULDERS = 0.7 - 2 * 0.132
"""m: the gap of the two upper arms (radius 0.132 m) where they meet their shoulders, 0.7 m
apart: a gap of moving links at fixed points."""
FIXED_DISTANCES = (COLUMNS, 0.7 - 0.150 - 0.132, SHOULDERS)
"""The default model's inter-arm gaps at points that no joint moves."""
MAX_TIMEOUT = 600.0
"""s: the largest ``options.timeout``."""


@dataclass(frozen=True)
class DegenerateQuery:
    """A legal request at the edges of the options, and the code it must get (``None``: a
    plan); ``codes``, when given, are the codes it may get instead (a clock decides)."""

    name: str
    options: dict[str, object]
    code: str | None
    codes: frozenset[str | None] = frozenset()

    def allowed(self) -> frozenset[str | None]:
        """Every answer the query may get."""
        return self.codes | {self.code}


_SLOWEST = {"velocity_scale": 1e-3, "acceleration_scale": 1e-3}
_STOPPED = frozenset({"DEADLINE_EXCEEDED"})
"""A query with a short ``timeout`` is stopped by its deadline, or refused by the service
before it plans once the caller has given up."""

DEGENERATE: list[DegenerateQuery] = [
    # the hardening report's 24 GB request: a safety distance equal to a fixed distance (in the
    # collision world a safety gap applies to every kind of pair, and the columns' 0.4 m is more
    # than the outward motion's arms keep from the table and from themselves: refused at once)
    DegenerateQuery(
        "columns-direct-slow",
        {
            "safety_distance": COLUMNS,
            "strategy": "direct",
            "velocity_scale": 0.01,
            "acceleration_scale": 0.01,
        },
        "IN_COLLISION",
    ),
    DegenerateQuery(
        "columns-direct", {"safety_distance": COLUMNS, "strategy": "direct"}, "IN_COLLISION"
    ),
    DegenerateQuery(
        "columns-paper", {"safety_distance": COLUMNS, "strategy": "paper"}, "IN_COLLISION"
    ),
    DegenerateQuery(
        "columns-paper-strategy",
        {"safety_distance": COLUMNS, "strategy": "paper_strategy"},
        "IN_COLLISION",
    ),
    DegenerateQuery(
        "columns-coordinated",
        {"safety_distance": COLUMNS, "strategy": "coordinated"},
        "IN_COLLISION",
    ),
    DegenerateQuery(
        "columns-fallback-tiny-budget",
        {"safety_distance": COLUMNS, "strategy": "fallback", "budget": 1e-9},
        "IN_COLLISION",
    ),
    DegenerateQuery(
        "columns-auto-slowest-tiny-budget",
        {"safety_distance": COLUMNS, "budget": 1e-9, **_SLOWEST},
        "IN_COLLISION",
    ),
    DegenerateQuery(
        "columns-fallback-largest-budget-stopped",
        {"safety_distance": COLUMNS, "strategy": "fallback", "budget": 60.0, "timeout": 0.5},
        "IN_COLLISION",
        _STOPPED,
    ),
    DegenerateQuery(
        "just-below-columns",
        {"safety_distance": COLUMNS - 1e-7, "strategy": "direct"},
        "IN_COLLISION",
    ),
    DegenerateQuery(
        "far-below-columns",
        {"safety_distance": COLUMNS - 1e-12, "strategy": "paper_strategy"},
        "IN_COLLISION",
    ),
    DegenerateQuery("just-above-columns", {"safety_distance": COLUMNS + 1e-7}, "IN_COLLISION"),
    DegenerateQuery("zero-safety", {"safety_distance": 0.0}, None),
    DegenerateQuery("largest-safety", {"safety_distance": 1e6}, "IN_COLLISION"),
    # scales, sample periods and budgets at their bounds
    DegenerateQuery("slowest-direct", {"strategy": "direct", **_SLOWEST}, "REPLY_TOO_LARGE"),
    DegenerateQuery("slowest-finest", {"sample_period": 1e-3, **_SLOWEST}, "WORK_LIMIT"),
    DegenerateQuery(
        "slowest-paper-strategy", {"strategy": "paper_strategy", **_SLOWEST}, "WORK_LIMIT"
    ),
    DegenerateQuery("slowest-velocity", {"velocity_scale": 1e-3}, "REPLY_TOO_LARGE"),
    DegenerateQuery("finest-period", {"sample_period": 1e-3}, None),
    DegenerateQuery("coarsest-period", {"sample_period": 1.0}, None),
    DegenerateQuery("tiny-budget", {"budget": 1e-9}, None),
    DegenerateQuery("largest-budget", {"budget": 60.0}, None),
    DegenerateQuery(
        "tiny-budget-fallback", {"budget": 1e-9, "strategy": "fallback"}, "NO_COLLISION_FREE_PATH"
    ),
    DegenerateQuery("largest-timeout", {"timeout": MAX_TIMEOUT}, None),
    DegenerateQuery("tiny-timeout", {"timeout": 1e-9}, "DEADLINE_EXCEEDED", _STOPPED),
    # all at once
    DegenerateQuery(
        "columns-slowest-finest-tiny-budget",
        {"safety_distance": COLUMNS, "sample_period": 1e-3, "budget": 1e-9, **_SLOWEST},
        "WORK_LIMIT",
    ),
    DegenerateQuery(
        "zero-safety-slowest-coarsest-largest-budget",
        {"safety_distance": 0.0, "sample_period": 1.0, "budget": 60.0, **_SLOWEST},
        None,
    ),
]
"""The degenerate class: legal options at their bounds and safety distances equal to fixed
distances of the model, each with the code it must get (the default model, the sample
request)."""

THIN_DEGENERATE: list[DegenerateQuery] = [
    # a safety gap at the columns' gap, which the shoulders keep too: no motion that moves the
    # upper arms can be verified there, refused before any candidate (the fallback once searched
    # for its whole budget)
    DegenerateQuery("thin-columns", {"safety_distance": THIN_COLUMNS}, "WORK_LIMIT"),
    DegenerateQuery(
        "thin-columns-fallback-largest-budget",
        {"safety_distance": THIN_COLUMNS, "strategy": "fallback", "budget": 60.0},
        "WORK_LIMIT",
    ),
    DegenerateQuery(
        "thin-just-below-columns", {"safety_distance": THIN_COLUMNS - 1e-7}, "WORK_LIMIT"
    ),
    DegenerateQuery(
        "thin-just-below-columns-slowest",
        {"safety_distance": THIN_COLUMNS - 1e-7, **_SLOWEST},
        "WORK_LIMIT",
    ),
    # above that margin, one the straight line's check cannot resolve: its check runs out of
    # work at the upper arms' fixed gap, after which auto runs no fallback (every candidate
    # once ran to its own bound, 3-6 s)
    DegenerateQuery(
        "thin-window-below-columns", {"safety_distance": THIN_COLUMNS - 1e-5}, "WORK_LIMIT"
    ),
    DegenerateQuery("thin-below-columns", {"safety_distance": THIN_COLUMNS - 1e-4}, None),
    DegenerateQuery(
        "thin-just-above-columns", {"safety_distance": THIN_COLUMNS + 1e-7}, "IN_COLLISION"
    ),
]
"""The degenerate class on dual-iiwa14's thin arms alone (``tests/thin_arms.py``), whose least
gap between the arms is their fixed columns' gap: each with the code it must get (the sample
request)."""

_DEGENERATE_VALUES: dict[str, list[object]] = {
    "safety_distance": [0.0, *FIXED_DISTANCES, COLUMNS - 1e-9, COLUMNS + 1e-9, 1e6],
    "velocity_scale": [1e-3, 1.0],
    "acceleration_scale": [1e-3, 1.0],
    "sample_period": [1e-3, 1.0],
    "budget": [1e-9, 60.0],
    "strategy": ["auto", "direct", "coordinated", "paper", "paper_strategy", "fallback"],
}


def degenerate_queries(seed: int, count: int, timeout: float) -> Iterator[dict[str, object]]:
    """``count`` requests (the sample request) whose options are drawn from ``seed`` among the
    degenerate values, a few at once, each with ``options.timeout`` = ``timeout`` s (a budget
    of 60 s on a safety distance no search keeps would otherwise search for a minute)."""
    rng = random.Random(seed)
    for k in range(count):
        names = rng.sample(sorted(_DEGENERATE_VALUES), rng.randrange(1, 5))
        options = {name: rng.choice(_DEGENERATE_VALUES[name]) for name in names}
        yield degenerate_request(id=f"degenerate-{k}", options={**options, "timeout": timeout})


# --- the world's fields (contract version 2): obstacles and held objects ------------------------
#
# Separate from REPORTED and fuzz_queries: these need the version 2 planner and contract, and are
# run by tests/service/test_world_hostile_queries.py.


@dataclass(frozen=True)
class WorldQuery:
    """A plan query with a malformed world field: it must get ``INVALID_INPUT`` with a message
    naming ``path`` (as `` `path` `` when ``exact``, else a path that starts with it, such as
    the ``type`` inside a refused shape)."""

    name: str
    payload: bytes
    declared: str
    path: str
    exact: bool = True


def sphere(name: str = "ball", center: object = (0.5, 0.0, 2.0), radius: object = 0.1) -> dict:
    """A sphere obstacle (by default well above both arms)."""
    return {"type": "sphere", "name": name, "center": list(center), "radius": radius}  # type: ignore[call-overload]


def box(name: str = "crate", **fields: object) -> dict:
    """A box obstacle above both arms, with ``fields`` set."""
    shape = {"type": "box", "name": name, "center": [0.5, 0.0, 2.0], "half_sizes": [0.1, 0.1, 0.1]}
    return {**shape, **fields}


def with_obstacles(*shapes: object, **fields: object) -> dict[str, object]:
    return request(schema_version=2, obstacles=list(shapes), **fields)


def with_held(first: list, second: list) -> dict[str, object]:
    return request(schema_version=2, held=[first, second])


def _both(name: str, value: dict[str, object], path: str, exact: bool = True) -> list[WorldQuery]:
    """The query in JSON and in MessagePack."""
    return [
        WorldQuery(f"{name}-json", _json(value), JSON, path, exact),
        WorldQuery(f"{name}-msgpack", _msgpack(value), MSGPACK, path, exact),
    ]


_PLANE = {"type": "plane", "name": "floor", "point": [0, 0, 0], "normal": [0, 0, 1]}
_CUP = {"type": "sphere", "name": "cup", "center": [0, 0, 0.1], "radius": 0.04}

WORLD_MALFORMED: list[WorldQuery] = [
    *_both("negative-radius", with_obstacles(sphere(radius=-0.1)), "$.obstacles[0].radius"),
    *_both("zero-radius", with_obstacles(sphere(radius=0.0)), "$.obstacles[0].radius"),
    *_both("huge-radius", with_obstacles(sphere(radius=2e4)), "$.obstacles[0].radius"),
    *_both(
        "zero-half-size",
        with_obstacles(box(half_sizes=[0.1, 0.0, 0.1])),
        "$.obstacles[0].half_sizes[1]",
    ),
    *_both(
        "negative-half-size",
        with_obstacles(box(half_sizes=[-0.1, 0.1, 0.1])),
        "$.obstacles[0].half_sizes[0]",
    ),
    *_both(
        "capsule-negative-radius",
        with_obstacles(
            {"type": "capsule", "name": "bar", "a": [0, 0, 2], "b": [1, 0, 2], "radius": -1}
        ),
        "$.obstacles[0].radius",
    ),
    # NaN and infinities: MessagePack carries them (JSON has no literal for them)
    WorldQuery(
        "nan-centre-msgpack",
        _msgpack(with_obstacles(sphere(center=(0.5, 0.0, math.nan)))),
        MSGPACK,
        "$.obstacles[0].center[2]",
    ),
    WorldQuery(
        "nan-radius-msgpack",
        _msgpack(with_obstacles(sphere(radius=math.nan))),
        MSGPACK,
        "$.obstacles[0].radius",
    ),
    WorldQuery(
        "inf-capsule-end-msgpack",
        _msgpack(
            with_obstacles(
                {
                    "type": "capsule",
                    "name": "bar",
                    "a": [math.inf, 0, 2],
                    "b": [1, 0, 2],
                    "radius": 0.1,
                }
            )
        ),
        MSGPACK,
        "$.obstacles[0].a[0]",
    ),
    WorldQuery(
        "nan-held-half-size-msgpack",
        _msgpack(
            with_held([box("tray", center=[0, 0, 0.1], half_sizes=[0.1, math.nan, 0.01])], [])
        ),
        MSGPACK,
        "$.held[0][0].half_sizes[1]",
    ),
    *_both(
        "coordinate-beyond-bound",
        with_obstacles(sphere(center=(2e6, 0, 0))),
        "$.obstacles[0].center[0]",
    ),
    *_both(
        "unknown-type",
        with_obstacles({"type": "cone", "name": "c", "radius": 1}),
        "$.obstacles[0]",
        False,
    ),
    *_both(
        "missing-type",
        with_obstacles({"name": "c", "center": [0, 0, 2], "radius": 1}),
        "$.obstacles[0]",
    ),
    *_both(
        "missing-radius",
        with_obstacles({"type": "sphere", "name": "c", "center": [0, 0, 2]}),
        "$.obstacles[0]",
    ),
    *_both(
        "missing-name",
        with_obstacles({"type": "sphere", "center": [0, 0, 2], "radius": 1}),
        "$.obstacles[0]",
    ),
    *_both("unknown-shape-field", with_obstacles({**sphere(), "colour": "red"}), "$.obstacles[0]"),
    *_both("short-centre", with_obstacles(sphere(center=(0.5, 0.0))), "$.obstacles[0].center"),
    *_both(
        "long-half-sizes",
        with_obstacles(box(half_sizes=[0.1, 0.1, 0.1, 0.1])),
        "$.obstacles[0].half_sizes",
    ),
    *_both("short-rpy", with_obstacles(box(rpy=[0.0, 0.0])), "$.obstacles[0].rpy"),
    *_both("text-radius", with_obstacles(sphere(radius="0.1")), "$.obstacles[0].radius"),
    *_both("zero-normal", with_obstacles({**_PLANE, "normal": [0, 0, 0]}), "$.obstacles[0].normal"),
    *_both(
        "tiny-normal", with_obstacles({**_PLANE, "normal": [0, 0, 1e-12]}), "$.obstacles[0].normal"
    ),
    *_both("empty-name", with_obstacles(sphere(name="")), "$.obstacles[0].name"),
    *_both("long-name", with_obstacles(sphere(name="n" * 65)), "$.obstacles[0].name"),
    *_both("spaced-name", with_obstacles(sphere(name="a ball")), "$.obstacles[0].name"),
    *_both("escape-in-name", with_obstacles(sphere(name="\x1b[2J")), "$.obstacles[0].name"),
    *_both(
        "too-many-shapes",
        with_obstacles(*(sphere(f"s{k}") for k in range(257))),
        "$.obstacles",
    ),
    *_both("duplicate-names", with_obstacles(sphere("twin"), box("twin")), "$.obstacles[1]", False),
    *_both("obstacles-not-a-list", request(schema_version=2, obstacles=sphere()), "$.obstacles"),
    *_both("shape-not-an-object", with_obstacles(0.5), "$.obstacles[0]"),
    *_both("plane-in-held", with_held([_PLANE], []), "$.held[0][0]", False),
    *_both("held-for-three-arms", request(schema_version=2, held=[[], [], []]), "$.held"),
    *_both("held-for-one-arm", request(schema_version=2, held=[[_CUP]]), "$.held"),
    *_both(
        "too-many-held", with_held([], [{**_CUP, "name": f"c{k}"} for k in range(9)]), "$.held[1]"
    ),
    *_both("duplicate-held-names", with_held([_CUP, _CUP], []), "$.held[0][1]", False),
    *_both(
        "held-negative-radius", with_held([{**_CUP, "radius": -0.04}], []), "$.held[0][0].radius"
    ),
    *_both(
        "negative-safety-distance",
        request(schema_version=2, options={"safety_distance": -0.01}),
        "$.options.safety_distance",
    ),
    *_both("version-1-request", request(schema_version=1), "$.schema_version"),
    *_both(
        "version-1-with-obstacles",
        request(schema_version=1, obstacles=[sphere()]),
        "$.schema_version",
    ),
]
"""Malformed world fields, each refused with ``INVALID_INPUT`` naming its field path."""


def _odd_shape(rng: random.Random) -> object:
    """A shape with one field missing, retyped or set to an odd value, or an odd value."""
    shape = rng.choice(
        [
            sphere(f"s{rng.randrange(99)}"),
            box(f"b{rng.randrange(99)}", rpy=[0.0, 0.0, 0.5]),
            {"type": "capsule", "name": "bar", "a": [0, 0, 2], "b": [1, 0, 2], "radius": 0.1},
            dict(_PLANE),
        ]
    )
    action = rng.randrange(4)
    key = rng.choice(sorted(shape))
    if action == 0:
        del shape[key]
    elif action == 1:
        shape[key] = _odd_value(rng)
    elif action == 2 and isinstance(shape[key], list):
        shape[key] = [rng.choice(_ODD_NUMBERS) if rng.random() < 0.5 else v for v in shape[key]]
    else:
        return _odd_value(rng) if rng.random() < 0.3 else shape
    return shape


def fuzz_world_queries(seed: int, count: int) -> Iterator[tuple[bytes, str]]:
    """``count`` plan queries ``(payload, encoding)`` whose ``obstacles`` and ``held`` hold odd
    shapes (fields missing, odd numbers, odd types and names, planes in the hand, too many)."""
    rng = random.Random(seed)
    for _ in range(count):
        encoding = rng.choice([JSON, MSGPACK])
        obstacles = [_odd_shape(rng) for _ in range(rng.choice([0, 1, 2, 5, 257]))]
        fields: dict[str, object] = {"schema_version": 2, "obstacles": obstacles}
        if rng.random() < 0.4:
            fields["held"] = [
                [_odd_shape(rng) for _ in range(rng.choice([0, 1, 9]))]
                for _ in range(rng.choice([1, 2, 2, 3]))
            ]
        yield (
            _encode(rng, request(id=f"world-{rng.randrange(10**6)}", **fields), encoding),
            encoding,
        )
