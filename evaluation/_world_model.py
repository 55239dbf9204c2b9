"""The checker's own reading of the collision world: bodies, shapes and the pairs to check.

Read from plain documents (the contract's version 2, see ``docs``/the schema), never from the
planner's objects:

* the model document: each arm's ``links`` (capsules between points of its chain: ``{"name",
  "start": {"frame", "xyz"}, "end": {...}, "radius"}``, frame 0 = the base, k = after DH row k,
  7 = the flange) and ``tool`` (shapes in the flange frame), the surroundings ``world``,
  ``allowed_contacts`` and ``safety_distance`` (the least surface gap). A version-1 document
  (``link_radius``, no ``links``) gets the capsules column 0->1, upper_arm 2->3, forearm 3->5 and
  hand 5->7 of that radius, the gap ``max(0, safety_distance - r_1 - r_2)`` (the old axis distance
  exactly, for the arm-arm pairs), no world and no tool;
* request obstacles (world frame) and each arm's held objects (flange frame): shape documents
  tagged by ``type``: sphere ``center, radius``; capsule ``a, b, radius``; box ``center,
  half_sizes, rpy`` (optional, R = Rz Ry Rx); plane ``point, normal`` (a half-space, the solid
  side where (x - point) . n <= 0; world and obstacles only).

Body ids: ``<arm>.<link>``, ``<arm>.tool.<name>``, ``<arm>.held.<name>``, ``world.<name>``,
``obstacle.<name>``. Pairs checked (:class:`World`): arm-arm, every body of one arm against every
body of the other; world, every arm body against every world shape and obstacle; self, within an
arm, all but consecutive links, the last link against tool and held shapes, tool shapes among
themselves and against held shapes; ``allowed_contacts`` are never checked.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from . import _world_geometry as geo
from ._forward_kinematics import JOINTS_PER_ARM, chain_constants, frames_of_chain, rpy_matrix

FLANGE_FRAME = JOINTS_PER_ARM
"""Frame index of the flange (the frame after the last DH row)."""
V1_LINKS = (("column", 0, 1), ("upper_arm", 2, 3), ("forearm", 3, 5), ("hand", 5, 7))
"""Version-1 documents: the capsules (name, start frame, end frame) each arm gets."""
NORMAL_FLOOR = 1e-9
"""Model units: a plane's normal must be at least this long."""
KINDS = ("arm_arm", "world", "self")
NEAR_BOX_SHARE = 4.0
"""Decisions (``closed_form``): a capsule-box pair is computed exactly when its bounding-ball
lower bound of the gap is below the decision gap plus this many box half-diagonals; farther
pairs keep the bound (a lower bound, above the decision gap)."""
"""The kinds of pairs, in report order."""


class WorldError(ValueError):
    """A world, obstacle or held-object document the checker cannot read (the message names the
    field path)."""


# --- shapes -------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Attached:
    """A point fixed in a frame of an arm's chain: ``frame`` 0..7, ``xyz`` (3,) model units."""

    frame: int
    xyz: np.ndarray


@dataclass(frozen=True)
class Body:
    """One checked body.

    Attributes:
        id: the body id (see the module docstring).
        arm: index of the arm that carries it, ``None`` for the surroundings and obstacles.
        shape: ``"capsule"`` (spheres are capsules of zero length), ``"box"`` or ``"plane"``.
        ends: capsules of an arm: the two attached end points; boxes of an arm: the attached centre.
        radius: capsules: the radius; else 0.
        center, rotation, half_sizes: boxes (in the carrying frame for arm bodies, world frame
            otherwise), rotation (3, 3) with the box's axes as columns.
        a, b: static capsules: the world end points.
        point, normal: planes (normal of unit length).
        reach: shape (7,): for arm bodies, for each joint a bound on the distance of any of the
            body's points from that joint's axis (0 for joints that do not move it).
    """

    id: str
    arm: int | None
    shape: str
    ends: tuple[Attached, ...] = ()
    radius: float = 0.0
    center: np.ndarray | None = None
    rotation: np.ndarray | None = None
    half_sizes: np.ndarray | None = None
    a: np.ndarray | None = None
    b: np.ndarray | None = None
    point: np.ndarray | None = None
    normal: np.ndarray | None = None
    reach: np.ndarray = field(default_factory=lambda: np.zeros(JOINTS_PER_ARM))


