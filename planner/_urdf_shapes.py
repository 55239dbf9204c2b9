"""URDF collision geometry as model shapes: covering capsules of a link's elements, and the
world and tool shapes (sphere, box, capsule) of the model document (contract version 2).

A sphere and a cylinder become capsules exactly (a cylinder with a sphere of its radius on each
end centre being one capsule, the way capsules are written in URDF), a box a capsule about its
longest edge, a mesh (its vertices given by the caller, who reads the file) a capsule about the
vertices' principal axis that covers every vertex. As world or tool shapes, spheres and boxes
stay what they are.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from typing import Any

import numpy as np

from ._errors import invalid_model
from ._urdf import Geometry, matrix_to_rpy

MATCH_TOLERANCE = 1e-6
"""Relative difference (of the cylinder's size) up to which a sphere is a cylinder's end cap."""
COVER_MARGIN = 1e-9
"""m: added to the radius of a capsule fitted to mesh vertices."""


def model_shapes(
    geometries: Sequence[Geometry],
    pose: np.ndarray,
    names: set[str],
    link: str,
    meshes: dict[str, np.ndarray],
) -> list[dict[str, Any]]:
    """World or tool shapes of a link's geometry, the link at ``pose`` (4, 4) in the target
    frame: spheres and boxes as they are, cylinders (with their end spheres) and meshes as
    covering capsules."""
    shapes = []
    for index, _, a, b, radius in covering_capsules(geometries, link, meshes):
        geometry = geometries[index]
        name = unique_name(safe_name(geometry.name or link), names)
        frame = pose @ geometry.pose
        if geometry.kind == "sphere":
            shape = {"type": "sphere", "center": frame[:3, 3].tolist(), "radius": radius}
        elif geometry.kind == "box":
            shape = {
                "type": "box",
                "center": frame[:3, 3].tolist(),
                "half_sizes": [float(v) / 2 for v in geometry.size],
                "rpy": matrix_to_rpy(frame[:3, :3]).tolist(),
            }
        else:
            shape = {
                "type": "capsule",
                "a": apply(pose, a).tolist(),
                "b": apply(pose, b).tolist(),
                "radius": radius,
            }
        shapes.append({"type": shape.pop("type"), "name": name, **shape})
    return shapes


def covering_capsules(
    geometries: Sequence[Geometry], link: str, meshes: dict[str, np.ndarray]
) -> list[tuple[int, str, np.ndarray, np.ndarray, float]]:
    """Covering capsules ``(element index, name, a, b, radius)`` (link frame, m) of a link's
    geometry: one per element, a cylinder and spheres of its radius at its end centres making
    one capsule (the spheres then have none of their own)."""
    ends: dict[int, set[int]] = {}
    for index, geometry in enumerate(geometries):
        if geometry.kind == "cylinder":
            a, b = _cylinder_ends(geometry)
            ends[index] = _end_spheres(geometries, index, a, b, geometry.size[0])
    used = set().union(*ends.values())
    found = []
    for index, geometry in enumerate(geometries):
        if index in used:
            continue
        name = safe_name(geometry.name or link)
        if geometry.kind == "cylinder":
            a, b = _cylinder_ends(geometry)
            found.append((index, name, a, b, geometry.size[0]))
        elif geometry.kind == "sphere":
            centre = geometry.pose[:3, 3].copy()
            found.append((index, name, centre, centre, geometry.size[0]))
        elif geometry.kind == "box":
            half = np.array(geometry.size) / 2
            longest = int(np.argmax(half))
            along = np.zeros(3)
            along[longest] = half[longest]
            radius = float(np.hypot(*np.delete(half, longest)))
            a, b = apply(geometry.pose, -along), apply(geometry.pose, along)
            found.append((index, name, a, b, radius))
        else:
            if geometry.filename not in meshes:
                raise invalid_model(
                    f"URDF: {geometry.where} is a mesh ({geometry.filename!r}) whose vertices "
                    f"were not given (reading meshes needs the 'mesh' extra: "
                    f"pip install 'twinarm[mesh]')"
                )
            vertices = np.asarray(meshes[geometry.filename], dtype=float) * np.array(geometry.size)
            a, b, radius = covering_capsule(apply(geometry.pose, vertices))
            found.append((index, name, a, b, radius))
    return found


def _cylinder_ends(geometry: Geometry) -> tuple[np.ndarray, np.ndarray]:
    """The centres (link frame, m) of a cylinder's two end faces."""
    half = geometry.size[1] / 2
    return (
        apply(geometry.pose, np.array([0.0, 0.0, -half])),
        apply(geometry.pose, np.array([0.0, 0.0, half])),
    )


def _end_spheres(
    geometries: Sequence[Geometry], cylinder: int, a: np.ndarray, b: np.ndarray, radius: float
) -> set[int]:
    """Indices of the spheres of ``radius`` centred at the cylinder's end centres a and b (one
    each), when both are there; else the empty set."""
    scale = max(radius, float(np.linalg.norm(b - a)))
    ends: set[int] = set()
    for centre in (a, b):
        for index, geometry in enumerate(geometries):
            if (
                index != cylinder
                and index not in ends
                and geometry.kind == "sphere"
                and abs(geometry.size[0] - radius) <= MATCH_TOLERANCE * scale
                and np.linalg.norm(geometry.pose[:3, 3] - centre) <= MATCH_TOLERANCE * scale
            ):
                ends.add(index)
                break
    return ends if len(ends) == 2 else set()


def covering_capsule(points: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """A capsule ``(a, b, radius)`` covering every point of ``points`` (N, 3): about the points'
    principal axis through their mean, of the least radius about that axis, its segment as short
    as that radius allows, the radius grown by :data:`COVER_MARGIN` (rounding, and a positive
    radius for points on a line)."""
    if len(points) == 0:
        raise invalid_model("URDF: a mesh without vertices")
    centre = points.mean(axis=0)
    offsets = points - centre
    axis = np.linalg.svd(offsets, full_matrices=False)[2][0]
    along = offsets @ axis
    radial = np.linalg.norm(offsets - along[:, None] * axis, axis=1)
    radius = float(radial.max())
    reach = np.sqrt(np.maximum(radius**2 - radial**2, 0.0))
    low, high = float((along + reach).min()), float((along - reach).max())
    if low > high:
        low = high = (low + high) / 2
    return centre + low * axis, centre + high * axis, radius + COVER_MARGIN


def apply(transform: np.ndarray, points: np.ndarray) -> np.ndarray:
    return points @ transform[:3, :3].T + transform[:3, 3]


def safe_name(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_]", "_", text)[:64] or "shape"


def unique_name(name: str, taken: set[str]) -> str:
    candidate, count = name, 1
    while candidate in taken:
        count += 1
        candidate = f"{name}_{count}"
    taken.add(candidate)
    return candidate


__all__ = [
    "COVER_MARGIN",
    "MATCH_TOLERANCE",
    "apply",
    "covering_capsule",
    "covering_capsules",
    "model_shapes",
    "safe_name",
    "unique_name",
]
