"""A plan request's obstacles and held objects in the pictures of its plan: decoded from either
encoding, and drawn in the scene the service logs (a real service on loopback)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import msgspec
import pytest
from sample_requests import SAMPLE_GOAL, SAMPLE_START
from twinarm.log._scene import scene_messages
from twinarm.log.reader import read_log
from twinarm.schemas._codec import ENCODINGS, JSON
from twinarm.service._scenery import request_scenery

BALL = {"type": "sphere", "name": "ball", "center": [2.5, 2.5, 0.5], "radius": 0.1}
"""An obstacle of the request, far from both arms (m)."""
CUP = {"type": "sphere", "name": "cup", "center": [0.0, 0.0, 0.3], "radius": 0.04}
"""An object the first arm holds, in its flange frame (m)."""


@pytest.mark.parametrize("encoding", ENCODINGS)
def test_a_requests_obstacles_and_held_objects_decode_from_either_encoding(
    encoding: str,
) -> None:
    module = msgspec.json if encoding == JSON else msgspec.msgpack
    request = {"start": SAMPLE_START, "goal": SAMPLE_GOAL, "obstacles": [BALL]}
    scenery = request_scenery(module.encode(request | {"held": [[], [CUP]]}), encoding)
    assert (scenery.obstacles, scenery.held) == ([BALL], [[], [CUP]])
    bare = request_scenery(module.encode({"start": SAMPLE_START}), encoding)
    assert (bare.obstacles, bare.held) == ([], [[], []])
    with pytest.raises(ValueError):
        request_scenery(module.encode({"obstacles": 3}), encoding)


@pytest.mark.parametrize("encoding", ENCODINGS)
def test_the_logged_scene_draws_the_requests_obstacles_and_held_objects(
    encoding: str, start_service: Any, client_factory: Any, tmp_path: Path
) -> None:
    service = start_service(scene=True, log_dir=tmp_path / "logs")
    client = client_factory(encoding=encoding)
    plan = client.plan(SAMPLE_START, SAMPLE_GOAL, obstacles=[BALL], held=[[CUP], []])
    service.stop()
    contents = read_log(service.log_paths[0])
    scenes = [json.loads(m.data) for c, m in contents.messages if c.topic == "scene"]
    left, right, world = scenes[0]["entities"]
    assert (left["id"], right["id"], world["id"]) == ("left", "right", "world")
    (ball,) = world["spheres"]  # besides the preset's table, a cube
    assert [ball["pose"]["position"][k] for k in "xyz"] == BALL["center"]
    assert [ball["size"][k] for k in "xyz"] == [2 * BALL["radius"]] * 3
    cup = {k: 2 * CUP["radius"] for k in "xyz"}
    assert [s["size"] for s in left["spheres"]].count(cup) == 1
    assert cup not in [s["size"] for s in right["spheres"]]
    drawn = scene_messages(
        service.model, plan.time_from_start, plan.positions, 0, obstacles=[BALL], held=[[CUP], []]
    )
    assert [unstamped(scene) for scene in scenes] == [
        unstamped(json.loads(message)) for _, message in drawn
    ]


def unstamped(scene: dict[str, Any]) -> dict[str, Any]:
    """A ``foxglove.SceneUpdate`` without its entities' timestamps (stamped when sent)."""
    entities = [{k: v for k, v in e.items() if k != "timestamp"} for e in scene["entities"]]
    return {**scene, "entities": entities}