def _vector(document: Mapping[str, Any], key: str, path: str) -> np.ndarray:
    value = document.get(key)
    if (
        not isinstance(value, list | tuple)
        or len(value) != 3
        or not all(
            isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
            for v in value
        )
    ):
        raise WorldError(f"{path}.{key}: expected 3 finite numbers, got {value!r}")
    return np.array(value, dtype=float)


def _positive(document: Mapping[str, Any], key: str, path: str) -> float:
    value = document.get(key)
    if isinstance(value, bool) or not isinstance(value, int | float) or not value > 0:
        raise WorldError(f"{path}.{key}: expected a number > 0, got {value!r}")
    if not math.isfinite(value):
        raise WorldError(f"{path}.{key}: expected a finite number, got {value!r}")
    return float(value)


def _names_unique(documents: Sequence[Any], path: str) -> None:
    seen: set[str] = set()
    for k, document in enumerate(documents):
        if not isinstance(document, Mapping):
            raise WorldError(f"{path}[{k}]: a shape must be an object")
        name = document.get("name")
        if not isinstance(name, str) or not name:
            raise WorldError(f"{path}[{k}].name: expected a non-empty string, got {name!r}")
        if name in seen:
            raise WorldError(f"{path}[{k}].name: duplicate name {name!r}")
        seen.add(name)


def static_body(document: Mapping[str, Any], prefix: str, path: str) -> Body:
    """A world-frame shape document as a static :class:`Body` with id ``<prefix>.<name>``."""
    kind = document.get("type")
    body_id = f"{prefix}.{document['name']}"
    if kind == "sphere":
        center = _vector(document, "center", path)
        radius = _positive(document, "radius", path)
        return Body(body_id, None, "capsule", radius=radius, a=center, b=center)
    if kind == "capsule":
        a, b = _vector(document, "a", path), _vector(document, "b", path)
        return Body(body_id, None, "capsule", radius=_positive(document, "radius", path), a=a, b=b)
    if kind == "box":
        half = _box_half_sizes(document, path)
        rotation = rpy_matrix(document.get("rpy", [0.0, 0.0, 0.0]))
        center = _vector(document, "center", path)
        return Body(body_id, None, "box", center=center, rotation=rotation, half_sizes=half)
    if kind == "plane":
        point, normal = _vector(document, "point", path), _vector(document, "normal", path)
        length = float(np.linalg.norm(normal))
        if length < NORMAL_FLOOR:
            raise WorldError(f"{path}.normal: must not be zero, got {normal.tolist()}")
        return Body(body_id, None, "plane", point=point, normal=normal / length)
    raise WorldError(f"{path}.type: unknown shape type {kind!r}")


def _box_half_sizes(document: Mapping[str, Any], path: str) -> np.ndarray:
    half = _vector(document, "half_sizes", path)
    if np.any(half <= 0):
        raise WorldError(f"{path}.half_sizes: every half size must be > 0, got {half.tolist()}")
    if "rpy" in document:
        _vector(document, "rpy", path)
    return half


def flange_body(document: Mapping[str, Any], arm: int, body_id: str, path: str) -> Body:
    """A shape document in the flange frame of arm ``arm`` (sphere, capsule or box)."""
    kind = document.get("type")
    if kind == "sphere":
        center = Attached(FLANGE_FRAME, _vector(document, "center", path))
        return Body(body_id, arm, "capsule", (center, center), _positive(document, "radius", path))
    if kind == "capsule":
        ends = tuple(Attached(FLANGE_FRAME, _vector(document, k, path)) for k in ("a", "b"))
        return Body(body_id, arm, "capsule", ends, _positive(document, "radius", path))
    if kind == "box":
        half = _box_half_sizes(document, path)
        center = _vector(document, "center", path)
        return Body(
            body_id,
            arm,
            "box",
            (Attached(FLANGE_FRAME, center),),
            center=center,
            rotation=rpy_matrix(document.get("rpy", [0.0, 0.0, 0.0])),
            half_sizes=half,
        )
    if kind == "plane":
        raise WorldError(f"{path}.type: a plane cannot be carried by an arm (tool or held)")
    raise WorldError(f"{path}.type: unknown shape type {kind!r}")


