"""The bodies of a model document placed in the world frame, for pictures (the scene channel and
``twinarm render``); nothing here checks a plan.

A model document (schema version 2) describes each arm as ``links``: capsules between two points
of its chain, each point a frame (0 = the arm's base, k = the frame after DH row k, 7 = the
flange) and an offset ``xyz`` in it, and an optional ``tool``: spheres, capsules and boxes in the
flange frame. The document's ``world`` (the surroundings) and a request's ``obstacles`` are shapes
in the world frame; a request's ``held`` objects are shapes in each arm's flange frame. A version
1 document (``link_radius``, no ``links``) is drawn as version 2 reads it: four capsules of that
radius, column 0 -> 1, upper_arm 2 -> 3, forearm 3 -> 5, hand 5 -> 7.

Every placed body carries its body id (``left.forearm``, ``left.tool.palm``, ``right.held.cup``,
``world.table``, ``obstacle.box``). Lengths are in the model's units.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from twinarm.planner._kinematics import dh_matrices
from twinarm.planner._world import rpy_matrix

FLANGE = 7
"""The flange frame's index: tools and held objects are fixed to it."""
FRAME_COUNT = 8
"""Frames of an arm: the base (0) and one after each of the 7 DH rows."""
VERSION_1_LINKS = (("column", 0, 1), ("upper_arm", 2, 3), ("forearm", 3, 5), ("hand", 5, 7))
"""The capsules a version 1 document's arm gets: name, start frame, end frame."""


@dataclass(frozen=True)
class PlacedCapsule:
    """Segment ``a``-``b`` (3,) swept by a ball of ``radius`` (a sphere when a == b)."""

    body: str
    a: np.ndarray
    b: np.ndarray
    radius: float


@dataclass(frozen=True)
class PlacedBox:
    """A box: ``center`` (3,), ``rotation`` (3, 3) whose columns are its axes, ``half_sizes``
    (3,) along them."""

    body: str
    center: np.ndarray
    rotation: np.ndarray
    half_sizes: np.ndarray


@dataclass(frozen=True)
class PlacedPlane:
    """A half-space: solid on the side of the plane through ``point`` opposite to ``normal``
    (unit, (3,))."""

    body: str
    point: np.ndarray
    normal: np.ndarray


Placed = PlacedCapsule | PlacedBox | PlacedPlane


def arm_links(arm: Mapping[str, Any]) -> list[dict[str, Any]]:
    """An arm's ``links`` (version 1 documents: the four capsules of ``link_radius``)."""
    if "links" in arm:
        return list(arm["links"])
    radius = float(arm["link_radius"])
    return [
        {"name": name, "start": {"frame": a}, "end": {"frame": b}, "radius": radius}
        for name, a, b in VERSION_1_LINKS
    ]


def arm_frames(arm: Mapping[str, Any], q: np.ndarray) -> np.ndarray:
    """World transforms of an arm's frames 0..7.

    Args:
        arm: one entry of the document's ``arms``.
        q: shape (N, 7) or (7,), rad.

    Returns:
        Shape (N, 8, 4, 4).
    """
    q = np.atleast_2d(np.asarray(q, dtype=float))
    a, alpha, d, offset = np.asarray(arm["dh"], dtype=float).T
    rows = dh_matrices(q + offset, a, alpha, d)
    out = np.empty((q.shape[0], FRAME_COUNT, 4, 4))
    out[:, 0] = np.eye(4)
    out[:, 0, :3, :3] = rpy_matrix(np.asarray(arm["base"]["rpy"], dtype=float))
    out[:, 0, :3, 3] = arm["base"]["xyz"]
    for k in range(FRAME_COUNT - 1):
        out[:, k + 1] = out[:, k] @ rows[:, k]
    return out


