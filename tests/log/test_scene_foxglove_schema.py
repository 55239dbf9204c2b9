"""The scene channel against Foxglove's own published schema, not only against our reading of
its documentation: every ``foxglove.SceneUpdate`` message that a real service logs for a real
plan must validate against the JSON Schema that ``@foxglove/schemas`` (the package Foxglove
generates from the same definitions as its app's message types) publishes for that name.

Skipped, with the reason shown, where Node.js or npm is missing or the package cannot be
installed. It is installed on first use into ``foxglove_schemas/node_modules`` from the
committed lock file.
"""

from __future__ import annotations

import json
import subprocess
from pathlib import Path
from typing import Any

import jsonschema
import numpy as np
import pytest
from node_packages import node_with
from sample_requests import SAMPLE_GOAL, SAMPLE_START
from twinarm.log import _scene as scene
from twinarm.log.reader import read_log
from twinarm.planner import preset

pytestmark = pytest.mark.node

PACKAGE = Path(__file__).parent / "foxglove_schemas"
NODE_TIMEOUT_S = 60


@pytest.fixture(scope="module")
def foxglove_schema() -> dict[str, Any]:
    """Foxglove's published JSON Schema for ``foxglove.SceneUpdate``."""
    node = node_with(PACKAGE, "@foxglove/schemas")
    done = subprocess.run(
        [node, str(PACKAGE / "print_schema.mjs"), "SceneUpdate"],
        capture_output=True,
        text=True,
        timeout=NODE_TIMEOUT_S,
    )
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


def test_the_published_schema_is_the_scene_update(foxglove_schema: dict[str, Any]) -> None:
    assert foxglove_schema["title"] == scene.SCHEMA_NAME == "foxglove.SceneUpdate"
    assert set(foxglove_schema["properties"]) == {"deletions", "entities"}


def test_every_logged_scene_message_validates_against_foxglove_schema(
    foxglove_schema: dict[str, Any], start_service: Any, client_factory: Any, tmp_path: Path
) -> None:
    service = start_service(scene=True, log_dir=tmp_path / "logs")
    client = client_factory()
    plans = [client.plan(SAMPLE_START, goal) for goal in (SAMPLE_GOAL, SAMPLE_START)]
    service.stop()
    contents = read_log(service.log_paths[0])
    messages = [m for c, m in contents.messages if c.topic == "scene"]
    expected = sum(
        len(scene.scene_messages(preset("default"), p.time_from_start, p.positions, 0))
        for p in plans
    )
    assert len(messages) == expected > 2
    validator = jsonschema.Draft202012Validator(foxglove_schema)
    for message in messages:
        update = json.loads(message.data)
        problems = [
            f"{'/'.join(map(str, e.absolute_path))}: {e.message}"
            for e in validator.iter_errors(update)
        ]
        assert problems == []
        for entity in update["entities"]:
            if entity["id"] != "world":  # 4 link capsules: a cylinder and 2 spheres each
                assert len(entity["cylinders"]) == 4 and len(entity["spheres"]) == 8


def test_tools_held_objects_and_obstacles_validate_against_foxglove_schema(
    foxglove_schema: dict[str, Any],
) -> None:
    """Every primitive twinarm draws (cubes of boxes and planes too), on a version 2 document
    built in the tests."""
    from picture_documents import dual_arm_document

    obstacles = [
        {"type": "box", "name": "crate", "center": [0.6, 0, 0.2], "half_sizes": [0.1, 0.2, 0.05]},
        {"type": "sphere", "name": "ball", "center": [0.5, 0.3, 0.6], "radius": 0.07},
        {
            "type": "capsule",
            "name": "bar",
            "a": [0.4, -0.5, 0.4],
            "b": [0.4, 0.5, 0.4],
            "radius": 0.02,
        },
        {"type": "plane", "name": "wall", "point": [1.2, 0, 0], "normal": [-1, 0, 0]},
    ]
    held = [
        [{"type": "box", "name": "tray", "center": [0, 0, 0.2], "half_sizes": [0.1, 0.1, 0.01]}],
        [],
    ]
    positions = np.array([SAMPLE_START, SAMPLE_GOAL])
    messages = scene.scene_messages(
        dual_arm_document(tool=True), [0.0, 1.0], positions, 0, obstacles=obstacles, held=held
    )
    validator = jsonschema.Draft202012Validator(foxglove_schema)
    first = json.loads(messages[0][1])
    assert sum(len(e["cubes"]) for e in first["entities"]) == 2 + 1 + 3  # palms, tray, world
    for _, data in messages:
        assert [e.message for e in validator.iter_errors(json.loads(data))] == []


def test_foxglove_schema_rejects_what_the_app_could_not_read(
    foxglove_schema: dict[str, Any],
) -> None:
    """The check can fail: a message with a malformed timestamp or a cylinder without a pose
    is refused by the published schema."""
    [(_, data)] = scene.scene_messages(preset("default"), np.zeros(1), np.array([SAMPLE_START]), 0)
    update = json.loads(data)
    validator = jsonschema.Draft202012Validator(foxglove_schema)
    assert validator.is_valid(update)
    bad_time = json.loads(data)
    bad_time["entities"][0]["timestamp"] = {"sec": 0, "nsec": 1_000_000_000}
    assert not validator.is_valid(bad_time)
    bad_cylinder = json.loads(data)
    bad_cylinder["entities"][0]["cylinders"][0]["pose"] = "up"
    assert not validator.is_valid(bad_cylinder)
