"""The robot model: two 7-DOF S-R-S arms described by standard Denavit-Hartenberg rows.

The model document (design section 3) is the single exchange format::

    {"name", "units", "safety_distance", "joint_names": [14],
     "arms": [{"name", "base": {"xyz": [3], "rpy": [3]},
               "dh": [[a, alpha, d, theta_offset] x 7],
               "position_limits": [[lo, hi] x 7], "velocity_limits": [7],
               "acceleration_limits": [7],
               "links": [{"name", "start": {"frame", "xyz"}, "end": {"frame", "xyz"},
                          "radius"} x 1..16],
               "tool": [shape] (optional), "tool_frame": {"xyz": [3], "rpy": [3]} (optional),
               "min_hand_forearm_angle" (optional)} x 2],
     "world": [shape] (optional), "allowed_contacts": [[body id, body id]] (optional)}

``safety_distance`` is the least allowed surface gap (model units, >= 0) between any two
checked bodies. A link is a capsule: the segment between a point of frame ``start.frame`` and a
point of frame ``end.frame`` (0 the base frame, k the frame after DH row k, 7 the flange; ``xyz``
an offset in that frame, default 0) swept by a ball of ``radius``. ``tool`` shapes (sphere,
capsule, box; :mod:`._world`) are in the flange frame, ``world`` shapes in the world frame. Body
ids are ``<arm>.<link>``, ``<arm>.tool.<name>``, ``<arm>.held.<name>``, ``world.<name>`` and
``obstacle.<name>``; ``allowed_contacts`` lists pairs that are never checked. ``tool_frame`` is
the pose of the arm's tool frame (the frame a pose goal places, e.g. between gripper fingers) in
the flange frame; absent, the tool frame is the flange.

Version 1 documents (``link_radius`` per arm instead of ``links``) still load: each arm gets
the capsules column (frame 0 -> 1), upper_arm (2 -> 3), forearm (3 -> 5) and hand (5 -> 7) of
radius ``link_radius``, and the gap becomes ``max(0, safety_distance - 2 link_radius)`` (the
old axis distance for equal radii); no world, no tool. An arm with both is refused.

Lengths are in ``units`` (metres for real robots), angles in rad, velocities in rad/s and
accelerations in rad/s^2. ``dh`` is standard (distal) DH: ``T_i = Rz(theta_i) Tz(d_i) Tx(a_i)
Rx(alpha_i)`` with ``theta_i = q_i + theta_offset_i``. ``rpy`` is fixed-axis roll-pitch-yaw as in
URDF (``R = Rz(yaw) Ry(pitch) Rx(roll)``).

``min_hand_forearm_angle`` (rad, in (0, pi]) is an arm's least allowed angle between its forearm
and its hand: pi minus the angle between the forearm direction (elbow -> wrist) and the hand
direction (wrist -> hand end); pi is a straight wrist. The paper's rule for a human wrist is
pi/2. Absent, the arm has no such limit beyond its joint limits.

An S-R-S arm here has every ``a = 0``, ``d`` of rows 2, 4 and 6 zero (so joints 1-3 meet at the
shoulder and joints 5-7 at the wrist), ``|alpha| = pi/2`` on rows 1-6, and positive upper-arm
(``d_3``), forearm (``d_5``) and hand (``d_7``) lengths. Any other model is refused with an error
naming the arm, the row and the field.
"""

from __future__ import annotations

import json
import math
import re
import tomllib
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from ._errors import INVALID_MODEL, invalid_model
from ._layout import ARM_COUNT, JOINT_COUNT, JOINTS_PER_ARM
from ._world import Shape, rpy_matrix, shape_document, shapes_from_documents

DH_FIELDS = ("a", "alpha", "d", "theta_offset")