def _point(frames: np.ndarray, end: Mapping[str, Any]) -> np.ndarray:
    """A link end (``frame``, optional ``xyz``) in the world, from one sample's frames (8, 4, 4)."""
    T = frames[int(end["frame"])]
    return T[:3, :3] @ np.asarray(end.get("xyz", (0.0, 0.0, 0.0)), dtype=float) + T[:3, 3]


def place_shape(shape: Mapping[str, Any], body: str, T: np.ndarray | None = None) -> Placed:
    """A contract shape placed by the transform ``T`` (4, 4) of its frame (``None``: the world)."""
    R = np.eye(3) if T is None else T[:3, :3]
    t = np.zeros(3) if T is None else T[:3, 3]

    def at(key: str) -> np.ndarray:
        return R @ np.asarray(shape[key], dtype=float) + t

    kind = shape["type"]
    if kind == "sphere":
        centre = at("center")
        return PlacedCapsule(body, centre, centre, float(shape["radius"]))
    if kind == "capsule":
        return PlacedCapsule(body, at("a"), at("b"), float(shape["radius"]))
    if kind == "box":
        own = rpy_matrix(np.asarray(shape.get("rpy", (0.0, 0.0, 0.0)), dtype=float))
        half = np.asarray(shape["half_sizes"], dtype=float)
        return PlacedBox(body, at("center"), R @ own, half)
    if kind == "plane":
        normal = R @ np.asarray(shape["normal"], dtype=float)
        return PlacedPlane(body, at("point"), normal / np.linalg.norm(normal))
    raise ValueError(f"{body}: unknown shape type {kind!r}")


def arm_bodies(
    arm: Mapping[str, Any], frames: np.ndarray, held: Sequence[Mapping[str, Any]] = ()
) -> list[Placed]:
    """One arm's links, tool shapes and held objects at one sample (frames (8, 4, 4))."""
    name = arm["name"]
    bodies: list[Placed] = [
        PlacedCapsule(
            f"{name}.{link['name']}",
            _point(frames, link["start"]),
            _point(frames, link["end"]),
            float(link["radius"]),
        )
        for link in arm_links(arm)
    ]
    flange = frames[FLANGE]
    bodies += [place_shape(s, f"{name}.tool.{s['name']}", flange) for s in arm.get("tool", ())]
    bodies += [place_shape(s, f"{name}.held.{s['name']}", flange) for s in held]
    return bodies


def fixed_bodies(
    document: Mapping[str, Any], obstacles: Sequence[Mapping[str, Any]] = ()
) -> list[Placed]:
    """The surroundings (``world.<name>``) and a request's obstacles (``obstacle.<name>``)."""
    return [place_shape(s, f"world.{s['name']}") for s in document.get("world", ())] + [
        place_shape(s, f"obstacle.{s['name']}") for s in obstacles
    ]


def extent(document: Mapping[str, Any]) -> float:
    """A length that bounds the robot's reach from the world origin, model units: the largest
    base distance plus the arm's chain length (sum of |a| + |d|), and the link radii."""
    reach = 0.0
    for arm in document["arms"]:
        dh = np.asarray(arm["dh"], dtype=float)
        radius = max(float(link["radius"]) for link in arm_links(arm))
        base = float(np.linalg.norm(np.asarray(arm["base"]["xyz"], dtype=float)))
        reach = max(reach, base + float(np.abs(dh[:, [0, 2]]).sum()) + radius)
    return reach


def document_of(model: Any) -> dict[str, Any]:
    """A model document from a mapping, or from an object with ``to_document()`` (the
    planner's ``RobotModel``)."""
    if isinstance(model, Mapping):
        return dict(model)
    return model.to_document()


__all__ = [
    "FLANGE",
    "FRAME_COUNT",
    "VERSION_1_LINKS",
    "Placed",
    "PlacedBox",
    "PlacedCapsule",
    "PlacedPlane",
    "arm_bodies",
    "arm_frames",
    "arm_links",
    "document_of",
    "extent",
    "fixed_bodies",
    "place_shape",
]
