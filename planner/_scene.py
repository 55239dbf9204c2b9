"""The collision scene of a request: every body, every checked pair, their surface gaps.

Bodies are of three kinds:

* capsules: the arms' links, tool and held spheres and capsules (moving), the surroundings' and
  obstacles' spheres and capsules (static); a sphere is a capsule of zero length;
* boxes: tool and held boxes (moving), the surroundings' and obstacles' boxes (static);
* half-spaces (static only).

The checked pairs (design: the world spec) are: every body of one arm against every body of the
other (``arm_arm``); every arm body against every static body (``world``); within an arm, links
against links that are not consecutive and tool and held shapes against every link but the last
(``self``); never a pair of the model's ``allowed_contacts``. The gap of a pair is the surface
distance (negative when the bodies overlap), computed by :mod:`.gaps` for all pairs and all
samples at once (compiled: :mod:`.kernels._pairs`, one call for all pairs and samples).

Motion bounds: between two configurations on a straight joint-space line a point at offset ``o``
in frame f of an arm moves at most ``sum_{j < f} |dq_j| (c_jf + |o|)``, ``c_jf`` the chain length
from joint j's frame origin to frame f's (the sum of ``hypot(a, d)`` of the DH rows between),
for ``c_jf + |o|`` bounds its distance from joint j's axis. A body's bound per joint is the
largest of its points' (a capsule's ends', a box's centre offset plus its half diagonal); a
static body's is 0. A pair's gap changes by at most the sum of its two bodies' bounds.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass, fields, replace
from functools import cached_property
from types import ModuleType
from typing import Any, Generic, TypeVar
from weakref import WeakKeyDictionary

import numpy as np

from ._kinematics import pair_constants
from ._layout import ARM_COUNT, JOINT_COUNT, JOINTS_PER_ARM
from ._model import FLANGE_FRAME, RobotModel
from ._world import Box, Capsule, Plane, Shape, Sphere
from .kernels import compiled, writable

ARM_ARM, WORLD, SELF = "arm_arm", "world", "self"
KINDS = (ARM_ARM, WORLD, SELF)
"""The kinds of checked pairs, in the report's order."""
GROUPS = ("cc", "cp", "cx", "xp", "xx")
"""Pair groups by primitive kinds: capsule-capsule, capsule-plane, capsule-box, box-plane,
box-box (first the capsule, or the box against a plane)."""


@dataclass(frozen=True, eq=False)
class Geometry:
    """The world-frame primitives of a scene at N configurations (coordinate first).

    Attributes:
        cap_a, cap_d: shape (3, C, N): each capsule's first end and its direction to the other.
        box_c: shape (3, X, N): each box's centre.
        box_r: shape (3, 3, X, N): each box's axes (columns).
        q: shape (N, 14), rad: the configurations.
    """

    cap_a: np.ndarray
    cap_d: np.ndarray
    box_c: np.ndarray
    box_r: np.ndarray
    q: np.ndarray

    @property
    def count(self) -> int:
        return self.q.shape[0]

    def columns(self, which: np.ndarray) -> Geometry:
        """The primitives at the configurations ``which`` (indices) only."""
        return Geometry(
            cap_a=self.cap_a[..., which],
            cap_d=self.cap_d[..., which],
            box_c=self.box_c[..., which],
            box_r=self.box_r[..., which],
            q=self.q[which],
        )


@dataclass(frozen=True, eq=False)
class Pairs:
    """Checked pairs of one group: ``first``, ``second`` index the group's primitives (e.g. the
    capsule and the box of ``cx``); ``rows`` are the pairs' rows in the scene's gap array."""

    first: np.ndarray
    second: np.ndarray
    rows: np.ndarray


