"""The bytes the SDK sends for a plan with obstacles and held objects, as a queryable receives
them through a real Zenoh session on loopback.

A small echo queryable on ``twinarm/plan`` (no planner, no service) keeps each query's payload
and encoding and answers with an error reply, so that ``plan`` returns at once. The expected
objects below are written from the contract (version 2's shapes), not from the SDK's code.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterator
from typing import Any

import msgspec
import numpy as np
import pytest
from echo_queryable import ECHO_CODE, Echo, echo_on
from twinarm.clients import Box, Capsule, Plane, PlannerClient, PlannerError, Sphere
from twinarm.clients._client import SDK_SCHEMA_VERSION

pytestmark = pytest.mark.network

START = [0.1 * k for k in range(14)]
GOAL = [-0.05 * k for k in range(14)]


@pytest.fixture
def echo(endpoint: str) -> Iterator[Echo]:
    with echo_on(endpoint) as echo:
        yield echo


def sent(client: PlannerClient, echo: Echo, **arguments: Any) -> dict[str, Any]:
    """The request ``client.plan(START, GOAL, **arguments)`` sends, decoded."""
    with pytest.raises(PlannerError) as error:
        client.plan(START, GOAL, **arguments)
    assert error.value.code == ECHO_CODE
    payload, encoding = echo.last()
    assert encoding == client.encoding
    if client.encoding == "application/json":
        return json.loads(payload)
    return msgspec.msgpack.decode(payload)


@pytest.mark.parametrize("encoding", ["application/json", "application/msgpack"])
def test_obstacles_and_held_objects_go_as_the_contracts_shapes(
    echo: Echo, client_factory: Any, encoding: str
) -> None:
    client = client_factory(encoding=encoding)
    request = sent(
        client,
        echo,
        id="boxed",
        safety_distance=0.0,
        obstacles=[
            Box("crate", center=np.array([0.5, 0.0, 0.2]), half_sizes=(0.1, 0.2, 0.05)),
            Box("tilted", [0.4, 0.1, 0.3], [0.05, 0.05, 0.05], rpy=[0.0, 0.0, math.pi / 4]),
            Sphere("ball", center=[0.6, -0.2, 0.5], radius=np.float64(0.07)),
            Capsule("bar", a=[0.3, -0.5, 0.4], b=[0.3, 0.5, 0.4], radius=0.02),
            Plane("wall", point=[1.2, 0.0, 0.0], normal=[-1.0, 0.0, 0.0]),
            {"type": "sphere", "name": "raw", "center": np.array([1.0, 2.0, 3.0]), "radius": 4},
        ],
        held=[[Sphere("cup", [0.0, 0.0, 0.12], 0.04)], []],
    )
    assert request == {
        "schema_version": 2,
        "id": "boxed",
        "start": START,
        "goal": GOAL,
        "options": {"safety_distance": 0.0},
        "obstacles": [
            {
                "type": "box",
                "name": "crate",
                "center": [0.5, 0.0, 0.2],
                "half_sizes": [0.1, 0.2, 0.05],
                "rpy": [0.0, 0.0, 0.0],
            },
            {
                "type": "box",
                "name": "tilted",
                "center": [0.4, 0.1, 0.3],
                "half_sizes": [0.05, 0.05, 0.05],
                "rpy": [0.0, 0.0, math.pi / 4],
            },
            {"type": "sphere", "name": "ball", "center": [0.6, -0.2, 0.5], "radius": 0.07},
            {
                "type": "capsule",
                "name": "bar",
                "a": [0.3, -0.5, 0.4],
                "b": [0.3, 0.5, 0.4],
                "radius": 0.02,
            },
            {"type": "plane", "name": "wall", "point": [1.2, 0.0, 0.0], "normal": [-1.0, 0.0, 0.0]},
            {"type": "sphere", "name": "raw", "center": [1.0, 2.0, 3.0], "radius": 4},
        ],
        "held": [
            [{"type": "sphere", "name": "cup", "center": [0.0, 0.0, 0.12], "radius": 0.04}],
            [],
        ],
    }


def test_a_plan_without_a_world_sends_neither_field(echo: Echo, client_factory: Any) -> None:
    request = sent(client_factory(encoding="application/json"), echo)
    assert request == {"schema_version": 2, "start": START, "goal": GOAL}
    assert SDK_SCHEMA_VERSION == 2


def test_an_empty_obstacle_list_is_sent_as_given(echo: Echo, client_factory: Any) -> None:
    request = sent(client_factory(encoding="application/json"), echo, obstacles=[])
    assert request["obstacles"] == []


def test_malformed_values_are_left_to_the_service(echo: Echo, client_factory: Any) -> None:
    """The SDK does not judge sizes or counts: the service answers with the field path."""
    request = sent(
        client_factory(encoding="application/msgpack"),
        echo,
        obstacles=[Sphere("bad", [0.0, 0.0], -1.0)],
        held=[[], [], []],
    )
    assert request["obstacles"] == [
        {"type": "sphere", "name": "bad", "center": [0.0, 0.0], "radius": -1.0}
    ]
    assert request["held"] == [[], [], []]


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        (
            {"obstacles": [[0.0, 0.0, 0.0]]},
            "obstacles[0]: expected a Sphere, Capsule, Box or Plane, or a mapping with a "
            "'type', got list",
        ),
        (
            {"obstacles": Sphere("s", [0, 0, 0], 1)},
            "obstacles: expected a sequence of shapes, got Sphere",
        ),
        (
            {"held": [[], ["cup"]]},
            "held[1][0]: expected a Sphere, Capsule, Box or Plane, or a mapping "
            "with a 'type', got str",
        ),
        ({"held": {"left": []}}, "held: expected one sequence of shapes per arm, got dict"),
    ],
)
def test_what_cannot_be_a_shape_is_refused_before_sending(
    echo: Echo, client_factory: Any, arguments: dict[str, Any], message: str
) -> None:
    client = client_factory(encoding="application/json")
    with pytest.raises(TypeError) as error:
        client.plan(START, GOAL, **arguments)
    assert str(error.value) == message
    assert echo.received == []
