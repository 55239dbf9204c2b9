"""A URDF robot from a model document (text out, no file access), for RViz, Foxglove and the like.

The root link ``world`` is the model's world frame. Each arm's link ``<arm>_link_k`` is DH frame
k (0 = its base, 7 = its flange): a fixed joint ``<arm>_base`` places link 0 at the base pose, and
revolute joint k (named as in ``joint_names``) has the origin ``Rz(theta_offset_k) Tz(d_k)
Rx(alpha_k)`` in link k-1 and turns about ``(0, sin alpha_k, cos alpha_k)``, the DH joint axis
seen from there, so that link k is ``Rz(q_k + theta_offset_k) Tz(d_k) Rx(alpha_k)`` of link k-1
(``a_k`` must be 0, as in every S-R-S model). Position and velocity limits are carried over
(``effort`` is written as 0: the model holds none); acceleration limits have no place in URDF.

Every capsule is a cylinder with a sphere at each end, as collision and as visual geometry with
the capsule's name, on the link of a frame in which both its ends stay fixed (a capsule of a
version 1 document, ``link_radius``, is laid out as the four capsules of that version). Tool
shapes go on link ``<arm>_tool``, fixed to link 7 at its origin, world shapes on ``world``; a
half-space (plane) has no URDF shape and is drawn as a thin visual slab only.
"""

from __future__ import annotations

import math
from typing import Any
from xml.sax.saxutils import quoteattr

import numpy as np

from ._errors import invalid_model
from ._kinematics import dh_matrices
from ._layout import JOINTS_PER_ARM
from ._urdf import matrix_to_rpy, pose

VERSION_1_CAPSULES = (("column", 0, 1), ("upper_arm", 2, 3), ("forearm", 3, 5), ("hand", 5, 7))
"""The capsules (name, start frame, end frame) of a version 1 arm, of radius ``link_radius``."""
RIGID_PROBES = (
    np.zeros(JOINTS_PER_ARM),
    np.array([0.7, -1.1, 0.4, 1.3, -0.6, 0.9, -1.7]),
    np.array([-1.9, 0.5, 2.3, -0.8, 1.6, -2.1, 0.3]),
)
"""Joint values (rad) at which a capsule's ends are compared to decide that they are fixed in a
frame: three generic configurations (one is enough unless a value is a special angle)."""
RIGID_TOLERANCE = 1e-9
"""Model units per unit of arm reach: the largest drift of a capsule end still taken as fixed."""
PLANE_SLAB = (2.0, 2.0, 0.005)
"""Half sizes (model units) of the visual slab drawn for a half-space."""
NUMBER = "{!r}"


def export_urdf(document: dict[str, Any]) -> str:
    """The URDF text of a model document (version 1 or 2); raises ``INVALID_MODEL`` naming the
    field that cannot be exported."""
    arms = document.get("arms")
    names = document.get("joint_names")
    if not isinstance(arms, list) or not isinstance(names, list):
        raise invalid_model("the model document needs 'arms' and 'joint_names'", path="$")
    lines = [
        '<?xml version="1.0"?>',
        f"<!-- {document.get('name', 'model')}: exported from a twinarm model document -->",
        f"<robot name={quoteattr(str(document.get('name', 'twinarm')))}>",
        '  <link name="world">',
    ]
    lines += [_geometry_lines(shape, "    ") for shape in document.get("world", [])]
    lines.append("  </link>")
    for index, arm in enumerate(arms):
        lines += _arm_lines(
            arm, names[JOINTS_PER_ARM * index : JOINTS_PER_ARM * (index + 1)], index
        )
    lines.append("</robot>")
    return "\n".join(line for line in lines if line) + "\n"