# --- arms ---------------------------------------------------------------------------------------


def is_version_1(model_doc: Mapping[str, Any]) -> bool:
    """The document is a version-1 one (``link_radius`` on its arms, no ``links``); raises
    :class:`WorldError` for an arm with both."""
    old = [("link_radius" in arm, "links" in arm) for arm in model_doc["arms"]]
    for m, (radius, links) in enumerate(old):
        if radius and links:
            raise WorldError(f"$.arms[{m}]: has both link_radius (version 1) and links")
    return all(radius for radius, _ in old)


def surface_gap(model_doc: Mapping[str, Any], safety_distance: float | None = None) -> float:
    """The least surface gap (model units) a plan must keep.

    ``safety_distance`` (default: the document's) is read in the document's meaning: a surface
    gap for version 2, an axis distance for version 1, mapped to ``max(0, s - r_1 - r_2)``.
    """
    safety = float(model_doc["safety_distance"] if safety_distance is None else safety_distance)
    if not is_version_1(model_doc):
        return safety
    radii = sum(float(arm["link_radius"]) for arm in model_doc["arms"])
    return max(0.0, safety - radii)


def _attached(document: Any, path: str) -> Attached:
    if not isinstance(document, Mapping):
        raise WorldError(f"{path}: expected an object with frame and xyz")
    frame = document.get("frame")
    if isinstance(frame, bool) or not isinstance(frame, int) or not 0 <= frame <= FLANGE_FRAME:
        raise WorldError(f"{path}.frame: expected an integer 0..{FLANGE_FRAME}, got {frame!r}")
    xyz = _vector(document, "xyz", path) if "xyz" in document else np.zeros(3)
    return Attached(frame, xyz)


def arm_bodies(
    model_doc: Mapping[str, Any], m: int, held: Sequence[Mapping[str, Any]]
) -> tuple[list[Body], list[Body], list[Body]]:
    """Arm ``m``'s links, tool shapes and held objects as bodies (with their reach)."""
    arm = model_doc["arms"][m]
    name = arm["name"]
    path = f"$.arms[{m}]"
    if "links" in arm:
        links = [
            Body(
                f"{name}.{link['name']}",
                m,
                "capsule",
                (
                    _attached(link.get("start"), f"{path}.links[{k}].start"),
                    _attached(link.get("end"), f"{path}.links[{k}].end"),
                ),
                _positive(link, "radius", f"{path}.links[{k}]"),
            )
            for k, link in enumerate(arm["links"])
        ]
    else:
        radius = float(arm["link_radius"])
        links = [
            Body(
                f"{name}.{n}",
                m,
                "capsule",
                (Attached(a, np.zeros(3)), Attached(b, np.zeros(3))),
                radius,
            )
            for n, a, b in V1_LINKS
        ]
    tool_docs = arm.get("tool", [])
    _names_unique(tool_docs, f"{path}.tool")
    tool = [
        flange_body(d, m, f"{name}.tool.{d['name']}", f"{path}.tool[{k}]")
        for k, d in enumerate(tool_docs)
    ]
    _names_unique(held, f"held[{m}]")
    carried = [
        flange_body(d, m, f"{name}.held.{d['name']}", f"held[{m}][{k}]") for k, d in enumerate(held)
    ]
    reach_of = _reach_function(arm)
    with_reach = [replace(body, reach=reach_of(body)) for body in (*links, *tool, *carried)]
    n_links, n_tool = len(links), len(tool)
    return (
        with_reach[:n_links],
        with_reach[n_links : n_links + n_tool],
        with_reach[n_links + n_tool :],
    )


