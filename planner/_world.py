"""The shapes of the collision world: spheres, capsules, boxes and half-spaces.

A shape document is an object tagged by ``"type"`` (model units, world frame unless said):

* ``{"type": "sphere", "name", "center": [3], "radius"}``;
* ``{"type": "capsule", "name", "a": [3], "b": [3], "radius"}``: segment a-b swept by a ball
  (``a == b`` is a sphere);
* ``{"type": "box", "name", "center": [3], "half_sizes": [3], "rpy": [3]}`` (``rpy`` optional,
  fixed-axis roll-pitch-yaw as in URDF, ``R = Rz(yaw) Ry(pitch) Rx(roll)``);
* ``{"type": "plane", "name", "point": [3], "normal": [3]}``: the half-space
  ``{x : (x - point) . n <= 0}`` is solid, the normal points to the free side.

Sizes (radius, half sizes) lie in (0, :data:`SHAPE_SIZE_BOUND`], coordinates within
+-:data:`COORDINATE_BOUND`; names are 1-64 characters of ``[A-Za-z0-9_.-]``, unique in a list.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ._errors import INVALID_INPUT, PlanningError

SHAPE_SIZE_BOUND = 1e4
"""Largest radius or half size (model units) of a shape."""
COORDINATE_BOUND = 1e6
"""Largest |coordinate| (model units) of a shape's points."""
LEAST_NORMAL = 1e-9
"""Least norm of a plane's normal as given (it is then made unit)."""
NAME_PATTERN = re.compile(r"[A-Za-z0-9_.\-]{1,64}")
"""A shape's name."""
SHAPE_TYPES = ("sphere", "capsule", "box", "plane")


@dataclass(frozen=True, eq=False)
class Sphere:
    """A ball: ``center`` (3,) and ``radius``, model units."""

    name: str
    center: np.ndarray
    radius: float


@dataclass(frozen=True, eq=False)
class Capsule:
    """The segment ``a``-``b`` (each (3,)) swept by a ball of ``radius``, model units."""

    name: str
    a: np.ndarray
    b: np.ndarray
    radius: float


@dataclass(frozen=True, eq=False)
class Box:
    """An oriented box: ``center`` (3,), ``half_sizes`` (3,) model units, and ``rotation``
    (3, 3) whose columns are the box's axes in the enclosing frame."""

    name: str
    center: np.ndarray
    half_sizes: np.ndarray
    rotation: np.ndarray


@dataclass(frozen=True, eq=False)
class Plane:
    """The solid half-space ``{x : (x - point) . normal <= 0}``; ``normal`` (3,) is unit."""

    name: str
    point: np.ndarray
    normal: np.ndarray


Shape = Sphere | Capsule | Box | Plane


def shape_document(shape: Shape) -> dict[str, Any]:
    """The document of ``shape`` (boxes with the ``rpy`` of their rotation)."""
    if isinstance(shape, Sphere):
        return {
            "type": "sphere",
            "name": shape.name,
            "center": shape.center.tolist(),
            "radius": shape.radius,
        }
    if isinstance(shape, Capsule):
        return {
            "type": "capsule",
            "name": shape.name,
            "a": shape.a.tolist(),
            "b": shape.b.tolist(),
            "radius": shape.radius,
        }
    if isinstance(shape, Box):
        return {
            "type": "box",
            "name": shape.name,
            "center": shape.center.tolist(),
            "half_sizes": shape.half_sizes.tolist(),
            "rpy": matrix_to_rpy(shape.rotation).tolist(),
        }
    return {
        "type": "plane",
        "name": shape.name,
        "point": shape.point.tolist(),
        "normal": shape.normal.tolist(),
    }


def shapes_from_documents(
    documents: Sequence[Any],
    where: str,
    allow_planes: bool,
    code: str = INVALID_INPUT,
    limit: int | None = None,
) -> tuple[Shape, ...]:
    """Validate shape documents and build the shapes.

    Args:
        documents: the list of shape documents (or already built shapes, kept as they are).
        where: the list's path, e.g. ``"obstacles"`` or ``"$.world"``; errors name
            ``where[i].field``.
        allow_planes: whether half-spaces are allowed (not in tools or held objects).
        code: the error code of a refusal (``INVALID_MODEL`` for a model document's shapes).
        limit: the most shapes allowed, or ``None``.

    Raises:
        PlanningError: ``code``, naming the field path, for any malformed shape.
    """
    if not isinstance(documents, list | tuple):
        raise _refuse(code, f"{where} must be a list of shapes", where)
    if limit is not None and len(documents) > limit:
        raise _refuse(code, f"{where} holds {len(documents)} shapes, at most {limit}", where)
    shapes = []
    names: set[str] = set()
    for index, document in enumerate(documents):
        path = f"{where}[{index}]"
        shape = (
            document
            if isinstance(document, Sphere | Capsule | Box | Plane)
            else _shape(document, path, code)
        )
        if isinstance(shape, Plane) and not allow_planes:
            raise _refuse(code, f"{path}: a plane (half-space) is not allowed here", path)
        if shape.name in names:
            raise _refuse(code, f"{path}.name {shape.name!r} is used twice", f"{path}.name")
        names.add(shape.name)
        shapes.append(shape)
    return tuple(shapes)


_FIELDS = {
    "sphere": {"type", "name", "center", "radius"},
    "capsule": {"type", "name", "a", "b", "radius"},
    "box": {"type", "name", "center", "half_sizes", "rpy"},
    "plane": {"type", "name", "point", "normal"},
}
_REQUIRED = {
    "sphere": {"type", "name", "center", "radius"},
    "capsule": {"type", "name", "a", "b", "radius"},
    "box": {"type", "name", "center", "half_sizes"},
    "plane": {"type", "name", "point", "normal"},
}