def _arm_lines(arm: dict[str, Any], joint_names: list[str], index: int) -> list[str]:
    where = f"$.arms[{index}]"
    name = arm["name"]
    dh = np.array(arm["dh"], dtype=float)
    if np.any(dh[:, 0] != 0.0):
        row = int(np.flatnonzero(dh[:, 0] != 0.0)[0])
        raise invalid_model(
            f"{where}.dh[{row}] a = {float(dh[row, 0])!r}: only rows with a = 0 (S-R-S) are "
            "exported",
            path=f"{where}.dh[{row}]",
        )
    geometry: dict[int, list[str]] = {k: [] for k in range(JOINTS_PER_ARM + 1)}
    for capsule in _arm_capsules(arm):
        frame, a, b = _rigid_ends(dh, capsule, f"{where}.links")
        geometry[frame].append(
            _geometry_lines(
                {
                    "type": "capsule",
                    "name": capsule["name"],
                    "a": a,
                    "b": b,
                    "radius": capsule["radius"],
                },
                "    ",
            )
        )
    base = arm["base"]
    lines = [
        f'  <joint name="{name}_base" type="fixed">',
        '    <parent link="world"/>',
        f'    <child link="{name}_link_0"/>',
        f"    {_origin(base['xyz'], base['rpy'])}",
        "  </joint>",
    ]
    for k in range(JOINTS_PER_ARM + 1):
        lines += [f'  <link name="{name}_link_{k}">', *geometry[k], "  </link>"]
        if k == JOINTS_PER_ARM:
            break
        _, alpha, d, offset = dh[k]
        (lower, upper), velocity = arm["position_limits"][k], arm["velocity_limits"][k]
        lines += [
            f'  <joint name={quoteattr(joint_names[k])} type="revolute">',
            f'    <parent link="{name}_link_{k}"/>',
            f'    <child link="{name}_link_{k + 1}"/>',
            f"    {_origin([0.0, 0.0, d], [alpha, 0.0, offset])}",
            f'    <axis xyz="0 {math.sin(alpha)!r} {math.cos(alpha)!r}"/>',
            f'    <limit lower="{float(lower)!r}" upper="{float(upper)!r}" '
            f'velocity="{float(velocity)!r}" effort="0"/>',
            "  </joint>",
        ]
    tool = [_geometry_lines(shape, "    ") for shape in arm.get("tool", [])]
    return [
        *lines,
        f'  <joint name="{name}_tool_mount" type="fixed">',
        f'    <parent link="{name}_link_{JOINTS_PER_ARM}"/>',
        f'    <child link="{name}_tool"/>',
        "  </joint>",
        f'  <link name="{name}_tool">',
        *tool,
        "  </link>",
    ]


def _arm_capsules(arm: dict[str, Any]) -> list[dict[str, Any]]:
    if "links" in arm:
        return list(arm["links"])
    return [
        {"name": name, "start": {"frame": s}, "end": {"frame": e}, "radius": arm["link_radius"]}
        for name, s, e in VERSION_1_CAPSULES
    ]


def _rigid_ends(
    dh: np.ndarray, capsule: dict[str, Any], where: str
) -> tuple[int, list[float], list[float]]:
    """The frame (between the capsule's end frames) in which both ends stay fixed, and the ends
    in it (model units); refuses a capsule that no single link can carry."""
    ends = [
        (int(end["frame"]), np.array(end.get("xyz", [0.0, 0.0, 0.0]), dtype=float))
        for end in (capsule["start"], capsule["end"])
    ]
    frames = [_frames(dh, q) for q in RIGID_PROBES]
    scale = max(1.0, float(np.abs(dh[:, 2]).sum()))
    low, high = sorted(frame for frame, _ in ends)
    for k in range(low, high + 1):
        seen = [
            [_apply(np.linalg.inv(f[k]) @ f[frame], xyz) for frame, xyz in ends] for f in frames
        ]
        drift = max(float(np.linalg.norm(np.subtract(s, seen[0]))) for s in seen[1:])
        if drift <= RIGID_TOLERANCE * scale:
            return k, seen[0][0].tolist(), seen[0][1].tolist()
    raise invalid_model(
        f"{where}: capsule {capsule['name']!r} from frame {low} to frame {high} moves with the "
        f"joints between them in every frame of that range: no URDF link can carry it",
        path=where,
    )