@dataclass(frozen=True, eq=False)
class Scene:
    """The bodies and checked pairs of one request (model, obstacles, held objects).

    Attributes:
        model: the robot.
        ids: every body's id, capsules first, then boxes, then planes.
        cap_arm: shape (C,): the arm of each capsule, -1 when static.
        cap_frames: shape (C, 2): the frames of a moving capsule's two ends (-1: static).
        cap_offsets: shape (C, 2, 3): the ends' offsets in those frames (a static capsule's
            world points).
        cap_radius: shape (C,).
        box_arm: shape (X,): the arm of each box, -1 when static.
        box_pose: shape (X, 3, 4): the box's axes and centre in the flange frame of its arm
            (moving) or the world frame (static).
        box_half: shape (3, X).
        plane_normal: shape (3, L), unit; plane_offset: shape (L,): ``n . x <= offset`` solid.
        groups: the pairs of each group of :data:`GROUPS`.
        pair_kind: shape (P,): index into :data:`KINDS` of each pair.
        pair_bodies: shape (P, 2): the pair's bodies (into ``ids``) as reported: the arm body
            first, the first arm's first.
        pair_swapped: shape (P,) bool: whether the reported order is the group's reversed.
        pair_reach: shape (14, P), model units per rad: the pair's motion bound per joint.
    """

    model: RobotModel
    ids: tuple[str, ...]
    cap_arm: np.ndarray
    cap_frames: np.ndarray
    cap_offsets: np.ndarray
    cap_radius: np.ndarray
    box_arm: np.ndarray
    box_pose: np.ndarray
    box_half: np.ndarray
    plane_normal: np.ndarray
    plane_offset: np.ndarray
    groups: dict[str, Pairs]
    pair_kind: np.ndarray
    pair_bodies: np.ndarray
    pair_swapped: np.ndarray
    pair_reach: np.ndarray

    @property
    def pair_count(self) -> int:
        return int(self.pair_kind.size)

    @cached_property
    def body_arm(self) -> np.ndarray:
        """Shape (B,): the arm of each body (into ``ids``), -1 when static."""
        planes = np.full(self.plane_offset.size, -1)
        return np.concatenate([self.cap_arm, self.box_arm, planes]).astype(int)

    @cached_property
    def cheap_pairs(self) -> np.ndarray:
        """Shape (P,) bool: the capsule-capsule and capsule-plane pairs."""
        cheap = np.zeros(self.pair_count, dtype=bool)
        for name in ("cc", "cp"):
            cheap[self.groups[name].rows] = True
        return cheap

    @cached_property
    def pair_kinds(self) -> np.ndarray:
        """Shape (P,), int64: :attr:`pair_kind` as the compiled kernels take it."""
        return np.array(self.pair_kind, dtype=np.int64)

    @cached_property
    def pair_rank(self) -> np.ndarray:
        """Shape (P,), int64: each pair's rank in the order of its two body ids (as reported):
        of equal gaps the report names the pair whose ids come first."""
        names = [(self.ids[u], self.ids[v]) for u, v in self.pair_bodies]
        rank = np.empty(len(names), dtype=np.int64)
        rank[sorted(range(len(names)), key=names.__getitem__)] = np.arange(len(names))
        return rank

    @cached_property
    def kind_rows(self) -> dict[int, np.ndarray]:
        """Per kind (index into :data:`KINDS`), the rows of its pairs."""
        return {k: np.flatnonzero(self.pair_kind == k) for k in range(len(KINDS))}

    @cached_property
    def kinds_present(self) -> tuple[int, ...]:
        """The kinds (indices into :data:`KINDS`) that have at least one pair, in order."""
        return tuple(int(k) for k in np.unique(self.pair_kind))

    @cached_property
    def pair_table(self) -> np.ndarray:
        """Shape (P, 4), int64: every pair as the compiled gaps take it (:mod:`.kernels._pairs`):
        its group (index into :data:`GROUPS`), the group's first and second primitive, its row."""
        table = [
            np.stack([np.full(pairs.rows.size, k), pairs.first, pairs.second, pairs.rows], axis=1)
            for k, pairs in enumerate(self.groups[name] for name in GROUPS)
        ]
        return np.ascontiguousarray(np.concatenate(table).astype(np.int64).reshape(-1, 4))

    @cached_property
    def kernel_bodies(self) -> tuple[np.ndarray, ...]:
        """The bodies as the compiled primitives take them (contiguous, int64 indices)."""
        return (
            np.array(self.cap_arm, dtype=np.int64),
            np.array(self.cap_frames, dtype=np.int64).reshape(-1, 2),
            np.array(self.cap_offsets, dtype=float).reshape(-1, 2, 3),
            np.array(self.box_arm, dtype=np.int64),
            np.array(self.box_pose, dtype=float).reshape(-1, 3, 4),
        )

    @cached_property
    def kernel_shapes(self) -> tuple[np.ndarray, ...]:
        """The radii, half sizes and half-spaces as the compiled gaps take them."""
        return (
            np.array(self.cap_radius, dtype=float),
            np.array(self.box_half, dtype=float).reshape(3, -1),
            np.array(self.plane_normal, dtype=float).reshape(3, -1),
            np.array(self.plane_offset, dtype=float),
        )

    @cached_property
    def approach_arrays(self) -> tuple[Any, ...]:
        """The scene as the compiled verification takes it (:mod:`.kernels._approach`, built once
        per scene): the pair table in row order, each pair's kind, rank and cheapness, the
        bodies' and pairs' motion bounds per joint (14, B) and (14, P), both chains' constants,
        the bodies of :func:`.kernels._pairs.primitives` with the flange frame, and the shapes of
        :func:`.kernels._pairs.pair_gaps`."""
        table = self.pair_table
        arrays = (
            table[np.argsort(table[:, 3])],
            self.pair_kinds,
            self.pair_rank,
            self.cheap_pairs,
            np.asarray(self.body_reach, dtype=float),
            np.asarray(self.pair_reach, dtype=float),
            *pair_constants(self.model),
            *self.kernel_bodies,
        )
        return (  # C-ordered, writable copies: the kernel's signature
            *(np.array(a, order="C") for a in arrays),
            FLANGE_FRAME,
            *(np.array(a, order="C") for a in self.kernel_shapes),
        )

    # --- geometry ---------------------------------------------------------------------------

    def geometry(self, q: np.ndarray) -> Geometry:
        """The primitives at configurations q (N, 14), rad (compiled:
        :func:`.kernels._pairs.primitives`)."""
        q = writable(q)
        count = q.shape[0]
        cap_a = np.empty((3, self.cap_arm.size, count))
        cap_d = np.empty_like(cap_a)
        box_c = np.empty((3, self.box_arm.size, count))
        box_r = np.empty((3, 3, self.box_arm.size, count))
        rows, bases = pair_constants(self.model)
        _pairs().primitives(
            q, rows, bases, *self.kernel_bodies, FLANGE_FRAME, cap_a, cap_d, box_c, box_r
        )
        return Geometry(cap_a=cap_a, cap_d=cap_d, box_c=box_c, box_r=box_r, q=q)

    # --- gaps -------------------------------------------------------------------------------

    def gaps(self, g: Geometry) -> np.ndarray:
        """Shape (P, N), model units: every pair's surface gap at every configuration of g
        (compiled: :func:`.kernels._pairs.pair_gaps`)."""
        out = np.empty((self.pair_count, g.count))
        _pairs().pair_gaps(
            self.pair_table,
            g.cap_a,
            g.cap_d,
            g.box_c,
            g.box_r,
            *self.kernel_shapes,
            out,
            _NO_POINTS,
        )
        return out

    def least(self, g: Geometry) -> np.ndarray:
        """Shape (N,): the least gap of every configuration of g (+inf without pairs)."""
        if self.pair_count == 0:
            return np.full(g.count, np.inf)
        return self.gaps(g).min(axis=0)

    def witness(self, g: Geometry, pair: int, sample: int) -> tuple[np.ndarray, np.ndarray]:
        """The closest points (each (3,), world frame) of ``pair`` at sample ``sample`` of g,
        in the reported order."""
        where = np.flatnonzero(self.pair_table[:, 3] == pair)
        if where.size == 0:
            raise ValueError(f"no pair {pair}")
        row = self.pair_table[int(where[0])].copy()
        row[3] = 0
        one = np.s_[..., sample : sample + 1]
        points = np.empty((1, 1, 2, 3))
        _pairs().pair_gaps(
            row[None],
            g.cap_a[one],
            g.cap_d[one],
            g.box_c[one],
            g.box_r[one],
            *self.kernel_shapes,
            np.empty((1, 1)),
            points,
        )
        out = points[0, 0]
        a, b = out
        return (b, a) if self.pair_swapped[pair] else (a, b)

    # --- bounds and pruning -------------------------------------------------------------------

    def bounds(self, steps: np.ndarray) -> np.ndarray:
        """Shape (P, M): each pair's motion bound over M joint steps |dq| (M, 14), rad."""
        return (steps @ self.pair_reach).T

    def subset(self, keep: np.ndarray) -> Scene:
        """The scene with only the pairs ``keep`` (P,) bool (rows renumbered; the bodies'
        bounds kept)."""
        rows = np.cumsum(keep) - 1
        groups = {}
        for name, pairs in self.groups.items():
            mask = keep[pairs.rows]
            groups[name] = Pairs(pairs.first[mask], pairs.second[mask], rows[pairs.rows[mask]])
        subset = replace(
            self,
            groups=groups,
            pair_kind=self.pair_kind[keep],
            pair_bodies=self.pair_bodies[keep],
            pair_swapped=self.pair_swapped[keep],
            pair_reach=self.pair_reach[:, keep],
        )
        for known in ("body_reach", "kernel_bodies", "kernel_shapes"):  # the same bodies
            if known in self.__dict__:
                subset.__dict__[known] = self.__dict__[known]
        subset.__dict__["pair_rank"] = self.pair_rank[keep]  # the same order of the pairs kept
        table = self.pair_table[keep[self.pair_table[:, 3]]]
        table[:, 3] = rows[table[:, 3]]
        subset.__dict__["pair_table"] = table
        return subset

    def without_kind(self, kind: str) -> Scene:
        """The scene without the pairs of ``kind`` (one of :data:`KINDS`)."""
        return self.subset(self.pair_kind != KINDS.index(kind))

    def lower_bounds(self, g: Geometry, spread: np.ndarray) -> np.ndarray:
        """Shape (P,): a lower bound of each pair's gap anywhere on a motion whose samples'
        primitives are g and on which each body's points stay within ``spread`` (B,) of their
        place at some sample: the distance between the pair's two bodies' bounding boxes over
        the samples, each grown by its spread (half-spaces: the box's height above them)
        (compiled: :func:`.kernels._pairs.lower_bounds`)."""
        out = np.empty(self.pair_count)
        _pairs().lower_bounds(
            self.pair_table,
            g.cap_a,
            g.cap_d,
            g.box_c,
            g.box_r,
            *self.kernel_shapes,
            writable(spread),
            out,
        )
        return out

    @cached_property
    def body_reach(self) -> np.ndarray:
        """Shape (14, B): each body's motion bound per joint (model units per rad)."""
        return _body_reach(self)

    @cached_property
    def fixed_ends(self) -> np.ndarray:
        """Shape (C, 2) bool: the capsule ends that no joint moves (:func:`_fixed_ends`)."""
        return _fixed_ends(self)