def _shape(document: Any, path: str, code: str) -> Shape:
    if not isinstance(document, dict):
        raise _refuse(code, f"{path} must be an object", path)
    kind = document.get("type")
    if kind not in SHAPE_TYPES:
        raise _refuse(
            code,
            f"{path}.type must be one of {', '.join(SHAPE_TYPES)}, got {kind!r}",
            f"{path}.type",
        )
    unknown = set(document) - _FIELDS[kind]
    if unknown:
        raise _refuse(code, f"{path}: unknown field(s) {sorted(unknown)} of a {kind}", path)
    missing = _REQUIRED[kind] - set(document)
    if missing:
        raise _refuse(code, f"{path}: a {kind} needs {sorted(missing)}", path)
    name = document["name"]
    if not isinstance(name, str) or NAME_PATTERN.fullmatch(name) is None:
        raise _refuse(
            code,
            f"{path}.name must be 1-64 characters of A-Z a-z 0-9 _ . -, got {name!r}",
            f"{path}.name",
        )
    if kind == "sphere":
        return Sphere(
            name, _point(document["center"], f"{path}.center", code), _size(document, path, code)
        )
    if kind == "capsule":
        return Capsule(
            name,
            _point(document["a"], f"{path}.a", code),
            _point(document["b"], f"{path}.b", code),
            _size(document, path, code),
        )
    if kind == "box":
        half = _point(document["half_sizes"], f"{path}.half_sizes", code)
        for axis, value in enumerate(half):
            if not 0.0 < value <= SHAPE_SIZE_BOUND:
                raise _refuse(
                    code,
                    f"{path}.half_sizes[{axis}] must be in (0, {SHAPE_SIZE_BOUND:g}], "
                    f"got {value!r}",
                    f"{path}.half_sizes[{axis}]",
                )
        rpy = _point(document.get("rpy", [0.0, 0.0, 0.0]), f"{path}.rpy", code, bound=100.0)
        return Box(name, _point(document["center"], f"{path}.center", code), half, rpy_matrix(rpy))
    normal = _point(document["normal"], f"{path}.normal", code)
    length = float(np.linalg.norm(normal))
    if not length >= LEAST_NORMAL:
        raise _refuse(
            code, f"{path}.normal must be nonzero, got {normal.tolist()}", f"{path}.normal"
        )
    return Plane(name, _point(document["point"], f"{path}.point", code), normal / length)


def _size(document: dict[str, Any], path: str, code: str) -> float:
    value = _number(document["radius"], f"{path}.radius", code)
    if not 0.0 < value <= SHAPE_SIZE_BOUND:
        raise _refuse(
            code,
            f"{path}.radius must be in (0, {SHAPE_SIZE_BOUND:g}], got {value!r}",
            f"{path}.radius",
        )
    return value


def _number(value: Any, path: str, code: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise _refuse(code, f"{path} must be a number, got {value!r}", path)
    if not math.isfinite(value):
        raise _refuse(code, f"{path} must be finite, got {value!r}", path)
    return float(value)


def _point(value: Any, path: str, code: str, bound: float = COORDINATE_BOUND) -> np.ndarray:
    if not isinstance(value, list | tuple | np.ndarray) or len(value) != 3:
        raise _refuse(code, f"{path} must be 3 numbers", path)
    if all(type(v) is float and -bound <= v <= bound for v in value):  # the common case
        return np.array(value, dtype=float)
    numbers = np.array([_number(v, f"{path}[{i}]", code) for i, v in enumerate(value)])
    far = np.flatnonzero(np.abs(numbers) > bound)
    if far.size:
        i = int(far[0])
        raise _refuse(
            code, f"{path}[{i}] must be within +-{bound:g}, got {numbers[i]!r}", f"{path}[{i}]"
        )
    return numbers


def _refuse(code: str, message: str, path: str) -> PlanningError:
    return PlanningError(code, message, {"field": path, "path": path})


def rpy_matrix(rpy: np.ndarray) -> np.ndarray:
    """Shape (3,) fixed-axis roll, pitch, yaw (rad) to a (3, 3) rotation ``Rz Ry Rx``."""
    roll, pitch, yaw = (float(v) for v in rpy)
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def matrix_to_rpy(rotation: np.ndarray) -> np.ndarray:
    """Shape (3,): a fixed-axis roll, pitch, yaw (rad) of the rotation (3, 3) ``Rz Ry Rx``."""
    pitch = math.asin(max(-1.0, min(1.0, -float(rotation[2, 0]))))
    if abs(math.cos(pitch)) > 1e-9:
        roll = math.atan2(float(rotation[2, 1]), float(rotation[2, 2]))
        yaw = math.atan2(float(rotation[1, 0]), float(rotation[0, 0]))
    else:  # gimbal lock: all of the turn about z
        roll = 0.0
        yaw = math.atan2(-float(rotation[0, 1]), float(rotation[1, 1]))
    return np.array([roll, pitch, yaw])


__all__ = [
    "COORDINATE_BOUND",
    "LEAST_NORMAL",
    "NAME_PATTERN",
    "SHAPE_SIZE_BOUND",
    "SHAPE_TYPES",
    "Box",
    "Capsule",
    "Plane",
    "Shape",
    "Sphere",
    "matrix_to_rpy",
    "rpy_matrix",
    "shape_document",
    "shapes_from_documents",
]
