"""The foxglove.SceneUpdate channel: messages against Foxglove's documented structure, geometry
(link capsules, tools, held objects, the table, the obstacles) against forward kinematics
written out in the tests, on version 2 documents built in the tests, and a real service run with
``scene`` on.

EXPECTED below is written from Foxglove's message-schema documentation (SceneUpdate,
SceneEntity, SceneEntityDeletion, CylinderPrimitive, SpherePrimitive, CubePrimitive, Pose,
Vector3, Quaternion, Color, KeyValuePair; JSON encoding: time and duration as {sec, nsec}), not
from the code.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import jsonschema
import numpy as np
import pytest
from picture_documents import GRIPPER, dual_arm_document, frames, in_frame
from twinarm.evaluation import baseline
from twinarm.log import _scene as scene
from twinarm.log.reader import read_log
from twinarm.planner import preset

NUMBER = float
VECTOR3 = {"x": NUMBER, "y": NUMBER, "z": NUMBER}
QUATERNION = {"x": NUMBER, "y": NUMBER, "z": NUMBER, "w": NUMBER}
POSE = {"position": VECTOR3, "orientation": QUATERNION}
COLOR = {"r": NUMBER, "g": NUMBER, "b": NUMBER, "a": NUMBER}
TIME = {"sec": int, "nsec": int}
KEY_VALUE = {"key": str, "value": str}
SPHERE = {"pose": POSE, "size": VECTOR3, "color": COLOR}
CUBE = {"pose": POSE, "size": VECTOR3, "color": COLOR}
CYLINDER = {
    "pose": POSE,
    "size": VECTOR3,
    "bottom_scale": NUMBER,
    "top_scale": NUMBER,
    "color": COLOR,
}
ENTITY = {
    "timestamp": TIME,
    "frame_id": str,
    "id": str,
    "lifetime": TIME,
    "frame_locked": bool,
    "metadata": [KEY_VALUE],
    "arrows": [dict],
    "cubes": [CUBE],
    "spheres": [SPHERE],
    "cylinders": [CYLINDER],
    "lines": [dict],
    "triangles": [dict],
    "texts": [dict],
    "models": [dict],
}
DELETION = {"timestamp": TIME, "type": int, "id": str}
EXPECTED = {"deletions": [DELETION], "entities": [ENTITY]}
READY = np.array([-0.4, 0.5, 0.0, -1.9, 0.0, -0.5, 0.0, 0.4, 0.5, 0.0, -1.9, 0.0, -0.5, 0.0])
SCENE_GOAL = READY + np.array([0.6, 0, 0, 0, 0, 0, 0, -0.6, 0, 0, 0, 0, 0, 0])
"""A goal that the default preset plans (both first joints turn 0.6 rad, apart)."""
GEOMETRY = 1e-9
"""Model units: agreement of the scene's geometry with the checker's."""


def conforms(value: Any, expected: Any, where: str = "$") -> list[str]:
    """Every way ``value`` departs from ``expected`` (exact field sets, types, list items)."""
    if isinstance(expected, dict):
        if not isinstance(value, dict):
            return [f"{where}: expected an object"]
        problems = (
            [f"{where}: fields {sorted(set(value) ^ set(expected))} differ"]
            if set(value) != set(expected)
            else []
        )
        for key in set(value) & set(expected):
            problems += conforms(value[key], expected[key], f"{where}.{key}")
        return problems
    if isinstance(expected, list):
        if not isinstance(value, list):
            return [f"{where}: expected an array"]
        return [
            p for i, item in enumerate(value) for p in conforms(item, expected[0], f"{where}[{i}]")
        ]
    if expected is NUMBER:
        ok = isinstance(value, int | float) and not isinstance(value, bool)
    elif expected is int:
        ok = isinstance(value, int) and not isinstance(value, bool)
    else:
        ok = isinstance(value, expected)
    return [] if ok else [f"{where}: expected {expected.__name__}, got {value!r}"]


def matrix(q: dict[str, float]) -> np.ndarray:
    """The rotation (3, 3) of a unit quaternion ``{x, y, z, w}`` (columns: the turned axes)."""
    x, y, z, w = q["x"], q["y"], q["z"], q["w"]
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def position(primitive: dict[str, Any]) -> np.ndarray:
    return np.array([primitive["pose"]["position"][c] for c in "xyz"])


def size(primitive: dict[str, Any]) -> np.ndarray:
    return np.array([primitive["size"][c] for c in "xyz"])


def assert_capsule(
    cylinder: dict[str, Any], ends: list[dict[str, Any]], a: np.ndarray, b: np.ndarray, r: float
) -> None:
    """A cylinder of radius r around a-b and a sphere of radius r at a and at b."""
    assert np.allclose(position(cylinder), (a + b) / 2, atol=GEOMETRY)
    assert cylinder["size"]["z"] == pytest.approx(np.linalg.norm(b - a), abs=GEOMETRY)
    assert cylinder["size"]["x"] == cylinder["size"]["y"] == pytest.approx(2 * r, abs=1e-15)
    axis = matrix(cylinder["pose"]["orientation"])[:, 2]
    assert np.allclose(axis, (b - a) / np.linalg.norm(b - a), atol=1e-9)
    for sphere, p in zip(ends, (a, b), strict=True):
        assert np.allclose(position(sphere), p, atol=GEOMETRY)
        assert np.allclose(size(sphere), 2 * r, atol=1e-15)


@pytest.fixture(scope="module")
def motion() -> baseline.Motion:
    goal = READY.copy()
    goal[0], goal[7] = 0.2, -0.2
    limits = np.full(14, 1.5), np.full(14, 3.0)
    return baseline.straight_line(READY, goal, *limits)


def test_messages_follow_foxglove(motion: baseline.Motion) -> None:
    doc = dual_arm_document(tool=True)
    sent = 1_700_000_000_123_456_789
    messages = scene.scene_messages(doc, motion.time_from_start, motion.positions, sent)
    # One every 50 ms of motion plus the last sample.
    assert len(messages) == int(motion.duration / 0.05 + 1e-9) + 1 + (motion.duration % 0.05 > 1e-9)
    assert messages[0][0] == sent
    assert messages[-1][0] == sent + round(motion.duration * 1e9)
    validator = jsonschema.Draft202012Validator(scene.SCHEMA)
    worlds = []
    for stamp, data in messages:
        update = json.loads(data)
        assert conforms(update, EXPECTED) == []
        validator.validate(update)
        assert [e["id"] for e in update["entities"]] == ["left", "right", "world"]
        for entity in update["entities"]:
            assert entity["timestamp"] == {"sec": stamp // 10**9, "nsec": stamp % 10**9}
            assert entity["frame_id"] == "world"
        worlds.append({**update["entities"][2], "timestamp": None})
    assert all(world == worlds[0] for world in worlds)  # the same world in every message


def test_link_capsules_and_tools_follow_the_chain(motion: baseline.Motion) -> None:
    """The middle message against forward kinematics written out in the test."""
    doc = dual_arm_document(tool=True)
    messages = scene.scene_messages(doc, motion.time_from_start, motion.positions, 0)
    stamp, data = messages[len(messages) // 2]
    k = int(np.argmin(np.abs(motion.time_from_start - stamp / 1e9)))
    for m, entity in enumerate(json.loads(data)["entities"][:2]):
        arm = doc["arms"][m]
        F = frames(arm, motion.positions[k, 7 * m : 7 * m + 7])
        # 4 links and 2 fingers as cylinders, each with two end spheres; the palm as a cube.
        assert (len(entity["cylinders"]), len(entity["spheres"]), len(entity["cubes"])) == (
            6,
            12,
            1,
        )
        for i, link in enumerate(arm["links"]):
            a = in_frame(F[link["start"]["frame"]], link["start"].get("xyz", [0, 0, 0]))
            b = in_frame(F[link["end"]["frame"]], link["end"].get("xyz", [0, 0, 0]))
            assert_capsule(
                entity["cylinders"][i], entity["spheres"][2 * i : 2 * i + 2], a, b, link["radius"]
            )
        flange = F[7]
        for i, finger in enumerate(GRIPPER[1:], start=len(arm["links"])):
            a, b = in_frame(flange, finger["a"]), in_frame(flange, finger["b"])
            assert_capsule(
                entity["cylinders"][i], entity["spheres"][2 * i : 2 * i + 2], a, b, finger["radius"]
            )
        [palm] = entity["cubes"]
        assert np.allclose(position(palm), in_frame(flange, GRIPPER[0]["center"]), atol=GEOMETRY)
        assert np.allclose(matrix(palm["pose"]["orientation"]), flange[:3, :3], atol=1e-9)
        assert np.allclose(size(palm), 2 * np.array(GRIPPER[0]["half_sizes"]), atol=1e-15)


def test_held_objects_move_with_the_flange(motion: baseline.Motion) -> None:
    doc = dual_arm_document()
    cup = {"type": "sphere", "name": "cup", "center": [0.0, 0.02, 0.12], "radius": 0.04}
    crate = {
        "type": "box",
        "name": "crate",
        "center": [0, 0, 0.1],
        "half_sizes": [0.1, 0.05, 0.05],
        "rpy": [0.3, 0, 0],
    }
    [(_, data)] = scene.scene_messages(
        doc, motion.time_from_start[-1:], motion.positions[-1:], 0, held=[[cup], [crate]]
    )
    left, right = json.loads(data)["entities"][:2]
    q = motion.positions[-1]
    left_flange, right_flange = frames(doc["arms"][0], q[:7])[7], frames(doc["arms"][1], q[7:])[7]
    assert len(left["spheres"]) == 8 + 1 and len(right["cubes"]) == 1
    assert np.allclose(
        position(left["spheres"][-1]), in_frame(left_flange, cup["center"]), atol=GEOMETRY
    )
    assert np.allclose(size(left["spheres"][-1]), 0.08, atol=1e-15)
    assert left["spheres"][-1]["color"] == scene.HELD_COLOUR
    [box] = right["cubes"]
    c, s = np.cos(0.3), np.sin(0.3)
    roll = np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    assert np.allclose(matrix(box["pose"]["orientation"]), right_flange[:3, :3] @ roll, atol=1e-9)
    assert np.allclose(position(box), in_frame(right_flange, crate["center"]), atol=GEOMETRY)


def test_the_world_entity_draws_the_table_and_the_obstacles(motion: baseline.Motion) -> None:
    doc = dual_arm_document()
    obstacles = [
        {
            "type": "box",
            "name": "crate",
            "center": [0.6, 0.0, 0.2],
            "half_sizes": [0.1, 0.2, 0.05],
            "rpy": [0.0, 0.0, 0.5],
        },
        {"type": "sphere", "name": "ball", "center": [0.5, 0.3, 0.6], "radius": 0.07},
        {
            "type": "capsule",
            "name": "bar",
            "a": [0.4, -0.5, 0.4],
            "b": [0.4, 0.5, 0.4],
            "radius": 0.02,
        },
        {"type": "plane", "name": "wall", "point": [1.2, 0.0, 0.0], "normal": [-2.0, 0.0, 0.0]},
    ]
    first, *_ = scene.scene_messages(
        doc, motion.time_from_start, motion.positions, 0, obstacles=obstacles
    )
    world = json.loads(first[1])["entities"][2]
    assert world["id"] == "world"
    table, crate, wall = world["cubes"]
    # The table: a slab whose top face is the plane z = 0, under both bases, solid side down.
    reach = 0.35 + 0.36 + 0.42 + 0.4 + 0.126 + 0.15
    side, thickness = 3 * reach, 0.01 * reach
    assert np.allclose(size(table), [side, side, thickness], atol=1e-12)
    assert np.allclose(position(table), [0.0, 0.0, -thickness / 2], atol=1e-12)
    assert np.allclose(matrix(table["pose"]["orientation"])[:, 2], [0, 0, 1], atol=1e-12)
    assert table["color"] == scene.WORLD_COLOUR
    # The wall: its face on x = 1.2, the slab beyond it (solid side +x), level with the bases.
    assert np.allclose(position(wall), [1.2 + thickness / 2, 0.0, 0.0], atol=1e-12)
    assert np.allclose(matrix(wall["pose"]["orientation"])[:, 2], [-1, 0, 0], atol=1e-12)
    assert wall["color"] == scene.OBSTACLE_COLOUR
    c, s = np.cos(0.5), np.sin(0.5)
    assert np.allclose(
        matrix(crate["pose"]["orientation"]), [[c, -s, 0], [s, c, 0], [0, 0, 1]], atol=1e-12
    )
    assert np.allclose(position(crate), [0.6, 0.0, 0.2]) and np.allclose(
        size(crate), [0.2, 0.4, 0.1]
    )
    [bar] = world["cylinders"]
    ball, *ends = world["spheres"]
    assert_capsule(bar, ends, np.array([0.4, -0.5, 0.4]), np.array([0.4, 0.5, 0.4]), 0.02)
    assert np.allclose(position(ball), [0.5, 0.3, 0.6]) and np.allclose(size(ball), 0.14)


def test_a_version_1_document_is_drawn_as_version_2_reads_it(motion: baseline.Motion) -> None:
    doc = dual_arm_document(world=False)
    for arm in doc["arms"]:
        del arm["links"]
        arm["link_radius"] = 0.06
    [(_, data)] = scene.scene_messages(doc, motion.time_from_start[:1], motion.positions[:1], 0)
    left = json.loads(data)["entities"][0]
    F = frames(doc["arms"][0], motion.positions[0, :7])
    pairs = [(0, 1), (2, 3), (3, 5), (5, 7)]
    assert len(left["cylinders"]) == 4
    for i, (a, b) in enumerate(pairs):
        assert_capsule(
            left["cylinders"][i], left["spheres"][2 * i : 2 * i + 2], F[a][:3, 3], F[b][:3, 3], 0.06
        )


@pytest.mark.parametrize("seed", range(5))
def test_quaternion_of_a_rotation_matrix(seed: int) -> None:
    rng = np.random.default_rng(seed)
    rotation, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    rotation *= np.sign(np.linalg.det(rotation))
    if seed == 0:
        rotation = np.diag([1.0, -1.0, -1.0])  # half a turn: the trace is -1
    assert np.allclose(matrix(scene.quaternion(rotation)), rotation, atol=1e-12)


@pytest.mark.parametrize("direction", [[0, 0, 1], [0, 0, -1], [1, 0, 0], [0.3, -0.4, -0.8]])
def test_quaternion_turns_z_onto_the_direction(direction: list[float]) -> None:
    d = np.asarray(direction, dtype=float)
    q = scene.z_to(d)
    x, y, z, w = q["x"], q["y"], q["z"], q["w"]
    axis = np.array([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)])
    assert np.allclose(axis, d / np.linalg.norm(d), atol=1e-12)


@pytest.mark.parametrize("on", [True, False])
def test_the_service_logs_a_scene_channel_only_when_asked(
    on: bool, start_service: Any, client_factory: Any, tmp_path: Path
) -> None:
    """A real plan (the planner, not a stand-in) through a real service on loopback."""
    service = start_service(scene=on, log_dir=tmp_path / "logs")
    result = client_factory().plan(READY.tolist(), SCENE_GOAL.tolist())
    service.stop()
    contents = read_log(service.log_paths[0])
    assert contents.complete
    scenes = [(c, m) for c, m in contents.messages if c.topic == "scene"]
    if not on:
        assert scenes == []
        return
    channel = scenes[0][0]
    schema = contents.schemas[channel.schema_id]
    assert (schema.name, schema.encoding, channel.message_encoding) == (
        "foxglove.SceneUpdate",
        "jsonschema",
        "json",
    )
    assert json.loads(schema.data) == scene.SCHEMA
    [reply] = [m for c, m in contents.messages if c.topic == "plan/reply"]
    assert scenes[0][1].log_time == reply.publish_time
    assert len(scenes) == len(
        scene.scene_messages(preset("default"), result.time_from_start, result.positions, 0)
    )
    for _, message in scenes:
        assert conforms(json.loads(message.data), EXPECTED) == []
