"""Foxglove scene messages of a plan: both arms moving, for Foxglove's 3D panel.

With ``twinarm serve --scene`` the log gets a ``scene`` channel (message encoding ``json``,
schema encoding ``jsonschema``, schema name ``foxglove.SceneUpdate``, the name Foxglove's 3D
panel recognises). For every plan reply the service writes one ``foxglove.SceneUpdate`` every
:data:`SCENE_PERIOD` s of the trajectory (and at its last sample), stamped (``log_time``,
``publish_time`` and the entities' ``timestamp``) at the reply's send time plus the sample's
``time_from_start``: played back, the arms move in real time after each reply.

Each message holds one entity per arm (``id`` = the arm's name, ``frame_id`` :data:`FRAME_ID`,
the model's world frame): a cylinder per link (base column, upper arm, forearm, hand) of the
model's link radius around the link's axis, and a sphere of the same radius at each of the five
points (base, shoulder, elbow, wrist, hand end). Lengths are in the model's units (Foxglove
assumes metres). Foxglove's JSON encodings of its schemas are followed field by field: times
are ``{"sec", "nsec"}``, poses ``{"position": {x, y, z}, "orientation": {x, y, z, w}}``,
colours ``{r, g, b, a}`` in [0, 1].
"""

from __future__ import annotations

import itertools
import json
from typing import Any

import numpy as np
from twinarm.planner import RobotModel
from twinarm.planner.verification import arm_points

TOPIC = "scene"
SCHEMA_NAME = "foxglove.SceneUpdate"
SCHEMA_ENCODING = "jsonschema"
MESSAGE_ENCODING = "json"
FRAME_ID = "world"
SCENE_PERIOD = 0.05
"""s of trajectory time between two scene messages (20 per second of motion)."""
COLOURS = ({"r": 0.12, "g": 0.47, "b": 0.71, "a": 0.9}, {"r": 1.0, "g": 0.5, "b": 0.05, "a": 0.9})
"""Colour of each arm."""
JOINT_COLOUR = {"r": 0.2, "g": 0.2, "b": 0.2, "a": 1.0}

_VECTOR = {
    "type": "object",
    "properties": {k: {"type": "number"} for k in "xyz"},
    "required": list("xyz"),
}
_QUATERNION = {
    "type": "object",
    "properties": {k: {"type": "number"} for k in "xyzw"},
    "required": list("xyzw"),
}
_POSE = {
    "type": "object",
    "properties": {"position": _VECTOR, "orientation": _QUATERNION},
    "required": ["position", "orientation"],
}
_COLOR = {
    "type": "object",
    "properties": {k: {"type": "number", "minimum": 0, "maximum": 1} for k in "rgba"},
    "required": list("rgba"),
}
_TIME = {
    "type": "object",
    "properties": {
        "sec": {"type": "integer", "minimum": 0},
        "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999},
    },
    "required": ["sec", "nsec"],
}
_SPHERE = {
    "type": "object",
    "properties": {"pose": _POSE, "size": _VECTOR, "color": _COLOR},
    "required": ["pose", "size", "color"],
}
_CYLINDER = {
    "type": "object",
    "properties": {
        "pose": _POSE,
        "size": _VECTOR,
        "bottom_scale": {"type": "number"},
        "top_scale": {"type": "number"},
        "color": _COLOR,
    },
    "required": ["pose", "size", "bottom_scale", "top_scale", "color"],
}
_ARRAY = {"type": "array"}
SCHEMA: dict[str, Any] = {
    "title": SCHEMA_NAME,
    "description": "An update to the entities displayed in a 3D scene (the subset twinarm "
    "writes: cylinders and spheres)",
    "type": "object",
    "properties": {
        "deletions": {
            "type": "array",
            "items": {
                "type": "object",
                "properties": {
                    "timestamp": _TIME,
                    "type": {"enum": [0, 1]},
                    "id": {"type": "string"},
                },
                "required": ["timestamp", "type", "id"],
            },
        },
        "entities": {
            "type": "array",
            "items": {
                "type": "object",
                "properties": {
                    "timestamp": _TIME,
                    "frame_id": {"type": "string"},
                    "id": {"type": "string"},
                    "lifetime": {
                        "type": "object",
                        "properties": {"sec": {"type": "integer"}, "nsec": {"type": "integer"}},
                    },
                    "frame_locked": {"type": "boolean"},
                    "metadata": {
                        "type": "array",
                        "items": {
                            "type": "object",
                            "properties": {"key": {"type": "string"}, "value": {"type": "string"}},
                        },
                    },
                    "arrows": _ARRAY,
                    "cubes": _ARRAY,
                    "spheres": {"type": "array", "items": _SPHERE},
                    "cylinders": {"type": "array", "items": _CYLINDER},
                    "lines": _ARRAY,
                    "triangles": _ARRAY,
                    "texts": _ARRAY,
                    "models": _ARRAY,
                },
                "required": [
                    "timestamp",
                    "frame_id",
                    "id",
                    "lifetime",
                    "frame_locked",
                    "metadata",
                    "arrows",
                    "cubes",
                    "spheres",
                    "cylinders",
                    "lines",
                    "triangles",
                    "texts",
                    "models",
                ],
            },
        },
    },
    "required": ["deletions", "entities"],
}
"""The JSON Schema registered with the channel (written from Foxglove's documented fields)."""