SRS_LENGTH_TOLERANCE = 1e-9
"""Largest |a| or |d| (model length units) still taken as zero by the S-R-S check."""
SRS_ANGLE_TOLERANCE = 1e-9
"""Largest deviation (rad) of |alpha| from pi/2 still accepted by the S-R-S check."""
MAX_LINKS = 16
"""Most link capsules per arm."""
MAX_TOOL_SHAPES = 16
"""Most tool shapes per arm."""
MAX_WORLD_SHAPES = 256
"""Most shapes in a model's surroundings."""
FLANGE_FRAME = 7
"""The frame of tools and held objects (after the last DH row)."""
LINK_NAME = re.compile(r"[A-Za-z0-9_]+")
"""A link's name."""
VERSION_1_LINKS = (("column", 0, 1), ("upper_arm", 2, 3), ("forearm", 3, 5), ("hand", 5, 7))
"""The capsules a version 1 arm document gets: name, start frame, end frame."""


@dataclass(frozen=True, eq=False)
class Link:
    """A capsule of an arm: the segment from ``start_xyz`` in frame ``start_frame`` to
    ``end_xyz`` in frame ``end_frame`` (frames 0-7, offsets (3,) model units) swept by a ball of
    ``radius`` (model units)."""

    name: str
    start_frame: int
    start_xyz: np.ndarray
    end_frame: int
    end_xyz: np.ndarray
    radius: float

    def to_document(self) -> dict[str, Any]:
        """The link's part of the model document."""
        return {
            "name": self.name,
            "start": {"frame": self.start_frame, "xyz": self.start_xyz.tolist()},
            "end": {"frame": self.end_frame, "xyz": self.end_xyz.tolist()},
            "radius": self.radius,
        }


@dataclass(frozen=True, eq=False)
class ArmModel:
    """One S-R-S arm.

    Attributes:
        name: the arm's name, e.g. ``"left"``.
        base_xyz: shape (3,), base origin in the world frame, model units.
        base_rpy: shape (3,), fixed-axis roll, pitch, yaw of the base frame, rad.
        dh: shape (7, 4), rows ``[a, alpha, d, theta_offset]``.
        position_limits: shape (7, 2), ``[lo, hi]`` per joint, rad.
        velocity_limits: shape (7,), rad/s.
        acceleration_limits: shape (7,), rad/s^2.
        links: the arm's capsules along its chain, in order (consecutive ones touch).
        min_hand_forearm_angle: least allowed hand-forearm angle, rad, in (0, pi]; ``None``:
            no limit beyond the joint limits.
        tool: shapes fixed to the flange (frame 7), no planes.
        tool_frame: the tool frame in the flange frame as (xyz (3,) model units, fixed-axis
            rpy (3,) rad); ``None``: the flange itself.
    """

    name: str
    base_xyz: np.ndarray
    base_rpy: np.ndarray
    dh: np.ndarray
    position_limits: np.ndarray
    velocity_limits: np.ndarray
    acceleration_limits: np.ndarray
    links: tuple[Link, ...]
    min_hand_forearm_angle: float | None = None
    tool: tuple[Shape, ...] = ()
    tool_frame: tuple[np.ndarray, np.ndarray] | None = None

    @cached_property
    def tool_transform(self) -> np.ndarray:
        """Shape (4, 4): the tool frame in the flange frame (identity without ``tool_frame``)."""
        T = np.eye(4)
        if self.tool_frame is not None:
            T[:3, :3] = rpy_matrix(self.tool_frame[1])
            T[:3, 3] = self.tool_frame[0]
        return T

    @property
    def link_radius(self) -> float:
        """The largest link radius, model units (for drawings that show one radius)."""
        return max(link.radius for link in self.links)

    @cached_property
    def base_rotation(self) -> np.ndarray:
        """Shape (3, 3): rotation of the base frame in the world frame."""
        return rpy_matrix(self.base_rpy)

    @property
    def shoulder_offset(self) -> float:
        """Distance from the base origin to the shoulder along the first joint axis (d_1)."""
        return float(self.dh[0, 2])

    @property
    def upper_arm(self) -> float:
        """Shoulder-elbow length (d_3), model units: the paper's ``s``."""
        return float(self.dh[2, 2])

    @property
    def forearm(self) -> float:
        """Elbow-wrist length (d_5), model units: the paper's ``f``."""
        return float(self.dh[4, 2])

    @property
    def hand(self) -> float:
        """Wrist-hand-end length (d_7), model units: the paper's ``h``."""
        return float(self.dh[6, 2])

    @cached_property
    def shoulder(self) -> np.ndarray:
        """Shape (3,): the shoulder point in the world frame (fixed for an S-R-S arm)."""
        return self.base_xyz + self.base_rotation[:, 2] * self.shoulder_offset

    def to_document(self) -> dict[str, Any]:
        """The arm's part of the model document (plain lists and floats)."""
        document: dict[str, Any] = {
            "name": self.name,
            "base": {"xyz": self.base_xyz.tolist(), "rpy": self.base_rpy.tolist()},
            "dh": self.dh.tolist(),
            "position_limits": self.position_limits.tolist(),
            "velocity_limits": self.velocity_limits.tolist(),
            "acceleration_limits": self.acceleration_limits.tolist(),
            "links": [link.to_document() for link in self.links],
        }
        if self.tool:
            document["tool"] = [shape_document(shape) for shape in self.tool]
        if self.tool_frame is not None:
            xyz, rpy = self.tool_frame
            document["tool_frame"] = {"xyz": xyz.tolist(), "rpy": rpy.tolist()}
        if self.min_hand_forearm_angle is not None:
            document["min_hand_forearm_angle"] = self.min_hand_forearm_angle
        return document


