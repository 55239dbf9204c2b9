"""Reading a URDF document: its links, joints and collision geometry (text in, no file access).

Parsed with the standard library's ``xml.etree.ElementTree``, chosen by measurement
(``bench/urdf_bench.py``; the figures: docs/urdf.md, "Figures"): it is faster than yourdfpy (a
kept URDF library) for what the import needs, and keeps the planner free of third-party
packages (yourdfpy brings lxml and trimesh). Only what the model needs is read: joints (type,
parent, child, origin, axis, limits) and each link's ``<collision>`` elements (box, cylinder,
sphere, mesh).

Frames follow URDF: a joint's frame is its ``origin`` (``xyz``, then fixed-axis ``rpy``,
``R = Rz(yaw) Ry(pitch) Rx(roll)``) in its parent link's frame; the child link's frame is the
joint frame turned by the joint value ``q`` (rad) about ``axis`` (a unit vector in the joint
frame, default ``1 0 0``). Lengths are in metres.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ElementTree
from dataclasses import dataclass

import numpy as np

from ._errors import invalid_model
from ._world import rpy_matrix

MOVABLE_TYPES = ("revolute", "continuous", "prismatic", "planar", "floating")
JOINT_TYPES = ("fixed", *MOVABLE_TYPES)
SHAPE_TAGS = ("box", "cylinder", "sphere", "mesh")
SMALLEST_AXIS = 1e-12
"""Shortest joint axis vector (URDF length-free units) still taken as a direction."""


@dataclass(frozen=True, eq=False)
class Geometry:
    """One ``<collision>`` element of a link.

    Attributes:
        kind: one of :data:`SHAPE_TAGS`.
        pose: shape (4, 4), the geometry's frame in its link's frame (m).
        size: box: full edge lengths (x, y, z); cylinder: (radius, length), along local z;
            sphere: (radius,); mesh: the scale (x, y, z). Metres.
        filename: a mesh's file name as written in the URDF, else ``""``.
        name: the element's ``name`` attribute, else ``""``.
        where: where it is in the document, for messages (``link 'x' collision[0]``).
    """

    kind: str
    pose: np.ndarray
    size: tuple[float, ...]
    filename: str
    name: str
    where: str


@dataclass(frozen=True, eq=False)
class Joint:
    """One ``<joint>``.

    Attributes:
        name, kind, parent, child: as in the URDF (``kind`` is the ``type`` attribute).
        origin: shape (4, 4), the joint frame in the parent link's frame (m).
        axis: shape (3,), unit, in the joint frame.
        lower, upper: position limits (rad), ``None`` when absent.
        velocity: velocity limit (rad/s), ``None`` when absent.
    """

    name: str
    kind: str
    parent: str
    child: str
    origin: np.ndarray
    axis: np.ndarray
    lower: float | None
    upper: float | None
    velocity: float | None

    def transform(self, q: float) -> np.ndarray:
        """Shape (4, 4): the child link's frame in the parent's, at joint value ``q`` (rad;
        ignored by a fixed joint)."""
        if self.kind == "fixed" or q == 0.0:
            return self.origin
        turn = np.eye(4)
        turn[:3, :3] = axis_rotation(self.axis, q)
        return self.origin @ turn


@dataclass(frozen=True, eq=False)
class Urdf:
    """A parsed URDF robot: ``collisions`` maps each link to its collision geometry; ``joints``
    keeps the document's order; ``root`` is the one link that is no joint's child."""

    name: str
    collisions: dict[str, tuple[Geometry, ...]]
    joints: tuple[Joint, ...]
    root: str

    def parent_joint(self, link: str) -> Joint | None:
        """The joint whose child is ``link``, ``None`` for the root."""
        return self._parents.get(link)

    def children(self, link: str) -> tuple[Joint, ...]:
        """The joints whose parent is ``link``, in document order."""
        return tuple(joint for joint in self.joints if joint.parent == link)

    @property
    def _parents(self) -> dict[str, Joint]:
        return {joint.child: joint for joint in self.joints}

    def path(self, ancestor: str, link: str) -> tuple[Joint, ...]:
        """The joints from ``ancestor`` down to ``link`` in order; raises ``INVALID_MODEL``
        naming both links when ``link`` is not below ``ancestor``."""
        for name in (ancestor, link):
            if name not in self.collisions:
                raise invalid_model(f"URDF {self.name!r} has no link {name!r}", link=name)
        parents = self._parents
        joints: list[Joint] = []
        current = link
        while current != ancestor:
            joint = parents.get(current)
            if joint is None:
                raise invalid_model(
                    f"link {link!r} is not below link {ancestor!r} in URDF {self.name!r}",
                    link=link,
                )
            joints.append(joint)
            current = joint.parent
        return tuple(reversed(joints))


def parse_urdf(text: str) -> Urdf:
    """Parse URDF text; raises ``INVALID_MODEL`` naming the element at fault."""
    try:
        robot = ElementTree.fromstring(text)
    except ElementTree.ParseError as error:
        raise invalid_model(f"URDF: not well-formed XML: {error}") from error
    if robot.tag != "robot":
        raise invalid_model(f"URDF: the root element is <{robot.tag}>, not <robot>")
    name = robot.get("name", "")
    collisions: dict[str, tuple[Geometry, ...]] = {}
    for link in robot.findall("link"):
        link_name = _required(link, "name", "<link>")
        if link_name in collisions:
            raise invalid_model(f"URDF: link {link_name!r} is defined twice", link=link_name)
        collisions[link_name] = tuple(
            _geometry(element, f"link {link_name!r} collision[{index}]")
            for index, element in enumerate(link.findall("collision"))
        )
    joints = tuple(_joint(element, collisions) for element in robot.findall("joint"))
    names = [joint.name for joint in joints]
    if len(set(names)) != len(names):
        twice = sorted({n for n in names if names.count(n) > 1})
        raise invalid_model(f"URDF: joint(s) {twice} defined twice")
    children = [joint.child for joint in joints]
    if len(set(children)) != len(children):
        twice = sorted({c for c in children if children.count(c) > 1})
        raise invalid_model(f"URDF: link(s) {twice} are the child of more than one joint")
    roots = [link for link in collisions if link not in set(children)]
    if len(roots) != 1:
        raise invalid_model(f"URDF: expected one root link (no joint's child), found {roots}")
    return Urdf(name=name or roots[0], collisions=collisions, joints=joints, root=roots[0])


def pose(xyz: np.ndarray, rpy: np.ndarray) -> np.ndarray:
    """Shape (4, 4): translation ``xyz`` (3,) then fixed-axis roll-pitch-yaw ``rpy`` (3,) rad."""
    transform = np.eye(4)
    transform[:3, :3] = rpy_matrix(rpy)
    transform[:3, 3] = xyz
    return transform


def axis_rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """Shape (3, 3): the rotation by ``angle`` (rad) about the unit vector ``axis`` (3,)."""
    x, y, z = (float(v) for v in axis)
    c, s = math.cos(angle), math.sin(angle)
    k = 1.0 - c
    return np.array(
        [
            [c + x * x * k, x * y * k - z * s, x * z * k + y * s],
            [y * x * k + z * s, c + y * y * k, y * z * k - x * s],
            [z * x * k - y * s, z * y * k + x * s, c + z * z * k],
        ]
    )


def matrix_to_rpy(rotation: np.ndarray) -> np.ndarray:
    """Shape (3,) fixed-axis roll, pitch, yaw (rad) of a (3, 3) rotation, ``R = Rz Ry Rx``.

    Yaw is taken first; pitch and roll then come from ``Rz(yaw)^T R`` (``Ry(pitch) Rx(roll)``),
    whose entries stay of order one, so the angles rebuild ``R`` to rounding even at and near
    pitch = +-pi/2 (where yaw and roll are one degree of freedom and yaw is taken as given)."""
    yaw = math.atan2(rotation[1, 0], rotation[0, 0])
    c, s = math.cos(yaw), math.sin(yaw)
    rest = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]]) @ rotation
    pitch = math.atan2(-rest[2, 0], rest[0, 0])
    roll = math.atan2(-rest[1, 2], rest[1, 1])
    return np.array([roll, pitch, yaw]) + 0.0  # no negative zeros


# --- elements -----------------------------------------------------------------------------------


def _required(element: ElementTree.Element, attribute: str, where: str) -> str:
    value = element.get(attribute)
    if not value:
        raise invalid_model(f"URDF: {where} has no {attribute!r} attribute")
    return value


def _numbers(text: str | None, count: int, where: str, default: tuple[float, ...]) -> np.ndarray:
    """``count`` finite numbers separated by spaces, or ``default`` when ``text`` is None."""
    if text is None:
        return np.array(default, dtype=float)
    try:
        values = [float(v) for v in text.split()]
    except ValueError as error:
        raise invalid_model(f"URDF: {where} = {text!r} is not {count} numbers") from error
    if len(values) != count or not all(math.isfinite(v) for v in values):
        raise invalid_model(f"URDF: {where} = {text!r} is not {count} finite numbers")
    return np.array(values)


def _origin(element: ElementTree.Element, where: str) -> np.ndarray:
    origin = element.find("origin")
    if origin is None:
        return np.eye(4)
    xyz = _numbers(origin.get("xyz"), 3, f"{where} <origin xyz>", (0.0, 0.0, 0.0))
    rpy = _numbers(origin.get("rpy"), 3, f"{where} <origin rpy>", (0.0, 0.0, 0.0))
    return pose(xyz, rpy)


def _geometry(element: ElementTree.Element, where: str) -> Geometry:
    geometry = element.find("geometry")
    shapes = [] if geometry is None else [child for child in geometry if child.tag in SHAPE_TAGS]
    if len(shapes) != 1:
        raise invalid_model(f"URDF: {where} needs one <geometry> of {list(SHAPE_TAGS)}")
    shape = shapes[0]
    tag = f"{where} <{shape.tag}>"
    filename = ""
    if shape.tag == "box":
        size = tuple(_numbers(shape.get("size"), 3, f"{tag} size", ()))
    elif shape.tag == "cylinder":
        size = (_length(shape, "radius", tag), _length(shape, "length", tag))
    elif shape.tag == "sphere":
        size = (_length(shape, "radius", tag),)
    else:
        filename = _required(shape, "filename", tag)
        size = tuple(_numbers(shape.get("scale"), 3, f"{tag} scale", (1.0, 1.0, 1.0)))
    if shape.tag != "mesh" and not all(v > 0 for v in size):
        raise invalid_model(f"URDF: {tag} sizes must be positive, got {list(size)}")
    return Geometry(
        kind=shape.tag,
        pose=_origin(element, where),
        size=size,
        filename=filename,
        name=element.get("name", ""),
        where=where,
    )


def _length(element: ElementTree.Element, attribute: str, where: str) -> float:
    return float(_numbers(element.get(attribute), 1, f"{where} {attribute}", ())[0])


def _joint(element: ElementTree.Element, links: dict[str, tuple[Geometry, ...]]) -> Joint:
    name = _required(element, "name", "<joint>")
    where = f"joint {name!r}"
    kind = _required(element, "type", where)
    if kind not in JOINT_TYPES:
        raise invalid_model(f"URDF: {where} has unknown type {kind!r}", joint=name)
    ends = {}
    for end in ("parent", "child"):
        tag = element.find(end)
        link = "" if tag is None else tag.get("link", "")
        if link not in links:
            raise invalid_model(f"URDF: {where} <{end} link={link!r}> names no link", joint=name)
        ends[end] = link
    axis_tag = element.find("axis")
    axis = _numbers(
        None if axis_tag is None else axis_tag.get("xyz"), 3, f"{where} <axis xyz>", (1, 0, 0)
    )
    length = float(np.linalg.norm(axis))
    if kind != "fixed" and length < SMALLEST_AXIS:
        raise invalid_model(f"URDF: {where} <axis xyz> is the zero vector", joint=name)
    limit = element.find("limit")
    bounds = {}
    for attribute in ("lower", "upper", "velocity"):
        text = None if limit is None else limit.get(attribute)
        bounds[attribute] = (
            None
            if text is None
            else float(_numbers(text, 1, f"{where} <limit {attribute}>", ())[0])
        )
    return Joint(
        name=name,
        kind=kind,
        parent=ends["parent"],
        child=ends["child"],
        origin=_origin(element, where),
        axis=axis / length if length >= SMALLEST_AXIS else np.array([1.0, 0.0, 0.0]),
        lower=bounds["lower"],
        upper=bounds["upper"],
        velocity=bounds["velocity"],
    )


__all__ = [
    "JOINT_TYPES",
    "MOVABLE_TYPES",
    "SHAPE_TAGS",
    "SMALLEST_AXIS",
    "Geometry",
    "Joint",
    "Urdf",
    "axis_rotation",
    "matrix_to_rpy",
    "parse_urdf",
    "pose",
]
