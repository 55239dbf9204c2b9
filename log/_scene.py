"""Foxglove scene messages of a plan: both arms moving through their world, for Foxglove's 3D
panel.

With ``twinarm serve --scene`` the log gets a ``scene`` channel (message encoding ``json``,
schema encoding ``jsonschema``, schema name ``foxglove.SceneUpdate``, the name Foxglove's 3D
panel recognises). For every plan reply the service writes one ``foxglove.SceneUpdate`` every
:data:`SCENE_PERIOD` s of the trajectory (and at its last sample), stamped (``log_time``,
``publish_time`` and the entities' ``timestamp``) at the reply's send time plus the sample's
``time_from_start``: played back, the arms move in real time after each reply.

Each message holds one entity per arm (``id`` = the arm's name, ``frame_id`` :data:`FRAME_ID`,
the model's world frame) with the arm's bodies as the model document describes them
(:mod:`._bodies`): each link capsule as a cylinder of its radius between its two ends and a
sphere of the same radius at each end; the tool's and the held objects' capsules alike, their
spheres as spheres and their boxes as cubes (turned by their orientation). Every message also
holds the entity :data:`WORLD_ID`, the model's surroundings and the request's obstacles (so that
a player that seeks into a plan, showing the latest message only, still draws them: a message of
``dual-iiwa14`` with its table is about 6.7 KB, plus about 0.33 KB per box obstacle, 91 KB with
256 of them); a plane (a half-space, such as the table top) is
drawn as a square slab of side :data:`PLANE_SIDE` and thickness :data:`PLANE_THICKNESS` (times
the robot's reach) whose top face lies on the plane, on the solid side. Lengths are in the
model's units (Foxglove assumes metres). Foxglove's JSON encodings of its schemas are followed
field by field: times are ``{"sec", "nsec"}``, poses ``{"position": {x, y, z}, "orientation":
{x, y, z, w}}``, colours ``{r, g, b, a}`` in [0, 1].
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ._bodies import (
    Placed,
    PlacedBox,
    PlacedCapsule,
    PlacedPlane,
    arm_bodies,
    arm_frames,
    document_of,
    extent,
    fixed_bodies,
)

TOPIC = "scene"
SCHEMA_NAME = "foxglove.SceneUpdate"
SCHEMA_ENCODING = "jsonschema"
MESSAGE_ENCODING = "json"
FRAME_ID = "world"
SCENE_PERIOD = 0.05
"""s of trajectory time between two scene messages (20 per second of motion)."""
COLOURS = ({"r": 0.12, "g": 0.47, "b": 0.71, "a": 0.9}, {"r": 1.0, "g": 0.5, "b": 0.05, "a": 0.9})
"""Colour of each arm."""
TOOL_COLOURS = (
    {"r": 0.05, "g": 0.25, "b": 0.45, "a": 0.95},
    {"r": 0.65, "g": 0.3, "b": 0.0, "a": 0.95},
)
"""Colour of each arm's tool."""
HELD_COLOUR = {"r": 0.2, "g": 0.65, "b": 0.2, "a": 0.95}
WORLD_COLOUR = {"r": 0.55, "g": 0.55, "b": 0.55, "a": 0.6}
"""The surroundings (the model's ``world``)."""
OBSTACLE_COLOUR = {"r": 0.85, "g": 0.15, "b": 0.15, "a": 0.6}
"""A request's obstacles."""
WORLD_ID = "world"
"""Id of the entity holding the surroundings and the request's obstacles."""
PLANE_SIDE = 3.0
"""Side of the square drawn for a plane, in units of the robot's reach (:func:`._bodies.extent`)."""
PLANE_THICKNESS = 0.01
"""Thickness of the slab drawn for a plane, in units of the robot's reach."""
DEGENERATE = 1e-12
"""Model units: a capsule shorter than this is drawn as one sphere."""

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
_CUBE = {
    "type": "object",
    "properties": {"pose": _POSE, "size": _VECTOR, "color": _COLOR},
    "required": ["pose", "size", "color"],
}
_ARRAY = {"type": "array"}
SCHEMA: dict[str, Any] = {
    "title": SCHEMA_NAME,
    "description": "An update to the entities displayed in a 3D scene (the subset twinarm "
    "writes: cylinders, spheres and cubes)",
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
                    "cubes": {"type": "array", "items": _CUBE},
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


def quaternion(rotation: np.ndarray) -> dict[str, float]:
    """The unit quaternion ``{x, y, z, w}`` of a rotation matrix (3, 3)."""
    m = rotation
    trace = float(m[0, 0] + m[1, 1] + m[2, 2])
    if trace > 0.0:
        s = 2.0 * np.sqrt(1.0 + trace)
        q = [(m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, s / 4]
    else:
        i = int(np.argmax(np.diag(m)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * np.sqrt(1.0 + m[i, i] - m[j, j] - m[k, k])
        q = [0.0, 0.0, 0.0, (m[k, j] - m[j, k]) / s]
        q[i] = s / 4
        q[j] = (m[j, i] + m[i, j]) / s
        q[k] = (m[k, i] + m[i, k]) / s
    v = np.asarray(q, dtype=float)
    v /= np.linalg.norm(v)
    return {"x": float(v[0]), "y": float(v[1]), "z": float(v[2]), "w": float(v[3])}


_IDENTITY = {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}


def _sphere(centre: np.ndarray, radius: float, colour: dict[str, float]) -> dict[str, Any]:
    return {
        "pose": {"position": _vector(centre), "orientation": dict(_IDENTITY)},
        "size": {"x": 2 * radius, "y": 2 * radius, "z": 2 * radius},
        "color": dict(colour),
    }


def _cube(
    centre: np.ndarray, rotation: np.ndarray, size: np.ndarray, colour: dict[str, float]
) -> dict[str, Any]:
    return {
        "pose": {"position": _vector(centre), "orientation": quaternion(rotation)},
        "size": _vector(size),
        "color": dict(colour),
    }


class _Primitives:
    """The cylinders, spheres and cubes of one entity."""

    def __init__(self) -> None:
        self.cylinders: list[dict[str, Any]] = []
        self.spheres: list[dict[str, Any]] = []
        self.cubes: list[dict[str, Any]] = []

    def add(self, body: Placed, colour: dict[str, float], plane_side: float = 0.0) -> None:
        """``body`` as primitives (a plane as a slab of side ``plane_side``)."""
        if isinstance(body, PlacedCapsule):
            self.capsule(body.a, body.b, body.radius, colour)
        elif isinstance(body, PlacedBox):
            self.cubes.append(_cube(body.center, body.rotation, 2 * body.half_sizes, colour))
        elif isinstance(body, PlacedPlane):
            self.plane(body, plane_side, colour)

    def capsule(
        self, a: np.ndarray, b: np.ndarray, radius: float, colour: dict[str, float]
    ) -> None:
        """A cylinder around a-b and a sphere at each end (one sphere if a == b)."""
        axis = b - a
        length = float(np.linalg.norm(axis))
        if length < DEGENERATE:
            self.spheres.append(_sphere(a, radius, colour))
            return
        self.cylinders.append(
            {
                "pose": {"position": _vector((a + b) / 2), "orientation": z_to(axis)},
                "size": {"x": 2 * radius, "y": 2 * radius, "z": length},
                "bottom_scale": 1.0,
                "top_scale": 1.0,
                "color": dict(colour),
            }
        )
        self.spheres += [_sphere(a, radius, colour), _sphere(b, radius, colour)]

    def plane(self, plane: PlacedPlane, side: float, colour: dict[str, float]) -> None:
        """A square slab of ``side``, top face on the plane, around the plane's point."""
        thickness = side * PLANE_THICKNESS / PLANE_SIDE
        centre = plane.point - plane.normal * thickness / 2
        z = plane.normal
        helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
        x = np.cross(helper, z)
        x /= np.linalg.norm(x)
        rotation = np.column_stack([x, np.cross(z, x), z])
        self.cubes.append(_cube(centre, rotation, np.array([side, side, thickness]), colour))


def _entity(name: str, primitives: _Primitives, stamp_ns: int) -> dict[str, Any]:
    """A ``foxglove.SceneEntity`` in :data:`FRAME_ID`."""
    return {
        "timestamp": _time(stamp_ns),
        "frame_id": FRAME_ID,
        "id": name,
        "lifetime": {"sec": 0, "nsec": 0},
        "frame_locked": False,
        "metadata": [],
        "arrows": [],
        "cubes": primitives.cubes,
        "spheres": primitives.spheres,
        "cylinders": primitives.cylinders,
        "lines": [],
        "triangles": [],
        "texts": [],
        "models": [],
    }


def arm_entity(
    arm: Mapping[str, Any],
    bodies: Sequence[Placed],
    colour: dict[str, float],
    tool_colour: dict[str, float],
    stamp_ns: int,
) -> dict[str, Any]:
    """A ``foxglove.SceneEntity`` of one arm's placed bodies (links, tool, held)."""
    primitives = _Primitives()
    for body in bodies:
        part = body.body.split(".")[1] if body.body.count(".") >= 2 else ""
        primitives.add(body, {"tool": tool_colour, "held": HELD_COLOUR}.get(part, colour))
    return _entity(str(arm["name"]), primitives, stamp_ns)


def world_entity(
    document: Mapping[str, Any], obstacles: Sequence[Mapping[str, Any]], stamp_ns: int
) -> dict[str, Any]:
    """A ``foxglove.SceneEntity`` of the surroundings and a request's obstacles."""
    primitives = _Primitives()
    side = PLANE_SIDE * extent(document)
    for body in fixed_bodies(document, obstacles):
        colour = OBSTACLE_COLOUR if body.body.startswith("obstacle.") else WORLD_COLOUR
        if isinstance(body, PlacedPlane):  # the slab around the point nearest the bases
            bases = np.mean([arm["base"]["xyz"] for arm in document["arms"]], axis=0)
            foot = bases - float((bases - body.point) @ body.normal) * body.normal
            body = PlacedPlane(body.body, foot, body.normal)
        primitives.add(body, colour, side)
    return _entity(WORLD_ID, primitives, stamp_ns)


def scene_messages(
    model: Any,
    time_from_start: Any,
    positions: Any,
    sent_ns: int,
    period: float = SCENE_PERIOD,
    *,
    obstacles: Sequence[Mapping[str, Any]] = (),
    held: Sequence[Sequence[Mapping[str, Any]]] = ((), ()),
) -> list[tuple[int, bytes]]:
    """``(time_ns, SceneUpdate JSON bytes)`` of a trajectory (times (N,) s, positions (N, 14)
    rad) that starts at ``sent_ns`` (ns since the Unix epoch): one every ``period`` s and the
    last sample.

    ``model``: a model document (mapping) or an object with ``to_document()``; ``obstacles``
    and ``held``: the request's (contract shape objects, world and flange frames)."""
    document = document_of(model)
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
    arms = document["arms"]
    frames = [arm_frames(arm, q[picks, 7 * m : 7 * m + 7]) for m, arm in enumerate(arms)]
    world = world_entity(document, obstacles, 0)
    messages = []
    for row, k in enumerate(picks):
        stamp = sent_ns + round(float(times[k]) * 1e9)
        entities = [
            arm_entity(
                arm,
                arm_bodies(arm, frames[m][row], held[m] if m < len(held) else ()),
                COLOURS[m],
                TOOL_COLOURS[m],
                stamp,
            )
            for m, arm in enumerate(arms)
        ]
        entities.append({**world, "timestamp": _time(stamp)})
        messages.append((stamp, json.dumps({"deletions": [], "entities": entities}).encode()))
    return messages


__all__ = [
    "COLOURS",
    "DEGENERATE",
    "FRAME_ID",
    "HELD_COLOUR",
    "MESSAGE_ENCODING",
    "OBSTACLE_COLOUR",
    "PLANE_SIDE",
    "PLANE_THICKNESS",
    "SCENE_PERIOD",
    "SCHEMA",
    "SCHEMA_ENCODING",
    "SCHEMA_NAME",
    "TOOL_COLOURS",
    "TOPIC",
    "WORLD_COLOUR",
    "WORLD_ID",
    "arm_entity",
    "quaternion",
    "scene_messages",
    "schema_bytes",
    "world_entity",
    "z_to",
]
