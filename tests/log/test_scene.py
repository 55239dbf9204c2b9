"""The foxglove.SceneUpdate channel: messages against Foxglove's documented structure, geometry
against the oracle's kinematics, and a real service run with ``scene`` on.

EXPECTED below is written from Foxglove's message-schema documentation (SceneUpdate,
SceneEntity, SceneEntityDeletion, CylinderPrimitive, SpherePrimitive, Pose, Vector3, Quaternion,
Color, KeyValuePair; JSON encoding: time and duration as {sec, nsec}), not from the code.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import jsonschema
import numpy as np
import pytest
from twinarm.evaluation import baseline
from twinarm.evaluation import checker as oracle
from twinarm.log import scene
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
    "cubes": [dict],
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
"""Model units: agreement of the scene's geometry with the oracle's."""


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


@pytest.fixture(scope="module")
def motion() -> baseline.Motion:
    model = preset("default")
    goal = READY.copy()
    goal[0], goal[7] = 0.2, -0.2
    return baseline.straight_line(READY, goal, model.velocity_limits, model.acceleration_limits)


def test_messages_follow_foxglove_and_the_oracles_geometry(motion: baseline.Motion) -> None:
    model = preset("default")
    doc = model.to_document()
    sent = 1_700_000_000_123_456_789
    messages = scene.scene_messages(model, motion.time_from_start, motion.positions, sent)
    # One every 50 ms of motion plus the last sample.
    assert len(messages) == int(motion.duration / 0.05 + 1e-9) + 1 + (motion.duration % 0.05 > 1e-9)
    assert messages[0][0] == sent
    assert messages[-1][0] == sent + round(motion.duration * 1e9)
    validator = jsonschema.Draft202012Validator(scene.SCHEMA)
    for stamp, data in messages:
        update = json.loads(data)
        assert conforms(update, EXPECTED) == []
        validator.validate(update)
        assert [e["id"] for e in update["entities"]] == ["left", "right"]
        entity = update["entities"][0]
        assert entity["timestamp"] == {"sec": stamp // 10**9, "nsec": stamp % 10**9}
        assert entity["frame_id"] == "world"
    # The middle message against the oracle's forward kinematics at that sample.
    stamp, data = messages[len(messages) // 2]
    k = int(np.argmin(np.abs(motion.time_from_start - (stamp - sent) / 1e9)))
    for m, entity in enumerate(json.loads(data)["entities"]):
        points = oracle.arm_points(doc["arms"][m], motion.positions[k, 7 * m : 7 * m + 7])[0]
        radius = doc["arms"][m]["link_radius"]
        assert len(entity["spheres"]) == 5 and len(entity["cylinders"]) == 4
        for sphere, p in zip(entity["spheres"], points, strict=True):
            position = sphere["pose"]["position"]
            assert np.allclose([position[c] for c in "xyz"], p, atol=GEOMETRY)
            assert sphere["size"] == {"x": 2 * radius, "y": 2 * radius, "z": 2 * radius}
        for cylinder, a, b in zip(entity["cylinders"], points[:-1], points[1:], strict=True):
            centre = [cylinder["pose"]["position"][c] for c in "xyz"]
            assert np.allclose(centre, (a + b) / 2, atol=GEOMETRY)
            assert cylinder["size"]["z"] == pytest.approx(np.linalg.norm(b - a), abs=GEOMETRY)
            assert cylinder["size"]["x"] == cylinder["size"]["y"] == 2 * radius
            q = cylinder["pose"]["orientation"]
            x, y, z, w = q["x"], q["y"], q["z"], q["w"]
            # The rotation's z column (where the cylinder's axis points), from the quaternion.
            axis = np.array([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)])
            assert np.allclose(axis, (b - a) / np.linalg.norm(b - a), atol=1e-9)
            assert x * x + y * y + z * z + w * w == pytest.approx(1.0, abs=1e-12)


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