@dataclass(frozen=True, eq=False)
class RobotModel:
    """Two S-R-S arms sharing one world frame.

    Attributes:
        name: model name.
        units: the length unit of every length in the model (``"m"`` for real robots).
        safety_distance: least allowed surface gap between any two checked bodies, model
            units (>= 0).
        joint_names: 14 names, the first arm's 7 joints then the second's.
        arms: the two arms.
        world: the robot's surroundings, world frame.
        allowed_contacts: pairs of body ids never checked (parts that touch by design).
    """

    name: str
    units: str
    safety_distance: float
    joint_names: tuple[str, ...]
    arms: tuple[ArmModel, ArmModel]
    world: tuple[Shape, ...] = ()
    allowed_contacts: tuple[tuple[str, str], ...] = ()

    @cached_property
    def position_limits(self) -> np.ndarray:
        """Shape (14, 2), rad (read-only, computed once)."""
        return _read_only(np.vstack([arm.position_limits for arm in self.arms]))

    @cached_property
    def velocity_limits(self) -> np.ndarray:
        """Shape (14,), rad/s (read-only, computed once)."""
        return _read_only(np.concatenate([arm.velocity_limits for arm in self.arms]))

    @cached_property
    def acceleration_limits(self) -> np.ndarray:
        """Shape (14,), rad/s^2 (read-only, computed once)."""
        return _read_only(np.concatenate([arm.acceleration_limits for arm in self.arms]))

    @cached_property
    def dh_rows(self) -> np.ndarray:
        """Shape (2, 7, 4): both arms' DH rows ``[a, alpha, d, theta_offset]`` (read-only)."""
        return _read_only(np.stack([arm.dh for arm in self.arms]))

    @cached_property
    def base_frames(self) -> np.ndarray:
        """Shape (2, 4, 4): both arms' base frames in the world frame (read-only)."""
        frames = np.zeros((ARM_COUNT, 4, 4))
        for frame, arm in zip(frames, self.arms, strict=True):
            frame[:3, :3] = arm.base_rotation
            frame[:3, 3] = arm.base_xyz
            frame[3, 3] = 1.0
        return _read_only(frames)

    @cached_property
    def joint_reach(self) -> np.ndarray:
        """Shape (14,), model units: the chain length (sum of ``|d|``) beyond each joint's frame
        origin, the farthest any point of the arm is from that joint's axis (read-only)."""
        reach: list[float] = []
        for arm in self.arms:
            d = np.abs(arm.dh[:, 2])
            reach.extend(float(d[j:].sum()) for j in range(JOINTS_PER_ARM))
        return _read_only(np.array(reach))

    def to_document(self) -> dict[str, Any]:
        """The model document of design section 3."""
        return {
            "name": self.name,
            "units": self.units,
            "safety_distance": self.safety_distance,
            "joint_names": list(self.joint_names),
            "arms": [arm.to_document() for arm in self.arms],
            "world": [shape_document(shape) for shape in self.world],
            "allowed_contacts": [list(pair) for pair in self.allowed_contacts],
        }

    @classmethod
    def from_document(cls, document: Any) -> RobotModel:
        """Validate a model document and build the model; raises ``INVALID_MODEL``."""
        return _parse_model(document)