_NO_POINTS = np.empty((0, 0, 2, 3))
"""The compiled gaps' closest points, not asked for."""


def _pairs() -> ModuleType:
    """The compiled pairs (:mod:`.kernels._pairs`), imported at first use (importing the planner
    loads no compiler)."""
    return compiled("pairs")


_MODEL_SCENES: WeakKeyDictionary[RobotModel, Scene] = WeakKeyDictionary()


def build_scene(
    model: RobotModel,
    obstacles: tuple[Shape, ...] = (),
    held: tuple[tuple[Shape, ...], tuple[Shape, ...]] = ((), ()),
) -> Scene:
    """The scene of a request: the model's arms, tools, surroundings and allowed contacts, the
    request's obstacles (world frame) and held objects (per arm, flange frame). A model's own
    scene (no obstacles, nothing held) is built once and shared (a scene is immutable)."""
    if any(held):
        return _build_scene(model, obstacles, held)
    scene = _MODEL_SCENES.get(model)
    if scene is None:
        scene = _build_scene(model, (), ((), ()))
        _MODEL_SCENES[model] = scene
    if not obstacles:
        return scene
    key = tuple(_shape_key(shape) for shape in obstacles)
    found = _OBSTACLE_SCENES.get(model, key)
    if found is None:
        found = _with_obstacles(scene, obstacles)
        _OBSTACLE_SCENES.keep(model, key, found)
    return found


