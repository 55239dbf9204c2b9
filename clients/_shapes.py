"""Shapes of a plan request's world: small typed helpers that build the contract's shape objects.

A shape on the wire is a JSON object tagged by ``"type"`` (contract version 2)::

    {"type": "sphere",  "name": N, "center": [x, y, z], "radius": r}
    {"type": "capsule", "name": N, "a": [x, y, z], "b": [x, y, z], "radius": r}
    {"type": "box",     "name": N, "center": [x, y, z], "half_sizes": [hx, hy, hz],
                        "rpy": [roll, pitch, yaw]}
    {"type": "plane",   "name": N, "point": [x, y, z], "normal": [nx, ny, nz]}

Lengths are in the model's units, angles in rad. A box's ``rpy`` is fixed-axis roll-pitch-yaw as
in URDF (R = Rz(yaw) Ry(pitch) Rx(roll)); a plane is a half-space whose solid side is where the
normal points away from: {x : (x - point) . normal <= 0}. Request obstacles are in the model's
world frame; held objects in their arm's flange frame (no planes there).

:class:`Sphere`, :class:`Capsule`, :class:`Box` and :class:`Plane` only build these objects
(:meth:`to_document`): every value is turned into plain floats (numpy arrays and scalars
included) and nothing else is checked here; the service validates sizes, names and counts and
answers ``INVALID_INPUT`` naming the field path (e.g. ``$.obstacles[3].radius``). Plain mappings
of the same form are accepted wherever a shape is.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

Vector = Sequence[float]
"""Three numbers (a list, a tuple, a numpy array of shape (3,))."""


@runtime_checkable
class Shape(Protocol):
    """Anything that builds a contract shape object."""

    def to_document(self) -> dict[str, Any]:
        """The shape as the contract's JSON object."""
        ...


@dataclass(frozen=True)
class Sphere:
    """A ball: ``center`` (3,) and ``radius``, model units."""

    name: str
    center: Vector
    radius: float

    def to_document(self) -> dict[str, Any]:
        """``{"type": "sphere", "name", "center", "radius"}``."""
        return {
            "type": "sphere",
            "name": self.name,
            "center": _vector(self.center),
            "radius": float(self.radius),
        }


@dataclass(frozen=True)
class Capsule:
    """The segment ``a``-``b`` (each (3,)) swept by a ball of ``radius``, model units."""

    name: str
    a: Vector
    b: Vector
    radius: float

    def to_document(self) -> dict[str, Any]:
        """``{"type": "capsule", "name", "a", "b", "radius"}``."""
        return {
            "type": "capsule",
            "name": self.name,
            "a": _vector(self.a),
            "b": _vector(self.b),
            "radius": float(self.radius),
        }


@dataclass(frozen=True)
class Box:
    """A box: ``center`` (3,), ``half_sizes`` (3,) along its own axes, model units, turned by
    fixed-axis ``rpy`` (3,), rad (default: aligned with the frame)."""

    name: str
    center: Vector
    half_sizes: Vector
    rpy: Vector = (0.0, 0.0, 0.0)

    def to_document(self) -> dict[str, Any]:
        """``{"type": "box", "name", "center", "half_sizes", "rpy"}``."""
        return {
            "type": "box",
            "name": self.name,
            "center": _vector(self.center),
            "half_sizes": _vector(self.half_sizes),
            "rpy": _vector(self.rpy),
        }


@dataclass(frozen=True)
class Plane:
    """A half-space: solid below the plane through ``point`` (3,) of ``normal`` (3,, nonzero,
    pointing to the free side)."""

    name: str
    point: Vector
    normal: Vector

    def to_document(self) -> dict[str, Any]:
        """``{"type": "plane", "name", "point", "normal"}``."""
        return {
            "type": "plane",
            "name": self.name,
            "point": _vector(self.point),
            "normal": _vector(self.normal),
        }


def shape_document(shape: Shape | Mapping[str, Any], where: str) -> dict[str, Any]:
    """The contract object of a helper or of a mapping (values made plain: numpy arrays become
    lists of floats). ``where`` names the argument in a ``TypeError`` for anything else."""
    if isinstance(shape, Shape):
        return shape.to_document()
    if isinstance(shape, Mapping):
        return {str(key): _plain(value) for key, value in shape.items()}
    raise TypeError(
        f"{where}: expected a Sphere, Capsule, Box or Plane, or a mapping with a 'type', "
        f"got {type(shape).__name__}"
    )


def shape_documents(
    shapes: Iterable[Shape | Mapping[str, Any]], where: str
) -> list[dict[str, Any]]:
    """:func:`shape_document` of each shape; ``where[i]`` names a bad entry."""
    if isinstance(shapes, str | bytes | Mapping | Shape) or not isinstance(shapes, Iterable):
        raise TypeError(f"{where}: expected a sequence of shapes, got {type(shapes).__name__}")
    return [shape_document(shape, f"{where}[{i}]") for i, shape in enumerate(shapes)]


@runtime_checkable
class _ArrayLike(Protocol):
    def tolist(self) -> Any: ...


def _vector(values: Vector) -> list[float]:
    """Plain floats from any sequence of numbers (the service checks there are three)."""
    return [float(v) for v in values]


def _plain(value: Any) -> Any:
    """``value`` with numpy arrays and scalars turned into lists and Python numbers."""
    if isinstance(value, _ArrayLike):
        return value.tolist()
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    return value


__all__ = ["Box", "Capsule", "Plane", "Shape", "Sphere", "shape_document", "shape_documents"]