def _reach_function(arm_doc: Mapping[str, Any]) -> Any:
    """A function of a body giving its reach (7,): joint j (0-based) turns about the z axis of
    frame j and moves the points attached to frames f > j; such a point is within
    sum_{i=j}^{f-1} (|a_i| + |d_i|) + |xyz| (+ |half sizes| for a box's centre) of frame j's
    origin (triangle inequality along the chain), hence at most that far from the axis. Every
    point of a capsule or a box is a convex combination of its defining points (ends, corners),
    and the speed of a rigidly moving point is convex in its position, so the bound holds for the
    whole body."""
    dh = np.asarray(arm_doc["dh"], dtype=float)
    lengths = np.abs(dh[:, 0]) + np.abs(dh[:, 2])

    def reach(body: Body) -> np.ndarray:
        extent = 0.0 if body.half_sizes is None else float(np.linalg.norm(body.half_sizes))
        out = np.zeros(JOINTS_PER_ARM)
        for end in body.ends:
            for j in range(min(end.frame, JOINTS_PER_ARM)):
                bound = float(lengths[j : end.frame].sum() + np.linalg.norm(end.xyz) + extent)
                out[j] = max(out[j], bound)
        return out

    return reach


# --- the world ----------------------------------------------------------------------------------


@dataclass
class Placed:
    """All bodies at N configurations, grouped by shape.

    Attributes:
        capsule_a, capsule_b: shape (N, C, 3), the capsules' end points (static ones repeated).
        box_center: shape (N, B, 3); box_rotation: (N, B, 3, 3).
    """

    capsule_a: np.ndarray
    capsule_b: np.ndarray
    box_center: np.ndarray
    box_rotation: np.ndarray