SCENE_CACHE_SIZE = 16
"""Scenes with obstacles kept per model, the most recently used: a controller that sends the
same obstacles again gets the scene built for them (about 0.15 ms for 8 shapes) at once."""
CACHED_PAIRS = 2048
"""Checked pairs above which a scene with obstacles is not kept (its arrays take about 200 B a
pair: the kept scenes stay below 7 MB however many obstacles the requests bring)."""

K = TypeVar("K")
"""The key type of a :class:`SceneCache`."""


class SceneCache(Generic[K]):
    """Per model, the latest :data:`SCENE_CACHE_SIZE` scenes by key (the most recently used
    kept), scenes of more than :data:`CACHED_PAIRS` pairs not kept."""

    def __init__(self) -> None:
        self._known: WeakKeyDictionary[RobotModel, OrderedDict[K, Scene]] = WeakKeyDictionary()

    def get(self, model: RobotModel, key: K) -> Scene | None:
        """The scene kept for ``key``, made the most recently used, or ``None``."""
        known = self._known.get(model)
        found = None if known is None else known.get(key)
        if known is not None and found is not None:
            known.move_to_end(key)
        return found

    def keep(self, model: RobotModel, key: K, scene: Scene) -> None:
        """Keep ``scene`` for ``key`` (unless it is too large), the oldest let go."""
        if scene.pair_count > CACHED_PAIRS:
            return
        known = self._known.setdefault(model, OrderedDict())
        known[key] = scene
        if len(known) > SCENE_CACHE_SIZE:
            known.popitem(last=False)


_OBSTACLE_SCENES: SceneCache[tuple[Any, ...]] = SceneCache()
"""The scenes of obstacle shapes, by the shapes' values (:func:`_shape_key`)."""


def _shape_key(shape: Shape) -> tuple[Any, ...]:
    """What makes two shapes the same body: their type and every field (arrays by value)."""
    values = (getattr(shape, f.name) for f in fields(shape))
    return (
        type(shape).__name__,
        *(v.tobytes() if isinstance(v, np.ndarray) else v for v in values),
    )