def _read_only(array: np.ndarray) -> np.ndarray:
    """``array``, marked read-only: a model's cached arrays are shared by every caller."""
    array.setflags(write=False)
    return array


def load_model(path: str | Path) -> RobotModel:
    """Load a model document from a ``.json`` or ``.toml`` file."""
    path = Path(path)
    text = path.read_text(encoding="utf-8")
    try:
        document = tomllib.loads(text) if path.suffix.lower() == ".toml" else json.loads(text)
    except (ValueError, tomllib.TOMLDecodeError) as error:
        raise invalid_model(
            f"{path.name}: not valid {path.suffix[1:] or 'JSON'}: {error}"
        ) from error
    return RobotModel.from_document(document)


# --- validation -------------------------------------------------------------------------------


def _parse_model(document: Any) -> RobotModel:
    if not isinstance(document, dict):
        raise invalid_model("the model document must be an object", path="$")
    fields = {
        "name",
        "units",
        "safety_distance",
        "joint_names",
        "arms",
        "world",
        "allowed_contacts",
    }
    unknown = set(document) - fields
    if unknown:
        raise invalid_model(f"unknown model field(s) {sorted(unknown)}", path="$")
    name = _string(document, "name", "$")
    units = _string(document, "units", "$")
    safety = _number(document.get("safety_distance"), "$.safety_distance")
    arms_doc = document.get("arms")
    if not isinstance(arms_doc, list) or len(arms_doc) != ARM_COUNT:
        raise invalid_model(f"$.arms must list exactly {ARM_COUNT} arms", path="$.arms")
    version_1 = _is_version_1(document, arms_doc)
    if version_1:
        safety = _positive(safety, "$.safety_distance")
    elif not safety >= 0:
        raise invalid_model(
            f"$.safety_distance (the least surface gap) must be >= 0, got {safety!r}",
            path="$.safety_distance",
        )
    arms = (_parse_arm(arms_doc[0], 0), _parse_arm(arms_doc[1], 1))  # ARM_COUNT, checked above
    if version_1:
        radii = [float(arm["link_radius"]) for arm in arms_doc]
        safety = max(0.0, safety - sum(radii))
    names = document.get("joint_names")
    count = JOINT_COUNT
    if (
        not isinstance(names, list)
        or len(names) != count
        or not all(isinstance(n, str) and n for n in names)
    ):
        raise invalid_model(
            f"$.joint_names must list {count} non-empty names", path="$.joint_names"
        )
    if len(set(names)) != count:
        raise invalid_model("$.joint_names must be unique", path="$.joint_names")
    if arms[0].name == arms[1].name:
        raise invalid_model("the two arms must have different names", path="$.arms")
    world = shapes_from_documents(
        document.get("world", []), "$.world", True, INVALID_MODEL, MAX_WORLD_SHAPES
    )
    allowed = _allowed_contacts(document.get("allowed_contacts", []), arms, world)
    return RobotModel(
        name=name,
        units=units,
        safety_distance=safety,
        joint_names=tuple(names),
        arms=arms,
        world=world,
        allowed_contacts=allowed,
    )