class World:
    """The bodies of a model, its surroundings, a request's obstacles and held objects, and the
    pairs of each kind to check (see the module docstring)."""

    def __init__(
        self,
        model_doc: Mapping[str, Any],
        obstacles: Sequence[Mapping[str, Any]] = (),
        held: Sequence[Sequence[Mapping[str, Any]]] = ((), ()),
    ) -> None:
        """Raises :class:`WorldError` naming the field path of a document it cannot read."""
        self.model_doc = model_doc
        if len(held) != len(model_doc["arms"]):
            raise WorldError(f"held: expected one list per arm ({len(model_doc['arms'])})")
        parts = [arm_bodies(model_doc, m, held[m]) for m in range(len(model_doc["arms"]))]
        world_docs = [] if is_version_1(model_doc) else model_doc.get("world", [])
        _names_unique(world_docs, "$.world")
        _names_unique(obstacles, "obstacles")
        statics = [static_body(d, "world", f"$.world[{k}]") for k, d in enumerate(world_docs)]
        statics += [static_body(d, "obstacle", f"obstacles[{k}]") for k, d in enumerate(obstacles)]
        self.arm_bodies = [links + tool + carried for links, tool, carried in parts]
        self.bodies: list[Body] = [*(b for bodies in self.arm_bodies for b in bodies), *statics]
        allowed = {frozenset(pair) for pair in model_doc.get("allowed_contacts", [])}
        index = {body.id: k for k, body in enumerate(self.bodies)}
        offsets = np.cumsum([0] + [len(b) for b in self.arm_bodies])
        pairs: dict[str, list[tuple[int, int]]] = {kind: [] for kind in KINDS}
        first, second = (range(offsets[m], offsets[m + 1]) for m in range(2))
        pairs["arm_arm"] = [(i, j) for i in first for j in second]
        moving = range(offsets[-1])
        pairs["world"] = [(i, j) for i in moving for j in range(offsets[-1], len(self.bodies))]
        for links, tool, carried in parts:
            pairs["self"] += _self_pairs(links, tool, carried, index)
        self.pairs = {
            kind: [
                (i, j)
                for i, j in found
                if frozenset((self.bodies[i].id, self.bodies[j].id)) not in allowed
            ]
            for kind, found in pairs.items()
        }
        self._capsules = [k for k, b in enumerate(self.bodies) if b.shape == "capsule"]
        self._boxes = [k for k, b in enumerate(self.bodies) if b.shape == "box"]
        self._planes = [k for k, b in enumerate(self.bodies) if b.shape == "plane"]
        self._slot = {
            k: s
            for group in (self._capsules, self._boxes, self._planes)
            for s, k in enumerate(group)
        }
        self._radius = np.array([self.bodies[k].radius for k in self._capsules])
        self._half = np.array([self.bodies[k].half_sizes for k in self._boxes]).reshape(-1, 3)
        self._plane_point = np.array([self.bodies[k].point for k in self._planes]).reshape(-1, 3)
        self._plane_normal = np.array([self.bodies[k].normal for k in self._planes]).reshape(-1, 3)
        self.reach = np.array([body.reach for body in self.bodies])
        self._chains = [chain_constants(arm) for arm in model_doc["arms"]]
        self.decision_gap = surface_gap(model_doc)
        """Model units: the gap decisions (``closed_form``) are made against; far pairs keep a
        bound above it (set it before deciding against another gap)."""

    def kinds(self) -> list[str]:
        """The kinds with at least one pair to check, in :data:`KINDS` order."""
        return [kind for kind in KINDS if self.pairs[kind]]

    def place(self, q: np.ndarray) -> Placed:
        """Every body at configurations q (N, 14), rad."""
        q = np.atleast_2d(np.asarray(q, dtype=float))
        n = q.shape[0]
        chains = [
            frames_of_chain(constants, q[:, m * JOINTS_PER_ARM : (m + 1) * JOINTS_PER_ARM])
            for m, constants in enumerate(self._chains)
        ]

        def world_point(body: Body, end: Attached) -> np.ndarray:
            transform = chains[body.arm][:, end.frame]
            return transform[:, :3, :3] @ end.xyz + transform[:, :3, 3]

        caps_a = np.empty((n, len(self._capsules), 3))
        caps_b = np.empty_like(caps_a)
        for s, k in enumerate(self._capsules):
            body = self.bodies[k]
            if body.arm is None:
                caps_a[:, s], caps_b[:, s] = body.a, body.b
            else:
                caps_a[:, s], caps_b[:, s] = (world_point(body, end) for end in body.ends)
        centers = np.empty((n, len(self._boxes), 3))
        rotations = np.empty((n, len(self._boxes), 3, 3))
        for s, k in enumerate(self._boxes):
            body = self.bodies[k]
            if body.arm is None:
                centers[:, s], rotations[:, s] = body.center, body.rotation
            else:
                transform = chains[body.arm][:, body.ends[0].frame]
                centers[:, s] = world_point(body, body.ends[0])
                rotations[:, s] = transform[:, :3, :3] @ body.rotation
        return Placed(caps_a, caps_b, centers, rotations)

    def gaps(self, placed: Placed, kind: str, closed_form: bool = False) -> np.ndarray:
        """Shape (N, P): the signed surface gap of each pair of ``kind`` (``self.pairs[kind]``
        order), model units; ``closed_form``: capsule pairs by the checker's closed-form segment
        distance (:func:`._world_geometry.segment_segment_distance_closed_form`, faster) instead
        of the golden-section search (both exact up to rounding; the search is the verdict's),
        and far capsule-box pairs by a lower bound (:data:`NEAR_BOX_SHARE`): for deciding
        configurations against a gap, not for reporting one."""
        pairs = self.pairs[kind]
        n = placed.capsule_a.shape[0]
        out = np.empty((n, len(pairs)))
        groups: dict[tuple[str, str], list[int]] = {}
        for p, (i, j) in enumerate(pairs):
            groups.setdefault((self.bodies[i].shape, self.bodies[j].shape), []).append(p)
        for (shape_i, shape_j), members in groups.items():
            ii = np.array([self._slot[pairs[p][0]] for p in members])
            jj = np.array([self._slot[pairs[p][1]] for p in members])
            out[:, members] = self._pair_gaps(placed, shape_i, ii, shape_j, jj, closed_form)
        return out

    def _pair_gaps(
        self,
        placed: Placed,
        shape_i: str,
        ii: np.ndarray,
        shape_j: str,
        jj: np.ndarray,
        closed_form: bool,
    ) -> np.ndarray:
        ca, cb, bc, br = placed.capsule_a, placed.capsule_b, placed.box_center, placed.box_rotation
        if (shape_i, shape_j) == ("capsule", "capsule"):
            distance = (
                geo.segment_segment_distance_closed_form
                if closed_form
                else geo.segment_segment_distance
            )
            d, _, _ = distance(ca[:, ii], cb[:, ii], ca[:, jj], cb[:, jj])
            return d - self._radius[ii] - self._radius[jj]
        if (shape_i, shape_j) in (("capsule", "box"), ("box", "capsule")):
            cap, box = (ii, jj) if shape_i == "capsule" else (jj, ii)
            p0, p1, center = ca[:, cap], cb[:, cap], bc[:, box]
            rotation = br[:, box]
            half = np.broadcast_to(self._half[box], center.shape)
            if not closed_form:
                d, _ = geo.segment_box_signed_distance(p0, p1, center, rotation, half)
                return d - self._radius[cap]
            # Decisions only: a pair whose box lies inside a ball around its centre far from the
            # segment gets that (lower) bound, exact pairs near it: the search runs on those.
            d, _ = geo.point_segment_distance(center, p0, p1)
            d = d - np.linalg.norm(half, axis=-1)
            margin = NEAR_BOX_SHARE * np.linalg.norm(half, axis=-1) + self.decision_gap
            near = d - self._radius[cap] < margin
            if near.any():
                exact, _ = geo.segment_box_signed_distance(
                    p0[near], p1[near], center[near], rotation[near], half[near]
                )
                d[near] = exact
            return d - self._radius[cap]
        if (shape_i, shape_j) == ("box", "box"):
            return geo.box_box_signed_distance(
                bc[:, ii], br[:, ii], self._half[ii], bc[:, jj], br[:, jj], self._half[jj]
            )
        if shape_j == "plane" and shape_i == "capsule":
            point, normal = self._plane_point[jj], self._plane_normal[jj]
            d = geo.segment_plane_signed_distance(ca[:, ii], cb[:, ii], point, normal)
            return d - self._radius[ii]
        if shape_j == "plane" and shape_i == "box":
            point, normal = self._plane_point[jj], self._plane_normal[jj]
            return geo.box_plane_signed_distance(
                bc[:, ii], br[:, ii], self._half[ii], point, normal
            )
        raise AssertionError(f"no distance between a {shape_i} and a {shape_j}")

    def pair_rates(self, dq: np.ndarray, kind: str) -> np.ndarray:
        """Shape (K,): for joint steps dq (K, 14) rad, a bound on how much any pair gap of
        ``kind`` changes per unit of the interpolation parameter (the sum of both bodies' speed
        bounds, :attr:`Body.reach` times |dq|, maximised over the pairs)."""
        dq = np.abs(np.atleast_2d(dq))
        speed = np.zeros((len(self.bodies), dq.shape[0]))
        for k, body in enumerate(self.bodies):
            if body.arm is not None:
                own = dq[:, body.arm * JOINTS_PER_ARM : (body.arm + 1) * JOINTS_PER_ARM]
                speed[k] = own @ body.reach
        pairs = np.array(self.pairs[kind]).reshape(-1, 2)
        if not len(pairs):
            return np.zeros(dq.shape[0])
        return np.max(speed[pairs[:, 0]] + speed[pairs[:, 1]], axis=0)