def _with_obstacles(base: Scene, obstacles: tuple[Shape, ...]) -> Scene:
    """``base`` (a model's own scene) with static ``obstacles`` added: each a body checked
    against every arm body (kind ``world``; the model's allowed contacts name no obstacle).
    The same pairs as :func:`_build_scene` builds, the obstacles' after the model's."""
    capsules: list[Any] = []
    boxes: list[Any] = []
    planes: list[Any] = []
    for shape in obstacles:
        _add_shape(capsules, boxes, planes, f"obstacle.{shape.name}", -1, shape)
    c0, x0, l0 = base.cap_radius.size, base.box_half.shape[1], base.plane_offset.size
    nc, nx, nl = len(capsules), len(boxes), len(planes)
    old = np.asarray(base.pair_bodies)
    shift = np.where(old >= c0, nc, 0) + np.where(old >= c0 + x0, nx, 0)
    ids = (
        base.ids[:c0]
        + tuple(c[0] for c in capsules)
        + base.ids[c0 : c0 + x0]
        + tuple(b[0] for b in boxes)
        + base.ids[c0 + x0 :]
        + tuple(p[0] for p in planes)
    )
    moving_caps = np.flatnonzero(base.cap_arm >= 0)
    moving_boxes = np.flatnonzero(base.box_arm >= 0)
    rows = base.pair_count
    added: dict[str, list[np.ndarray]] = {n: [] for n in GROUPS}
    bodies, swapped = [], []

    def add(
        count: int,
        blocks: tuple[tuple[str, np.ndarray, int, int, bool], ...],
        body_of: Callable[[np.ndarray], np.ndarray],
    ) -> None:
        """Pairs of ``count`` obstacles of one kind, obstacle by obstacle, each one's pairs
        the blocks in order: (group, the arm primitives, their first body, whether the
        obstacle is the group's first, its index offset among the group's primitives).
        ``body_of`` maps obstacle numbers (0 to count - 1) to their body indices."""
        nonlocal rows
        per = sum(block[1].size for block in blocks)
        if count == 0 or per == 0:
            return
        k = np.arange(count)[:, None]
        start = 0
        block_bodies, block_swapped = [], []
        for group, m, body0, offset, obstacle_first in blocks:
            if m.size:
                index = np.broadcast_to(offset + k, (count, m.size))
                mine = np.broadcast_to(m[None, :], (count, m.size))
                first, second = (index, mine) if obstacle_first else (mine, index)
                at = rows + k * per + start + np.arange(m.size)[None, :]
                added[group].append(np.stack([first.ravel(), second.ravel(), at.ravel()]))
                body = np.broadcast_to(body0 + m[None, :], (count, m.size))
                block_bodies.append(
                    np.stack([body, np.broadcast_to(body_of(k), (count, m.size))], axis=-1)
                )
                block_swapped.append(np.full((count, m.size), obstacle_first))
                start += m.size
        bodies.append(np.concatenate(block_bodies, axis=1).reshape(-1, 2))  # in row order
        swapped.append(np.concatenate(block_swapped, axis=1).ravel())
        rows += count * per

    add(  # an obstacle capsule: index c0 + k
        nc,
        (("cc", moving_caps, 0, c0, False), ("cx", moving_boxes, c0 + nc, c0, True)),
        lambda k: c0 + k,
    )
    add(  # an obstacle box: index x0 + k, body c0 + nc + x0 + k
        nx,
        (("cx", moving_caps, 0, x0, False), ("xx", moving_boxes, c0 + nc, x0, False)),
        lambda k: c0 + nc + x0 + k,
    )
    add(  # an obstacle plane: index l0 + k
        nl,
        (("cp", moving_caps, 0, l0, False), ("xp", moving_boxes, c0 + nc, l0, False)),
        lambda k: c0 + nc + x0 + nx + l0 + k,
    )
    groups = {}
    for name, pairs in base.groups.items():
        extra = np.concatenate(added[name], axis=1) if added[name] else np.zeros((3, 0), int)
        groups[name] = Pairs(
            np.concatenate([pairs.first, extra[0]]).astype(int),
            np.concatenate([pairs.second, extra[1]]).astype(int),
            np.concatenate([pairs.rows, extra[2]]).astype(int),
        )
    new_bodies = np.concatenate(bodies) if bodies else np.zeros((0, 2), int)
    pair_bodies = np.concatenate([old + shift, new_bodies]).astype(int)
    reach = base.body_reach
    body_reach = np.concatenate(
        [
            reach[:, :c0],
            np.zeros((JOINT_COUNT, nc)),
            reach[:, c0 : c0 + x0],
            np.zeros((JOINT_COUNT, nx)),
            reach[:, c0 + x0 :],
            np.zeros((JOINT_COUNT, nl)),
        ],
        axis=1,
    )
    cap_ends = np.array([c[4] for c in capsules], dtype=float).reshape(-1, 2, 3)
    scene = Scene(
        model=base.model,
        ids=ids,
        cap_arm=np.concatenate([base.cap_arm, np.full(nc, -1)]).astype(int),
        cap_frames=np.concatenate([base.cap_frames, np.full((nc, 2), -1)]).astype(int),
        cap_offsets=np.concatenate([base.cap_offsets, cap_ends]),
        cap_radius=np.concatenate([base.cap_radius, [c[5] for c in capsules]]),
        box_arm=np.concatenate([base.box_arm, np.full(nx, -1)]).astype(int),
        box_pose=np.concatenate(
            [base.box_pose, np.array([b[3] for b in boxes], dtype=float).reshape(-1, 3, 4)]
        ),
        box_half=np.concatenate(
            [base.box_half, np.array([b[4] for b in boxes], dtype=float).reshape(-1, 3).T], axis=1
        ),
        plane_normal=np.concatenate(
            [base.plane_normal, np.array([p[1] for p in planes], dtype=float).reshape(-1, 3).T],
            axis=1,
        ),
        plane_offset=np.concatenate([base.plane_offset, [p[2] for p in planes]]),
        groups=groups,
        pair_kind=np.concatenate(
            [base.pair_kind, np.full(rows - base.pair_count, KINDS.index(WORLD))]
        ).astype(int),
        pair_bodies=pair_bodies,
        pair_swapped=np.concatenate([base.pair_swapped, *swapped]).astype(bool)
        if swapped
        else base.pair_swapped,
        pair_reach=body_reach[:, pair_bodies[:, 0]] + body_reach[:, pair_bodies[:, 1]],
    )
    scene.__dict__["body_reach"] = body_reach
    return scene