def _is_version_1(document: dict[str, Any], arms: list[Any]) -> bool:
    """Whether the document is version 1 (every arm has ``link_radius`` and no ``links``);
    refuses an arm with both and a document that mixes the two forms."""
    forms = []
    for index, arm in enumerate(arms):
        if not isinstance(arm, dict):
            raise invalid_model(f"$.arms[{index}] must be an object", path=f"$.arms[{index}]")
        if "link_radius" in arm and "links" in arm:
            raise invalid_model(
                f"$.arms[{index}] has both link_radius (version 1) and links (version 2); "
                "give links only",
                path=f"$.arms[{index}].link_radius",
            )
        forms.append("link_radius" in arm)
    if forms[0] != forms[1]:
        raise invalid_model(
            "one arm has link_radius (version 1), the other links (version 2); give links in both",
            path="$.arms",
        )
    if forms[0] and ("world" in document or "allowed_contacts" in document):
        raise invalid_model(
            "a version 1 document (link_radius) cannot have world or allowed_contacts; give "
            "links instead of link_radius",
            path="$.arms[0].link_radius",
        )
    return forms[0]


def body_ids(arms: tuple[ArmModel, ...] | list[ArmModel], world: tuple[Shape, ...]) -> set[str]:
    """The ids of the model's bodies (links, tools, surroundings)."""
    ids = {f"world.{shape.name}" for shape in world}
    for arm in arms:
        ids.update(f"{arm.name}.{link.name}" for link in arm.links)
        ids.update(f"{arm.name}.tool.{shape.name}" for shape in arm.tool)
    return ids


def _allowed_contacts(
    value: Any, arms: tuple[ArmModel, ...], world: tuple[Shape, ...]
) -> tuple[tuple[str, str], ...]:
    """The model's ``allowed_contacts``: pairs of known body ids (held objects' ids, known only
    per request, may be named as ``<arm>.held.<name>``)."""
    if not isinstance(value, list):
        raise invalid_model(
            "$.allowed_contacts must be a list of [id, id] pairs", path="$.allowed_contacts"
        )
    known = body_ids(arms, world)
    held = tuple(f"{arm.name}.held." for arm in arms)
    pairs = []
    for index, pair in enumerate(value):
        path = f"$.allowed_contacts[{index}]"
        if (
            not isinstance(pair, list | tuple)
            or len(pair) != 2
            or not all(isinstance(v, str) for v in pair)
        ):
            raise invalid_model(f"{path} must be two body ids", path=path)
        for k, body in enumerate(pair):
            if body not in known and not body.startswith(held):
                raise invalid_model(
                    f"{path}[{k}]: unknown body {body!r} (ids: <arm>.<link>, <arm>.tool.<name>, "
                    "<arm>.held.<name>, world.<name>)",
                    path=f"{path}[{k}]",
                )
        if pair[0] == pair[1]:
            raise invalid_model(f"{path}: a body against itself", path=path)
        pairs.append((pair[0], pair[1]))
    return tuple(pairs)