def _self_pairs(
    links: list[Body], tool: list[Body], carried: list[Body], index: Mapping[str, int]
) -> list[tuple[int, int]]:
    """One arm's self pairs by body index: all but consecutive links, the last link against tool
    and held shapes, tool shapes with each other and with held shapes."""
    bodies = [*links, *tool, *carried]
    last = links[-1].id if links else None
    tool_ids = {b.id for b in tool}
    carried_ids = {b.id for b in carried}
    link_pos = {b.id: k for k, b in enumerate(links)}
    found = []
    for x in range(len(bodies)):
        for y in range(x + 1, len(bodies)):
            a, b = bodies[x].id, bodies[y].id
            if a in link_pos and b in link_pos and abs(link_pos[a] - link_pos[b]) == 1:
                continue
            if last in (a, b) and {a, b} - {last} <= tool_ids | carried_ids:
                continue
            if a in tool_ids and (b in tool_ids or b in carried_ids):
                continue
            if b in tool_ids and a in carried_ids:
                continue
            found.append((index[a], index[b]))
    return found


__all__ = [
    "FLANGE_FRAME",
    "KINDS",
    "NEAR_BOX_SHARE",
    "NORMAL_FLOOR",
    "V1_LINKS",
    "Attached",
    "Body",
    "Placed",
    "World",
    "WorldError",
    "arm_bodies",
    "flange_body",
    "is_version_1",
    "static_body",
    "surface_gap",
]