def _build_scene(
    model: RobotModel,
    obstacles: tuple[Shape, ...],
    held: tuple[tuple[Shape, ...], tuple[Shape, ...]],
) -> Scene:
    """:func:`build_scene`, built."""
    capsules: list[tuple[str, int, str, tuple[int, int], np.ndarray, float]] = []
    boxes: list[tuple[str, int, str, np.ndarray, np.ndarray]] = []
    planes: list[tuple[str, np.ndarray, float]] = []
    # role: "link" (with its order in the arm), "tool", "held", "static"
    roles: dict[str, tuple[str, int]] = {}
    for m, arm in enumerate(model.arms):
        for k, link in enumerate(arm.links):
            body = f"{arm.name}.{link.name}"
            capsules.append(
                (
                    body,
                    m,
                    "link",
                    (link.start_frame, link.end_frame),
                    np.stack([link.start_xyz, link.end_xyz]),
                    link.radius,
                )
            )
            roles[body] = ("link", k)
        for role, shapes in (("tool", arm.tool), ("held", held[m])):
            for shape in shapes:
                body = f"{arm.name}.{role}.{shape.name}"
                roles[body] = (role, 0)
                _add_shape(capsules, boxes, planes, body, m, shape)
    static_shapes = [(f"world.{s.name}", s) for s in model.world] + [
        (f"obstacle.{s.name}", s) for s in obstacles
    ]
    for body, shape in static_shapes:
        roles[body] = ("static", 0)
        _add_shape(capsules, boxes, planes, body, -1, shape)
    # Moving primitives first within each kind (the geometry fills them first).
    capsules.sort(key=lambda c: c[1] < 0)
    boxes.sort(key=lambda b: b[1] < 0)
    ids = tuple([c[0] for c in capsules] + [b[0] for b in boxes] + [p[0] for p in planes])
    arm_of = (
        {c[0]: c[1] for c in capsules} | {b[0]: b[1] for b in boxes} | {p[0]: -1 for p in planes}
    )
    kind_of = (
        {c[0]: "c" for c in capsules} | {b[0]: "x" for b in boxes} | {p[0]: "p" for p in planes}
    )
    local = {}
    for i, c in enumerate(capsules):
        local[c[0]] = i
    for i, b in enumerate(boxes):
        local[b[0]] = i
    for i, p in enumerate(planes):
        local[p[0]] = i
    index = {body: i for i, body in enumerate(ids)}
    allowed = {frozenset(pair) for pair in model.allowed_contacts}
    last_link = {m: f"{arm.name}.{arm.links[-1].name}" for m, arm in enumerate(model.arms)}
    pairs: list[tuple[str, str, int]] = []
    for i, u in enumerate(ids):
        for v in ids[i + 1 :]:
            kind = _pair_kind(u, v, arm_of, roles, last_link)
            if kind is not None and frozenset((u, v)) not in allowed:
                pairs.append((u, v, kind))
    groups: dict[str, list[tuple[int, int, int, bool]]] = {n: [] for n in GROUPS}
    pair_kind, pair_bodies, pair_swapped = [], [], []
    for row, (u, v, kind) in enumerate(pairs):
        # reported order: the arm body first (the first arm's first)
        if arm_of[u] < 0 or (arm_of[v] >= 0 and arm_of[v] < arm_of[u]):
            u, v = v, u
        ku, kv = kind_of[u], kind_of[v]
        order = {"c": 0, "x": 1, "p": 2}
        swapped = order[ku] > order[kv]
        one, other = (v, u) if swapped else (u, v)
        group = {"cc": "cc", "cp": "cp", "cx": "cx", "xp": "xp", "xx": "xx"}[
            kind_of[one] + kind_of[other]
        ]
        groups[group].append((local[one], local[other], row, swapped))
        pair_kind.append(kind)
        pair_bodies.append((index[u], index[v]))
        pair_swapped.append(swapped)
    cap_frames = np.array([c[3] for c in capsules], dtype=int).reshape(-1, 2)
    cap_offsets = np.array([c[4] for c in capsules], dtype=float).reshape(-1, 2, 3)
    scene = Scene(
        model=model,
        ids=ids,
        cap_arm=np.array([c[1] for c in capsules], dtype=int),
        cap_frames=cap_frames,
        cap_offsets=cap_offsets,
        cap_radius=np.array([c[5] for c in capsules], dtype=float),
        box_arm=np.array([b[1] for b in boxes], dtype=int),
        box_pose=np.array([b[3] for b in boxes], dtype=float).reshape(-1, 3, 4),
        box_half=np.array([b[4] for b in boxes], dtype=float).reshape(-1, 3).T,
        plane_normal=np.array([p[1] for p in planes], dtype=float).reshape(-1, 3).T,
        plane_offset=np.array([p[2] for p in planes], dtype=float),
        groups={
            n: Pairs(
                np.array([x[0] for x in groups[n]], dtype=int),
                np.array([x[1] for x in groups[n]], dtype=int),
                np.array([x[2] for x in groups[n]], dtype=int),
            )
            for n in GROUPS
        },
        pair_kind=np.array(pair_kind, dtype=int),
        pair_bodies=np.array(pair_bodies, dtype=int).reshape(-1, 2),
        pair_swapped=np.array(pair_swapped, dtype=bool),
        pair_reach=np.zeros((JOINT_COUNT, len(pairs))),
    )
    reach = scene.body_reach
    first, second = scene.pair_bodies.T if len(pairs) else (np.zeros(0, int), np.zeros(0, int))
    built = replace(scene, pair_reach=reach[:, first] + reach[:, second])
    built.__dict__["body_reach"] = reach  # the cached property, computed once
    return built