def _parse_arm(document: Any, index: int) -> ArmModel:
    where = f"$.arms[{index}]"
    if not isinstance(document, dict):
        raise invalid_model(f"{where} must be an object", path=where)
    allowed = {
        "name",
        "base",
        "dh",
        "position_limits",
        "velocity_limits",
        "acceleration_limits",
        "link_radius",
        "links",
        "tool",
        "tool_frame",
        "min_hand_forearm_angle",
    }
    unknown = set(document) - allowed
    if unknown:
        raise invalid_model(f"{where}: unknown field(s) {sorted(unknown)}", path=where)
    name = _string(document, "name", where)
    label = f"{where} ({name!r})"
    base = document.get("base")
    if not isinstance(base, dict) or set(base) != {"xyz", "rpy"}:
        raise invalid_model(
            f"{label}.base must be {{'xyz': [3], 'rpy': [3]}}", path=f"{where}.base"
        )
    xyz = _array(base["xyz"], (3,), f"{label}.base.xyz", f"{where}.base.xyz")
    rpy = _array(base["rpy"], (3,), f"{label}.base.rpy", f"{where}.base.rpy")
    dh = _array(document.get("dh"), (JOINTS_PER_ARM, 4), f"{label}.dh", f"{where}.dh")
    _check_srs(dh, label, where)
    limits = _array(
        document.get("position_limits"),
        (JOINTS_PER_ARM, 2),
        f"{label}.position_limits",
        f"{where}.position_limits",
    )
    for row, (lo, hi) in enumerate(limits):
        if not lo < hi:
            raise invalid_model(
                f"{label}.position_limits[{row}] (joint {row + 1}): lower limit {lo} is not below "
                f"upper limit {hi}",
                path=f"{where}.position_limits[{row}]",
            )
    velocity = _array(
        document.get("velocity_limits"),
        (JOINTS_PER_ARM,),
        f"{label}.velocity_limits",
        f"{where}.velocity_limits",
    )
    acceleration = _array(
        document.get("acceleration_limits"),
        (JOINTS_PER_ARM,),
        f"{label}.acceleration_limits",
        f"{where}.acceleration_limits",
    )
    for field, values in (("velocity_limits", velocity), ("acceleration_limits", acceleration)):
        for row, value in enumerate(values):
            _positive(value, f"{label}.{field}[{row}] (joint {row + 1})", f"{where}.{field}[{row}]")
    if "link_radius" in document:
        radius = _positive(
            _number(document.get("link_radius"), f"{label}.link_radius", f"{where}.link_radius"),
            f"{label}.link_radius",
            f"{where}.link_radius",
        )
        links = tuple(
            Link(link, start, np.zeros(3), end, np.zeros(3), radius)
            for link, start, end in VERSION_1_LINKS
        )
    else:
        links = _links(document.get("links"), label, where)
    tool = shapes_from_documents(
        document.get("tool", []), f"{where}.tool", False, INVALID_MODEL, MAX_TOOL_SHAPES
    )
    hand_limit = _hand_forearm_limit(document, label, where)
    tool_frame = _tool_frame(document.get("tool_frame"), label, where)
    return ArmModel(
        name=name,
        base_xyz=xyz,
        base_rpy=rpy,
        dh=dh,
        position_limits=limits,
        velocity_limits=velocity,
        acceleration_limits=acceleration,
        links=links,
        min_hand_forearm_angle=hand_limit,
        tool=tool,
        tool_frame=tool_frame,
    )


TOOL_FRAME_BOUND = 1e6
"""Largest |coordinate| (model units) of a tool frame's origin in the flange frame."""
TOOL_FRAME_ANGLE_BOUND = 100.0
"""Largest |roll|, |pitch| or |yaw| (rad) of a tool frame."""


def _tool_frame(value: Any, label: str, where: str) -> tuple[np.ndarray, np.ndarray] | None:
    """An arm's optional ``tool_frame`` ``{"xyz": [3], "rpy": [3]}`` (flange frame)."""
    if value is None:
        return None
    path = f"{where}.tool_frame"
    if not isinstance(value, dict) or set(value) != {"xyz", "rpy"}:
        raise invalid_model(f"{label}.tool_frame must be {{'xyz': [3], 'rpy': [3]}}", path=path)
    xyz = _array(value["xyz"], (3,), f"{label}.tool_frame.xyz", f"{path}.xyz")
    rpy = _array(value["rpy"], (3,), f"{label}.tool_frame.rpy", f"{path}.rpy")
    if bool((np.abs(xyz) > TOOL_FRAME_BOUND).any()):
        raise invalid_model(f"{path}.xyz must be within +-{TOOL_FRAME_BOUND:g}", path=f"{path}.xyz")
    if bool((np.abs(rpy) > TOOL_FRAME_ANGLE_BOUND).any()):
        raise invalid_model(
            f"{path}.rpy must be within +-{TOOL_FRAME_ANGLE_BOUND:g} rad", path=f"{path}.rpy"
        )
    return _read_only(xyz), _read_only(rpy)