def _frames(dh: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Shape (8, 4, 4): DH frames 0-7 in the base frame at joint values ``q`` (7,) rad."""
    steps = dh_matrices(q + dh[:, 3], dh[:, 0], dh[:, 1], dh[:, 2])
    frames = np.empty((JOINTS_PER_ARM + 1, 4, 4))
    frames[0] = np.eye(4)
    for k in range(JOINTS_PER_ARM):
        frames[k + 1] = frames[k] @ steps[k]
    return frames


def _apply(transform: np.ndarray, point: np.ndarray) -> np.ndarray:
    return transform[:3, :3] @ point + transform[:3, 3]


def _origin(xyz: Any, rpy: Any) -> str:
    return (
        f'<origin xyz="{" ".join(NUMBER.format(float(v)) for v in xyz)}" '
        f'rpy="{" ".join(NUMBER.format(float(v)) for v in rpy)}"/>'
    )


def _geometry_lines(shape: dict[str, Any], indent: str) -> str:
    """Collision and visual elements of a shape (sphere, capsule, box, plane)."""
    kind, name = shape["type"], quoteattr(str(shape["name"]))
    parts: list[tuple[str, str]] = []  # (origin element, geometry element)
    if kind == "sphere":
        parts.append(
            (_origin(shape["center"], [0, 0, 0]), f'<sphere radius="{shape["radius"]!r}"/>')
        )
    elif kind == "box":
        size = " ".join(repr(2 * float(v)) for v in shape["half_sizes"])
        parts.append(
            (_origin(shape["center"], shape.get("rpy", [0, 0, 0])), f'<box size="{size}"/>')
        )
    elif kind == "capsule":
        a, b = np.array(shape["a"], dtype=float), np.array(shape["b"], dtype=float)
        radius, length = float(shape["radius"]), float(np.linalg.norm(b - a))
        sphere = f'<sphere radius="{radius!r}"/>'
        if length > 0:
            rpy = matrix_to_rpy(_z_towards((b - a) / length))
            parts.append(
                (_origin((a + b) / 2, rpy), f'<cylinder radius="{radius!r}" length="{length!r}"/>')
            )
        parts += [(_origin(a, [0, 0, 0]), sphere)] + [(_origin(b, [0, 0, 0]), sphere)] * (
            length > 0
        )
    elif kind == "plane":
        normal = np.array(shape["normal"], dtype=float)
        normal /= np.linalg.norm(normal)
        slab = pose(np.array(shape["point"], dtype=float), np.zeros(3))
        slab[:3, :3] = _z_towards(normal)
        centre = slab[:3, 3] - PLANE_SLAB[2] * normal
        size = " ".join(repr(2 * v) for v in PLANE_SLAB)
        origin = _origin(centre, matrix_to_rpy(slab[:3, :3]))
        return (
            f"{indent}<!-- half-space {shape['name']}: no URDF shape; drawn as a slab -->\n"
            f'{indent}<visual name={name}>{origin}<geometry><box size="{size}"/></geometry>'
            "</visual>"
        )
    else:
        raise invalid_model(f"shape {shape['name']!r}: unknown type {kind!r}")
    return "\n".join(
        f"{indent}<{element} name={name}>{origin}<geometry>{geometry}</geometry></{element}>"
        for element in ("collision", "visual")
        for origin, geometry in parts
    )


def _z_towards(direction: np.ndarray) -> np.ndarray:
    """Shape (3, 3): a rotation whose z axis is the unit vector ``direction``."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(direction[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, direction)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(direction, x), direction])


__all__ = [
    "NUMBER",
    "PLANE_SLAB",
    "RIGID_PROBES",
    "RIGID_TOLERANCE",
    "VERSION_1_CAPSULES",
    "export_urdf",
]