def _add_shape(
    capsules: list[Any], boxes: list[Any], planes: list[Any], body: str, arm: int, shape: Shape
) -> None:
    """Append ``shape`` as the primitive of ``body`` (``arm`` -1: static, world frame; else in
    the flange frame of ``arm``)."""
    flange = (FLANGE_FRAME, FLANGE_FRAME) if arm >= 0 else (-1, -1)
    if isinstance(shape, Sphere):
        capsules.append(
            (body, arm, "shape", flange, np.stack([shape.center, shape.center]), shape.radius)
        )
    elif isinstance(shape, Capsule):
        capsules.append((body, arm, "shape", flange, np.stack([shape.a, shape.b]), shape.radius))
    elif isinstance(shape, Box):
        pose = np.concatenate([shape.rotation, shape.center[:, None]], axis=1)
        boxes.append((body, arm, "shape", pose, shape.half_sizes))
    elif isinstance(shape, Plane):
        planes.append((body, shape.normal, float(shape.normal @ shape.point)))


def _pair_kind(
    u: str,
    v: str,
    arm_of: dict[str, int],
    roles: dict[str, tuple[str, int]],
    last_link: dict[int, str],
) -> int | None:
    """The kind (index into :data:`KINDS`) of the pair u, v, or ``None`` if it is not checked."""
    mu, mv = arm_of[u], arm_of[v]
    if mu < 0 and mv < 0:
        return None
    if mu < 0 or mv < 0:
        return KINDS.index(WORLD)
    if mu != mv:
        return KINDS.index(ARM_ARM)
    (ru, ku), (rv, kv) = roles[u], roles[v]
    if ru == "link" and rv == "link":
        return KINDS.index(SELF) if abs(ku - kv) > 1 else None
    if ru != "link" and rv != "link":
        return None  # tool shapes and held objects against each other
    link = u if ru == "link" else v
    return None if link == last_link[mu] else KINDS.index(SELF)