def _links(value: Any, label: str, where: str) -> tuple[Link, ...]:
    """An arm's ``links``: 1-16 capsules with unique names."""
    path = f"{where}.links"
    if not isinstance(value, list) or not 1 <= len(value) <= MAX_LINKS:
        raise invalid_model(f"{label}.links must list 1 to {MAX_LINKS} capsules", path=path)
    links: list[Link] = []
    for index, document in enumerate(value):
        at = f"{path}[{index}]"
        if not isinstance(document, dict) or set(document) - {"name", "start", "end", "radius"}:
            raise invalid_model(
                f"{at} must be {{'name', 'start': {{'frame', 'xyz'}}, 'end': {{...}}, 'radius'}}",
                path=at,
            )
        name = document.get("name")
        if not isinstance(name, str) or LINK_NAME.fullmatch(name) is None:
            raise invalid_model(
                f"{at}.name must be a name of [A-Za-z0-9_], got {name!r}", path=f"{at}.name"
            )
        if any(link.name == name for link in links):
            raise invalid_model(f"{at}.name {name!r} is used twice", path=f"{at}.name")
        start_frame, start_xyz = _link_end(document.get("start"), f"{at}.start")
        end_frame, end_xyz = _link_end(document.get("end"), f"{at}.end")
        radius = _number(document.get("radius"), f"{at}.radius")
        if not 0 < radius <= 1e4:
            raise invalid_model(
                f"{at}.radius must be in (0, 1e4], got {radius!r}", path=f"{at}.radius"
            )
        links.append(Link(name, start_frame, start_xyz, end_frame, end_xyz, radius))
    return tuple(links)


def _link_end(value: Any, path: str) -> tuple[int, np.ndarray]:
    """A link end ``{"frame": 0..7, "xyz": [3] (optional)}``."""
    if not isinstance(value, dict) or "frame" not in value or set(value) - {"frame", "xyz"}:
        raise invalid_model(f"{path} must be {{'frame': 0..7, 'xyz': [3]}}", path=path)
    frame = value["frame"]
    if isinstance(frame, bool) or not isinstance(frame, int) or not 0 <= frame <= FLANGE_FRAME:
        raise invalid_model(
            f"{path}.frame must be an integer 0..7, got {frame!r}", path=f"{path}.frame"
        )
    xyz = _array(value.get("xyz", [0.0, 0.0, 0.0]), (3,), f"{path}.xyz")
    if bool((np.abs(xyz) > 1e6).any()):
        raise invalid_model(f"{path}.xyz must be within +-1e6", path=f"{path}.xyz")
    return frame, xyz


def _hand_forearm_limit(document: dict[str, Any], label: str, where: str) -> float | None:
    """The optional ``min_hand_forearm_angle`` of an arm document: rad in (0, pi], or ``None``."""
    if "min_hand_forearm_angle" not in document:
        return None
    field = f"{label}.min_hand_forearm_angle"
    path = f"{where}.min_hand_forearm_angle"
    value = _number(document["min_hand_forearm_angle"], field, path)
    if not 0.0 < value <= math.pi:
        raise invalid_model(f"{field} must be in (0, pi] rad, got {value!r}", path=path)
    return value


