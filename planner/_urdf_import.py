"""A model document (version 2) from a URDF robot: two S-R-S arm chains, their DH rows, limits
and link capsules, the tool and the surroundings.

For each arm, the chain of joints from its base link to its tip link must hold exactly 7
revolute joints (and any number of fixed ones) forming an S-R-S arm: the axes of joints 1-3 meet
in one point (the shoulder), those of 3-5 in another (the elbow), those of 5-7 in a third (the
wrist), and each axis is perpendicular to the next. The first joint that breaks this is named in
the refusal with how much it misses by (m or rad).

The DH rows are the model's (``T_i = Rz(q_i + theta_offset_i) Tz(d_i) Tx(a_i) Rx(alpha_i)``,
every ``a = 0``): ``z_{i-1}`` is joint i's URDF axis (so ``theta = q + offset`` turns the same
way as the URDF joint), ``x_i`` is the common normal of joints i and i+1, signed so that
``theta_offset_i`` is in (-pi/2, pi/2] (a model whose offsets are, like the presets' zeros, comes
back from its exported URDF with its own rows; so do Drake's iiwa 14 URDF's joints). The base
frame lies on joint 1's axis at the foot of the base link's origin (or at the shoulder, if that
foot is beyond it); frame 7, the flange, is the tip link's frame when a DH frame can be it (its
origin on joint 7's axis, its x axis normal to it), else the frame on joint 7's axis at the foot
of the tip's origin with ``theta_offset_7 = alpha_7 = 0``, and the tip's pose in it is reported
as the tool frame.

A flipped axis (one pointing the other way from the model's convention) is handled on joints 2,
4 and 6 by the sign of the DH alpha of its neighbours, and on joint 1 by placing the base frame at
the shoulder. On joints 3, 5 and 7 it cannot be expressed: the model needs ``d_3, d_5, d_7 > 0``
measured along the joint's own axis, so an axis pointing from the elbow back to the shoulder
(from the wrist to the elbow, from the flange to the wrist) would need ``theta = -q + offset``;
such a chain is refused, naming the joint.

Collision geometry becomes capsules (``urdf_shapes``; one per ``<collision>`` element, a
cylinder with a sphere of its radius on each end centre being one capsule): a sphere and a
cylinder exactly, a box around its longest edge, a mesh (its vertices given by the caller, who
reads the file) by a capsule about the vertices' principal axis that covers every vertex. Links
after the tip named as tool links give the tool's shapes; links fixed to the world link outside
the arms give the ``world``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, cast

import numpy as np

from ._errors import invalid_model
from ._layout import ARM_COUNT, JOINTS_PER_ARM
from ._urdf import Joint, Urdf, matrix_to_rpy, parse_urdf
from ._urdf_contacts import allowed_contacts
from ._urdf_shapes import apply, covering_capsules, model_shapes, unique_name

CHAIN_TOLERANCE = 1e-6
"""Largest miss (m) or angle error (rad) of the S-R-S conditions still taken as exact; the rows
are then snapped (``a = 0``, ``d_2 = d_4 = d_6 = 0``, ``|alpha_1..6| = pi/2``)."""
DEFAULT_SAFETY_DISTANCE = 0.02
"""m: the least surface gap of an imported model unless given."""
DEFAULT_ACCELERATION_PER_VELOCITY = 2.0
"""1/s: URDF holds no acceleration limits; unless given, each is twice the joint's velocity
limit per second (the figure the project's presets assume)."""
MAX_LINKS = 16
"""Most link capsules per arm (the model document's bound)."""
PARALLEL = 1e-9
"""Shortest cross product (of unit vectors) still giving a direction."""
OFFSET_TIE = 1e-9
"""rad: a theta offset this close to -pi/2 is taken as +pi/2 (the sign rule's tie)."""
HALF_PI = math.pi / 2
FRAME_COUNT = JOINTS_PER_ARM + 1
"""Frames 0 (base) to 7 (flange)."""


@dataclass(frozen=True)
class ArmSpec:
    """Where one arm is in the URDF: its name in the model, the base and tip links of its chain,
    and the links (below the tip, fixed to it) whose geometry is its tool."""

    name: str
    base_link: str
    tip_link: str
    tool_links: tuple[str, ...] = ()


@dataclass(frozen=True)
class Imported:
    """The model document, the tool frame of each arm whose tip is not its flange
    (``{"xyz", "rpy"}`` in frame 7, m and rad), and warnings for the user."""

    document: dict[str, Any]
    tool_frames: dict[str, dict[str, list[float]]] = field(default_factory=dict)
    warnings: tuple[str, ...] = ()


@dataclass(frozen=True, eq=False)
class _Chain:
    """An arm's chain at q = 0 in its base link's frame: the revolute joints, their points and
    unit axes (7, 3), each chain link's frame index and pose, and the tip's pose (4, 4)."""

    joints: tuple[Joint, ...]
    points: np.ndarray
    axes: np.ndarray
    link_frames: dict[str, int]
    link_poses: dict[str, np.ndarray]
    tip: np.ndarray


def import_urdf(
    text: str,
    arms: Sequence[ArmSpec],
    *,
    world_link: str | None = None,
    acceleration_limits: float | Sequence[float] | None = None,
    safety_distance: float = DEFAULT_SAFETY_DISTANCE,
    mesh_vertices: Mapping[str, np.ndarray] | None = None,
    tolerance: float = CHAIN_TOLERANCE,
    name: str | None = None,
) -> Imported:
    """The model document of two arms of the URDF ``text``.

    Args:
        arms: the two arms, first then second.
        world_link: the link the bases are placed in (default: the URDF's root).
        acceleration_limits: rad/s^2, one for every joint or 7 (per joint, both arms); default
            :data:`DEFAULT_ACCELERATION_PER_VELOCITY` times the velocity limits, with a warning.
        safety_distance: the model's least surface gap, m.
        mesh_vertices: shape (N, 3) vertices (mesh units, before the URDF's scale) of each mesh
            file name as written in the URDF; a mesh not in it is refused.
        tolerance: see :data:`CHAIN_TOLERANCE` (m and rad).
        name: the model's name (default the URDF robot's).

    Raises ``INVALID_MODEL`` saying which arm, joint or link is at fault and by how much.
    """
    urdf = parse_urdf(text)
    if len(arms) != ARM_COUNT or arms[0].name == arms[1].name:
        raise invalid_model(f"give exactly {ARM_COUNT} arms with different names")
    if not safety_distance >= 0:
        raise invalid_model(f"the safety distance must be >= 0 m, got {safety_distance}")
    world = world_link or urdf.root
    meshes = dict(mesh_vertices or {})
    warnings: list[str] = []
    accelerations = _acceleration_rows(acceleration_limits, warnings)
    tool_frames: dict[str, dict[str, list[float]]] = {}
    arm_documents: list[tuple[dict[str, Any], np.ndarray]] = []
    joint_names: list[str] = []
    chain_links: set[str] = set()
    for spec, acceleration in zip(arms, accelerations, strict=True):
        chain = _chain(urdf, spec)
        frames, tool_frame = _dh_frames(chain, spec, tolerance)
        if tool_frame is not None:
            tool_frames[spec.name] = tool_frame
            warnings.append(
                f"arm {spec.name!r}: tip link {spec.tip_link!r} is not a DH frame on joint 7's "
                f"axis; frame 7 is the flange on that axis and the tip sits in it at "
                f"xyz {tool_frame['xyz']} rpy {tool_frame['rpy']}"
            )
        base = _fixed_pose(urdf, world, spec.base_link, f"arm {spec.name!r}") @ frames[0]
        velocity = _velocity_limits(chain.joints, spec.name)
        arm = {
            "name": spec.name,
            "base": {"xyz": base[:3, 3].tolist(), "rpy": matrix_to_rpy(base[:3, :3]).tolist()},
            "dh": _dh_rows(frames, tolerance).tolist(),
            "position_limits": _position_limits(chain.joints, spec.name),
            "velocity_limits": velocity,
            "acceleration_limits": (
                [DEFAULT_ACCELERATION_PER_VELOCITY * v for v in velocity]
                if acceleration is None
                else acceleration
            ),
            "links": _link_capsules(urdf, chain, frames, spec, meshes),
            "tool": _tool_shapes(urdf, chain, frames, spec, meshes),
        }
        arm_documents.append((arm, frames))
        joint_names.extend(joint.name for joint in chain.joints)
        chain_links |= set(chain.link_poses) | set(spec.tool_links)
    document = {
        "name": name or urdf.name,
        "units": "m",
        "safety_distance": float(safety_distance),
        "joint_names": joint_names,
        "arms": [arm for arm, _ in arm_documents],
        "world": _world_shapes(urdf, world, chain_links, meshes),
    }
    document["allowed_contacts"] = allowed_contacts(document, [f for _, f in arm_documents])
    return Imported(document=document, tool_frames=tool_frames, warnings=tuple(warnings))


# --- the chain ----------------------------------------------------------------------------------


def _chain(urdf: Urdf, spec: ArmSpec) -> _Chain:
    """The arm's chain at q = 0, in its base link's frame; refuses a chain that is not 7
    revolute joints (fixed ones between them allowed)."""
    label = f"arm {spec.name!r}"
    joints = urdf.path(spec.base_link, spec.tip_link)
    pose = np.eye(4)
    link_frames, link_poses = {spec.base_link: 0}, {spec.base_link: pose}
    revolute: list[Joint] = []
    points, axes = [], []
    for joint in joints:
        if joint.kind not in ("fixed", "revolute"):
            why = (
                " (a continuous joint has no position limits)" if joint.kind == "continuous" else ""
            )
            raise invalid_model(
                f"{label}: joint {joint.name!r} is {joint.kind}; an S-R-S arm has 7 revolute "
                f"joints{why}",
                joint=joint.name,
            )
        frame = pose @ joint.origin
        if joint.kind == "revolute":
            revolute.append(joint)
            points.append(frame[:3, 3])
            axes.append(frame[:3, :3] @ joint.axis)
        pose = frame
        link_frames[joint.child] = len(revolute)
        link_poses[joint.child] = pose
    if len(revolute) != JOINTS_PER_ARM:
        raise invalid_model(
            f"{label}: the chain from {spec.base_link!r} to {spec.tip_link!r} has "
            f"{len(revolute)} revolute joints "
            f"({[j.name for j in revolute]}); an S-R-S arm has {JOINTS_PER_ARM}",
            arm=spec.name,
        )
    return _Chain(
        joints=tuple(revolute),
        points=np.array(points),
        axes=np.array(axes),
        link_frames=link_frames,
        link_poses=link_poses,
        tip=pose,
    )


def _dh_frames(
    chain: _Chain, spec: ArmSpec, tolerance: float
) -> tuple[np.ndarray, dict[str, list[float]] | None]:
    """Shape (8, 4, 4): DH frames 0-7 at q = 0 in the base link's frame, and the tip's pose in
    frame 7 when the tip is not frame 7 (else ``None``). Refuses a chain that is not S-R-S."""
    label = f"arm {spec.name!r}"
    axes, points, joints = chain.axes, chain.points, chain.joints

    def joint_label(i: int) -> str:
        return f"{label}: joint {i + 1} ({joints[i].name!r})"

    for i in range(1, JOINTS_PER_ARM):
        cosine = float(np.clip(axes[i - 1] @ axes[i], -1.0, 1.0))
        error = abs(math.acos(cosine) - HALF_PI)
        if error > tolerance:
            raise invalid_model(
                f"{joint_label(i)}: its axis is at {math.degrees(math.acos(cosine)):.6g} deg to "
                f"joint {i}'s; an S-R-S arm needs 90 deg (off by {error:.3g} rad)",
                joint=joints[i].name,
                miss=error,
            )
    centres = []
    for first, what in ((0, "shoulder"), (2, "elbow"), (4, "wrist")):
        centre, miss = _closest_point(
            points[first], axes[first], points[first + 1], axes[first + 1]
        )
        if miss > tolerance:
            raise invalid_model(
                f"{joint_label(first + 1)}: its axis misses joint {first + 1}'s by {miss:.3g} m "
                f"(the {what} axes must meet in one point)",
                joint=joints[first + 1].name,
                miss=miss,
            )
        miss = _line_distance(centre, points[first + 2], axes[first + 2])
        if miss > tolerance:
            raise invalid_model(
                f"{joint_label(first + 2)}: its axis misses the {what} (where joints "
                f"{first + 1} and {first + 2} meet) by {miss:.3g} m",
                joint=joints[first + 2].name,
                miss=miss,
            )
        centres.append(centre)
    shoulder, elbow, wrist = centres
    tip = chain.tip
    flange = points[6] + ((tip[:3, 3] - points[6]) @ axes[6]) * axes[6]
    for i, start, end, what in (
        (2, shoulder, elbow, "upper arm (shoulder to elbow)"),
        (4, elbow, wrist, "forearm (elbow to wrist)"),
        (6, wrist, flange, f"hand (wrist to the foot of tip link {spec.tip_link!r})"),
    ):
        length = float((end - start) @ axes[i])
        if length <= tolerance:
            flipped = length < -tolerance
            raise invalid_model(
                f"{joint_label(i)}: "
                + (
                    f"its axis points back along the {what} (d = {length:.6g} m): a flipped "
                    f"axis here would need theta = -q + offset, which the model's convention "
                    f"theta = q + offset cannot express"
                    if flipped
                    else f"the {what} has no length along its axis ({length:.3g} m)"
                ),
                joint=joints[i].name,
                miss=length,
            )
    frames = np.zeros((FRAME_COUNT, 4, 4))
    frames[:, 3, 3] = 1.0
    foot = points[0] + ((0.0 - points[0]) @ axes[0]) * axes[0]  # base link origin's foot
    base_origin = foot if (shoulder - foot) @ axes[0] >= 0 else shoulder
    frames[0] = _frame(base_origin, axes[0], _base_x(axes[0]))
    origins = (shoulder, shoulder, elbow, elbow, wrist, wrist)
    for i in range(1, JOINTS_PER_ARM):
        normal = _unit(np.cross(axes[i - 1], axes[i]))
        offset = _signed_angle(frames[i - 1][:3, 0], normal, axes[i - 1])
        small = -HALF_PI + OFFSET_TIE < offset <= HALF_PI + OFFSET_TIE
        frames[i] = _frame(origins[i - 1], axes[i], normal if small else -normal)
    tip_x = tip[:3, 0]
    off_axis = _line_distance(tip[:3, 3], points[6], axes[6])
    if off_axis <= tolerance and abs(tip_x @ axes[6]) <= tolerance:
        x7 = _unit(tip_x - (tip_x @ axes[6]) * axes[6])
        z7 = _unit(np.cross(x7, np.cross(tip[:3, 2], x7)))
        frames[7] = _frame(flange, z7, x7)
        return frames, None
    frames[7] = _frame(flange, axes[6], frames[6][:3, 0])
    in_flange = np.linalg.inv(frames[7]) @ tip
    return frames, {
        "xyz": in_flange[:3, 3].tolist(),
        "rpy": matrix_to_rpy(in_flange[:3, :3]).tolist(),
    }


def _dh_rows(frames: np.ndarray, tolerance: float) -> np.ndarray:
    """Shape (7, 4): rows ``[a, alpha, d, theta_offset]`` taking frame i-1 to frame i, S-R-S
    conditions within ``tolerance`` snapped to exact values."""
    rows = np.zeros((JOINTS_PER_ARM, 4))
    for i in range(1, FRAME_COUNT):
        previous, current = frames[i - 1], frames[i]
        z0, x0, x1, z1 = previous[:3, 2], previous[:3, 0], current[:3, 0], current[:3, 2]
        step = current[:3, 3] - previous[:3, 3]
        offset = _signed_angle(x0, x1, z0)
        alpha = _signed_angle(z0, z1, x1)
        d = float(step @ z0)
        if i < FRAME_COUNT - 1 and abs(abs(alpha) - HALF_PI) <= tolerance:
            alpha = math.copysign(HALF_PI, alpha)
        if i in (2, 4, 6) and abs(d) <= tolerance:
            d = 0.0
        rows[i - 1] = (0.0, alpha, d, offset)
    return rows


def _frame(origin: np.ndarray, z: np.ndarray, x: np.ndarray) -> np.ndarray:
    frame = np.eye(4)
    frame[:3, 0], frame[:3, 2] = x, z
    frame[:3, 1] = np.cross(z, x)
    frame[:3, 3] = origin
    return frame


def _base_x(z: np.ndarray) -> np.ndarray:
    """The base frame's x axis: the base link's x axis made normal to joint 1's axis ``z`` (or
    its y axis turned to x, when x is nearly along ``z``)."""
    x = np.array([1.0, 0.0, 0.0]) - z[0] * z
    if np.linalg.norm(x) >= math.sqrt(0.5):
        return _unit(x)
    y = _unit(np.array([0.0, 1.0, 0.0]) - z[1] * z)
    return np.cross(y, z)


def _unit(v: np.ndarray) -> np.ndarray:
    length = float(np.linalg.norm(v))
    if length < PARALLEL:
        raise invalid_model("URDF: two joint axes that must be perpendicular are parallel")
    return v / length


def _signed_angle(u: np.ndarray, v: np.ndarray, axis: np.ndarray) -> float:
    """Angle (rad, in (-pi, pi]) turning ``u`` into ``v`` about ``axis`` (all unit, u and v
    normal to axis)."""
    return math.atan2(float(np.cross(u, v) @ axis), float(u @ v))


def _closest_point(
    p1: np.ndarray, u1: np.ndarray, p2: np.ndarray, u2: np.ndarray
) -> tuple[np.ndarray, float]:
    """The middle of the closest points of two non-parallel lines (point, unit direction), and
    their distance (m)."""
    w = p1 - p2
    b, d, e = float(u1 @ u2), float(u1 @ w), float(u2 @ w)
    denominator = 1.0 - b * b
    s, t = (b * e - d) / denominator, (e - b * d) / denominator
    a, c = p1 + s * u1, p2 + t * u2
    return (a + c) / 2, float(np.linalg.norm(a - c))


def _line_distance(point: np.ndarray, origin: np.ndarray, direction: np.ndarray) -> float:
    offset = point - origin
    return float(np.linalg.norm(offset - (offset @ direction) * direction))


def _fixed_pose(
    urdf: Urdf, above: str, link: str, label: str, what: str = "the world link"
) -> np.ndarray:
    """Shape (4, 4): ``link``'s frame in that of ``above`` (``what``, for messages), a link it
    is below; refuses a movable joint between them."""
    pose = np.eye(4)
    for joint in urdf.path(above, link):
        if joint.kind != "fixed":
            raise invalid_model(
                f"{label}: link {link!r} is not fixed to {what} {above!r}: joint "
                f"{joint.name!r} between them is {joint.kind}",
                joint=joint.name,
            )
        pose = pose @ joint.origin
    return pose


# --- limits -------------------------------------------------------------------------------------


def _position_limits(joints: Sequence[Joint], arm: str) -> list[list[float]]:
    limits = []
    for joint in joints:
        lower, upper = joint.lower or 0.0, joint.upper or 0.0
        if not lower < upper:
            raise invalid_model(
                f"arm {arm!r}: joint {joint.name!r} <limit lower={lower} upper={upper}>: the "
                f"lower limit must be below the upper",
                joint=joint.name,
            )
        limits.append([lower, upper])
    return limits


def _velocity_limits(joints: Sequence[Joint], arm: str) -> list[float]:
    velocities: list[float] = []
    for joint in joints:
        if joint.velocity is None or not joint.velocity > 0:
            raise invalid_model(
                f"arm {arm!r}: joint {joint.name!r} needs a positive <limit velocity>, got "
                f"{joint.velocity}",
                joint=joint.name,
            )
        velocities.append(float(joint.velocity))
    return velocities


def _acceleration_rows(
    given: float | Sequence[float] | None, warnings: list[str]
) -> list[list[float] | None]:
    """Per arm: the 7 acceleration limits (rad/s^2), or ``None`` for the default."""
    if given is None:
        warnings.append(
            f"URDF holds no acceleration limits: each is {DEFAULT_ACCELERATION_PER_VELOCITY:g} "
            f"x the joint's velocity limit per second (give them to override)"
        )
        return [None] * ARM_COUNT
    if np.isscalar(given):  # a number (numpy's too) for every joint
        values = [float(cast(float, given))] * JOINTS_PER_ARM
    else:
        values = [float(v) for v in cast(Sequence[float], given)]
    if len(values) != JOINTS_PER_ARM or not all(math.isfinite(v) and v > 0 for v in values):
        raise invalid_model(
            f"acceleration limits must be one or {JOINTS_PER_ARM} positive numbers, got {given!r}"
        )
    return [list(values) for _ in range(ARM_COUNT)]


# --- geometry -----------------------------------------------------------------------------------


def _link_capsules(
    urdf: Urdf, chain: _Chain, frames: np.ndarray, spec: ArmSpec, meshes: dict[str, np.ndarray]
) -> list[dict[str, Any]]:
    """The arm's link capsules: one per collision element of each chain link, in its DH frame."""
    capsules: list[dict[str, Any]] = []
    names: set[str] = set()
    for link, frame_index in chain.link_frames.items():
        in_frame = np.linalg.inv(frames[frame_index]) @ chain.link_poses[link]
        for _, name, a, b, radius in covering_capsules(urdf.collisions[link], link, meshes):
            capsules.append(
                {
                    "name": unique_name(name, names),
                    "start": {"frame": frame_index, "xyz": apply(in_frame, a).tolist()},
                    "end": {"frame": frame_index, "xyz": apply(in_frame, b).tolist()},
                    "radius": radius,
                }
            )
    if not capsules:
        raise invalid_model(
            f"arm {spec.name!r}: no link from {spec.base_link!r} to {spec.tip_link!r} has "
            f"collision geometry; the model needs at least one capsule per arm"
        )
    if len(capsules) > MAX_LINKS:
        raise invalid_model(
            f"arm {spec.name!r}: {len(capsules)} collision elements; the model takes at most "
            f"{MAX_LINKS} capsules per arm"
        )
    return capsules


def _tool_shapes(
    urdf: Urdf, chain: _Chain, frames: np.ndarray, spec: ArmSpec, meshes: dict[str, np.ndarray]
) -> list[dict[str, Any]]:
    """The tool's shapes in frame 7, from the tool links' collision geometry."""
    shapes: list[dict[str, Any]] = []
    names: set[str] = set()
    flange_inverse = np.linalg.inv(frames[7])
    for link in spec.tool_links:
        label = f"arm {spec.name!r} tool"
        pose = chain.tip @ _fixed_pose(urdf, spec.tip_link, link, label, "the tip link")
        shapes += model_shapes(urdf.collisions[link], flange_inverse @ pose, names, link, meshes)
    return shapes


def _world_shapes(
    urdf: Urdf, world: str, excluded: set[str], meshes: dict[str, np.ndarray]
) -> list[dict[str, Any]]:
    """Shapes of the links fixed to ``world`` (outside the arms), in the world frame."""
    shapes: list[dict[str, Any]] = []
    names: set[str] = set()
    stack = [(world, np.eye(4))]
    while stack:
        link, pose = stack.pop(0)
        if link not in excluded:
            shapes += model_shapes(urdf.collisions[link], pose, names, link, meshes)
        stack.extend(
            (joint.child, pose @ joint.origin)
            for joint in urdf.children(link)
            if joint.kind == "fixed"
        )
    return shapes


__all__ = [
    "CHAIN_TOLERANCE",
    "DEFAULT_ACCELERATION_PER_VELOCITY",
    "DEFAULT_SAFETY_DISTANCE",
    "FRAME_COUNT",
    "HALF_PI",
    "MAX_LINKS",
    "OFFSET_TIE",
    "PARALLEL",
    "ArmSpec",
    "Imported",
    "import_urdf",
]