def _on_axis(dh: np.ndarray, joint: int, frame: int) -> bool:
    """Whether frame ``frame``'s origin lies on the axis of joint ``joint`` (frame ``joint``'s
    z axis) in every configuration of an arm with DH rows ``dh`` (7, 4): it comes before the
    joint, or the joint's own row has ``a = 0`` (its ``d`` runs along the axis) and the rows
    between have neither ``a`` nor ``d``."""
    if frame <= joint:
        return True
    return dh[joint, 0] == 0.0 and not dh[joint + 1 : frame, [0, 2]].any()


_CHAIN: WeakKeyDictionary[RobotModel, tuple[np.ndarray, np.ndarray]] = WeakKeyDictionary()


def _chain(model: RobotModel) -> tuple[np.ndarray, np.ndarray]:
    """Per model (cached): shapes (2, 7, 8): the chain length from joint j's frame origin to
    frame f's (0 where j >= f: joint j does not move frame f), and whether frame f's origin lies
    on joint j's axis in every configuration (:func:`_on_axis`)."""
    found = _CHAIN.get(model)
    if found is None:
        length = np.zeros((ARM_COUNT, JOINTS_PER_ARM, FLANGE_FRAME + 1))
        on_axis = np.zeros_like(length, dtype=bool)
        for m, arm in enumerate(model.arms):
            steps = np.hypot(arm.dh[:, 0], arm.dh[:, 2])  # frame j to frame j + 1
            for j in range(JOINTS_PER_ARM):
                for f in range(FLANGE_FRAME + 1):
                    length[m, j, f] = steps[j:f].sum() if f > j else 0.0
                    on_axis[m, j, f] = _on_axis(arm.dh, j, f)
        found = (length, on_axis)
        _CHAIN[model] = found
    return found


def _fixed_ends(scene: Scene) -> np.ndarray:
    """Shape (C, 2) bool: whether each capsule end is in the same place at every configuration:
    a static capsule's ends; a moving capsule's end in its arm's base frame (frame 0), or at no
    offset from a frame origin on the axis of every joint before that frame (:func:`_on_axis`),
    such as a shoulder. Other ends count as moving, even where they are not (sound for
    :mod:`._fixed_gaps`, which takes fewer fixed parts for it)."""
    _, on_axis = _chain(scene.model)
    fixed = np.ones((scene.cap_arm.size, 2), dtype=bool)
    moving = np.flatnonzero(scene.cap_arm >= 0)
    arm = scene.cap_arm[moving]
    for e in range(2):
        frame = scene.cap_frames[moving, e]
        origin = ~scene.cap_offsets[moving, e].any(axis=1)
        fixed[moving, e] = (frame == 0) | (origin & on_axis[arm, :, frame].all(axis=1))
    return fixed


def _body_reach(scene: Scene) -> np.ndarray:
    """Shape (14, B): the motion bound per joint of each body (0 for static ones). A point at
    offset o in frame f: ``c_jf + |o|`` for the joints j before f; a capsule the larger of its
    ends', 0 for a joint on whose axis both ends lie (no offsets); a box its centre offset plus
    its half diagonal, from the flange."""
    length, on_axis = _chain(scene.model)
    reach = np.zeros((JOINT_COUNT, len(scene.ids)))
    joints = np.arange(JOINTS_PER_ARM)
    moving = np.flatnonzero(scene.cap_arm >= 0)
    if moving.size:
        arm = scene.cap_arm[moving]
        ends = []
        still = np.ones((moving.size, JOINTS_PER_ARM), dtype=bool)
        for e in range(2):
            frame = scene.cap_frames[moving, e]
            offset = np.linalg.norm(scene.cap_offsets[moving, e], axis=1)
            moved = joints[None, :] < frame[:, None]  # (C, 7)
            ends.append(np.where(moved, length[arm, :, frame] + offset[:, None], 0.0))
            still &= on_axis[arm, :, frame] & (offset == 0.0)[:, None]
        bound = np.where(still, 0.0, np.maximum(ends[0], ends[1]))  # (C, 7)
        rows = arm[:, None] * JOINTS_PER_ARM + joints[None, :]
        reach[rows, moving[:, None]] = bound
    caps = scene.cap_arm.size
    boxes = np.flatnonzero(scene.box_arm >= 0)
    if boxes.size:
        arm = scene.box_arm[boxes]
        corner = np.linalg.norm(scene.box_pose[boxes, :, 3], axis=1) + np.linalg.norm(
            scene.box_half[:, boxes], axis=0
        )
        bound = length[arm, :, FLANGE_FRAME] + corner[:, None]  # every joint moves the flange
        rows = arm[:, None] * JOINTS_PER_ARM + joints[None, :]
        reach[rows, caps + boxes[:, None]] = bound
    return reach


__all__ = [
    "CACHED_PAIRS",
    "GROUPS",
    "KINDS",
    "SCENE_CACHE_SIZE",
    "Geometry",
    "Pairs",
    "Scene",
    "SceneCache",
    "build_scene",
]