def _check_srs(dh: np.ndarray, label: str, where: str) -> None:
    """Refuse DH rows that do not describe an S-R-S arm, naming row and field."""

    def refuse(row: int, field: str, why: str) -> None:
        raise invalid_model(
            f"{label}.dh[{row}] (joint {row + 1}) {field} = "
            f"{float(dh[row, DH_FIELDS.index(field)])!r}: "
            f"{why} for an S-R-S arm",
            path=f"{where}.dh[{row}]",
            field=field,
        )

    for row in range(JOINTS_PER_ARM):
        if abs(dh[row, 0]) > SRS_LENGTH_TOLERANCE:
            refuse(row, "a", "must be 0")
    for row in (1, 3, 5):
        if abs(dh[row, 2]) > SRS_LENGTH_TOLERANCE:
            refuse(row, "d", "must be 0 (joint axes must meet at the shoulder, elbow and wrist)")
    for row in range(6):
        if abs(abs(dh[row, 1]) - math.pi / 2) > SRS_ANGLE_TOLERANCE:
            refuse(row, "alpha", "must be +pi/2 or -pi/2")
    if dh[0, 2] < 0:
        refuse(0, "d", "must not be negative")
    for row, what in ((2, "upper arm"), (4, "forearm"), (6, "hand")):
        if dh[row, 2] <= SRS_LENGTH_TOLERANCE:
            refuse(row, "d", f"the {what} length must be positive")


def _string(document: dict[str, Any], key: str, where: str) -> str:
    value = document.get(key)
    if not isinstance(value, str) or not value:
        raise invalid_model(f"{where}.{key} must be a non-empty string", path=f"{where}.{key}")
    return value


def _number(value: Any, where: str, path: str | None = None) -> float:
    """``where`` names the value in the message; ``path`` (default ``where``) is the JSON path."""
    path = where if path is None else path
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise invalid_model(f"{where} must be a number, got {value!r}", path=path)
    if not math.isfinite(value):
        raise invalid_model(f"{where} must be finite, got {value!r}", path=path)
    return float(value)


def _positive(value: float, where: str, path: str | None = None) -> float:
    """``where`` names the value in the message; ``path`` (default ``where``) is the JSON path."""
    if not value > 0:
        raise invalid_model(
            f"{where} must be positive, got {float(value)!r}", path=where if path is None else path
        )
    return value


def _array(value: Any, shape: tuple[int, ...], where: str, path: str | None = None) -> np.ndarray:
    """``where`` names the value in the message; ``path`` (default ``where``) is the JSON path."""
    path = where if path is None else path
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError) as error:
        raise invalid_model(f"{where} must be numbers of shape {list(shape)}", path=path) from error
    if array.shape != shape:
        raise invalid_model(
            f"{where} must have shape {list(shape)}, got {list(array.shape)}", path=path
        )
    elements = np.array(value, dtype=object)
    for position in np.ndindex(shape):
        element = elements[position]
        # np.array(..., dtype=float) also converts booleans and numeric strings: refuse them.
        if isinstance(element, bool | np.bool_) or not isinstance(
            element, int | float | np.integer | np.floating
        ):
            index = "".join(f"[{i}]" for i in position)
            raise invalid_model(
                f"{where}{index} must be a number, got {element!r}", path=path + index
            )
    bad = np.argwhere(~np.isfinite(array))
    if bad.size:
        index = "".join(f"[{i}]" for i in bad[0])
        raise invalid_model(
            f"{where}{index} must be finite, got {array[tuple(bad[0])]}", path=path + index
        )
    return array


__all__ = [
    "DH_FIELDS",
    "FLANGE_FRAME",
    "LINK_NAME",
    "MAX_LINKS",
    "MAX_TOOL_SHAPES",
    "MAX_WORLD_SHAPES",
    "SRS_ANGLE_TOLERANCE",
    "SRS_LENGTH_TOLERANCE",
    "VERSION_1_LINKS",
    "ArmModel",
    "Link",
    "RobotModel",
    "body_ids",
    "load_model",
]