def schema_bytes() -> bytes:
    """:data:`SCHEMA` as JSON bytes."""
    return json.dumps(SCHEMA).encode()


def _time(ns: int) -> dict[str, int]:
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def _vector(v: np.ndarray) -> dict[str, float]:
    return {"x": float(v[0]), "y": float(v[1]), "z": float(v[2])}


def z_to(direction: np.ndarray) -> dict[str, float]:
    """The unit quaternion ``{x, y, z, w}`` turning the z axis onto ``direction`` (3,)."""
    d = direction / np.linalg.norm(direction)
    w = 1.0 + float(d[2])
    if w < 1e-12:  # pointing down -z: half a turn about x
        return {"x": 1.0, "y": 0.0, "z": 0.0, "w": 0.0}
    q = np.array([-d[1], d[0], 0.0, w])  # (z x d, 1 + z . d), normalised
    q /= np.linalg.norm(q)
    return {"x": float(q[0]), "y": float(q[1]), "z": float(q[2]), "w": float(q[3])}


def arm_entity(
    name: str, points: np.ndarray, radius: float, colour: dict[str, float], stamp_ns: int
) -> dict[str, Any]:
    """A ``foxglove.SceneEntity`` of one arm: points (5, 3) world, model units."""
    cylinders = []
    for a, b in itertools.pairwise(points):
        axis = b - a
        length = float(np.linalg.norm(axis))
        if length < 1e-12:
            continue
        cylinders.append(
            {
                "pose": {"position": _vector((a + b) / 2), "orientation": z_to(axis)},
                "size": {"x": 2 * radius, "y": 2 * radius, "z": length},
                "bottom_scale": 1.0,
                "top_scale": 1.0,
                "color": dict(colour),
            }
        )
    spheres = [
        {
            "pose": {
                "position": _vector(p),
                "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0},
            },
            "size": {"x": 2 * radius, "y": 2 * radius, "z": 2 * radius},
            "color": dict(JOINT_COLOUR),
        }
        for p in points
    ]
    return {
        "timestamp": _time(stamp_ns),
        "frame_id": FRAME_ID,
        "id": name,
        "lifetime": {"sec": 0, "nsec": 0},
        "frame_locked": False,
        "metadata": [],
        "arrows": [],
        "cubes": [],
        "spheres": spheres,
        "cylinders": cylinders,
        "lines": [],
        "triangles": [],
        "texts": [],
        "models": [],
    }


def scene_messages(
    model: RobotModel,
    time_from_start: Any,
    positions: Any,
    sent_ns: int,
    period: float = SCENE_PERIOD,
) -> list[tuple[int, bytes]]:
    """``(time_ns, SceneUpdate JSON bytes)`` of a trajectory (times (N,) s, positions (N, 14)
    rad) that starts at ``sent_ns`` (ns since the Unix epoch): one every ``period`` s and the
    last sample."""
    times = np.asarray(time_from_start, dtype=float)
    q = np.asarray(positions, dtype=float)
    if len(times) == 0:
        return []
    picks, next_time = [], 0.0
    for k, t in enumerate(times):
        if t >= next_time - 1e-9:
            picks.append(k)
            next_time = t + period
    if picks[-1] != len(times) - 1:
        picks.append(len(times) - 1)
    points = arm_points(model, q[picks])  # (K, 2, 5, 3)
    messages = []
    for row, k in enumerate(picks):
        stamp = sent_ns + round(float(times[k]) * 1e9)
        entities = [
            arm_entity(arm.name, points[row, m], float(arm.link_radius), COLOURS[m], stamp)
            for m, arm in enumerate(model.arms)
        ]
        messages.append((stamp, json.dumps({"deletions": [], "entities": entities}).encode()))
    return messages
