"""The closed-form IK solutions of one S-R-S arm for a pose of its tool frame.

A pose goal (:class:`PoseGoal`) says where an arm's tool frame is to go: the flange, or the
arm's ``tool_frame`` of the model. For a 7-DOF S-R-S arm the configurations that put it there
are a one-parameter family, the arm angle (:mod:`._inverse_kinematics`), times the 8 branches
:data:`BRANCHES` (the signs of sin(theta) of joints 2, 4 and 6). :func:`arm_solutions` gathers
them in closed form:

1. The flange pose gives the wrist point (``d_7`` back along the hand direction, the frame-6 z
   axis). Outside the reach shell of the shoulder: ``UNREACHABLE``, saying how far.
2. Per branch (all 8 in one batch, :class:`ArmTarget`): the feasible arm angles (joints 1-6
   within limits, the hand-forearm limit kept) as closed-form cells (:mod:`._arm_angle_limits`);
   :data:`ARM_ANGLE_SAMPLES` arm angles spread evenly over them, plus the one nearest the
   reference's own arm angle (or only the pinned one).
3. Joints 1-6 follow in closed form, joint 7 from the flange orientation; each joint is taken
   within a turn of the reference, inside its limits. A solution whose tool frame misses the
   goal by more than :data:`POSE_TOLERANCE` (a singular pair) is dropped. None left on any
   branch: ``NO_SOLUTION_WITHIN_LIMITS``.
4. The solutions' gaps to the arm itself and the world (the scene's pairs of that arm but arm
   against arm), now or, for a plan request, as they come up (:func:`check_own`).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from weakref import WeakKeyDictionary

import numpy as np

from ._arm_angle_limits import (
    TWO_PI,
    ArmAngleJoints,
    FeasibleArmAngles,
    arm_angle_joints,
    feasible_arm_angles,
)
from ._errors import NO_SOLUTION_WITHIN_LIMITS, UNREACHABLE, PlanningError
from ._inverse_kinematics import arm_angle
from ._kinematics import dh_matrices, frames
from ._layout import JOINTS_PER_ARM, per_arm
from ._model import ArmModel, RobotModel
from ._scene import ARM_ARM, KINDS, Scene
from ._verification import least_hand_cosines

POSE_TOLERANCE = 1e-9
"""Largest pose error of a solution: model units for the position, rad for the angle."""
ARM_ANGLE_SAMPLES = 32
"""Arm angles per arm and branch spread over the feasible cells."""
BRANCHES = tuple(itertools.product((1, -1), repeat=3))
"""The 8 branches of an S-R-S arm: signs of sin(theta) of joints 2, 4 and 6."""
WRAPS = 2.0 * np.pi * np.arange(-2, 3)
"""Turns (rad) a closed-form joint value may be shifted by to land within its limits."""


@dataclass(frozen=True)
class PoseGoal:
    """Where one arm's tool frame is to go.

    Attributes:
        position: shape (3,), world frame, model units.
        rotation: shape (3, 3), world frame (columns: the tool frame's axes).
        arm_angle: rad, pins the elbow; ``None``: chosen.
    """

    position: np.ndarray
    rotation: np.ndarray
    arm_angle: float | None = None


@dataclass(frozen=True, eq=False)
class ArmSolutions:
    """The IK solutions of one arm within its limits, K of them.

    Attributes:
        arm: the arm's name.
        q: shape (K, 7), rad.
        arm_angle: shape (K,), rad.
        branch: shape (K, 3), the branch signs.
        position_error: shape (K,), model units; angle_error: shape (K,), rad.
        least_gap: shape (K,), model units: least gap of the arm's own and world pairs.
        closest: shape (K, 2): ids (into the scene's) of the bodies of that least gap (-1:
            no pair).
        clear: shape (K,) bool: ``least_gap`` at least the safety distance.
        checked: shape (K,) bool: whether the gaps were computed (solutions of a plan request
            are checked only as their pairs come up, :func:`check_own`; unchecked ones have
            NaN gaps and count as not clear).
    """

    arm: str
    q: np.ndarray
    arm_angle: np.ndarray
    branch: np.ndarray
    position_error: np.ndarray
    angle_error: np.ndarray
    least_gap: np.ndarray
    closest: np.ndarray
    clear: np.ndarray
    checked: np.ndarray
    target: ArmTarget | None = None
    """The goal's :class:`ArmTarget` (shared by every subset)."""

    def take(self, keep: np.ndarray) -> ArmSolutions:
        """The solutions ``keep`` (indices or mask) only."""
        return ArmSolutions(
            self.arm,
            self.q[keep],
            self.arm_angle[keep],
            self.branch[keep],
            self.position_error[keep],
            self.angle_error[keep],
            self.least_gap[keep],
            self.closest[keep],
            self.clear[keep],
            self.checked[keep],
            self.target,
        )


def quaternion_matrix(quaternion: np.ndarray) -> np.ndarray:
    """Shape (3, 3) rotation of a unit quaternion ``[x, y, z, w]`` (4,)."""
    x, y, z, w = (float(v) for v in quaternion)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def _rx(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def flange_target(arm: ArmModel, goal: PoseGoal) -> np.ndarray:
    """Shape (4, 4): the flange pose (world frame) that puts the tool frame at ``goal``."""
    tool = np.eye(4)
    tool[:3, :3], tool[:3, 3] = goal.rotation, goal.position
    return tool @ np.linalg.inv(arm.tool_transform)


def pose_errors(
    arm: ArmModel, q: np.ndarray, goal: PoseGoal, world: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Position (model units) and angle (rad) errors, each (K,), of the tool frame at q (K, 7);
    ``world`` (K, 8, 4, 4): the frames of q if already computed."""
    world = frames(arm, q) if world is None else world
    tool = world[:, 7] @ arm.tool_transform
    position = np.linalg.norm(tool[:, :3, 3] - goal.position, axis=1)
    chord = np.linalg.norm(tool[:, :3, :3] - goal.rotation, axis=(1, 2)) / (2.0 * math.sqrt(2.0))
    return position, 2.0 * np.arcsin(np.clip(chord, 0.0, 1.0))


def _check_reach(arm: ArmModel, wrist: np.ndarray, field: str) -> None:
    """``UNREACHABLE`` when the wrist point (3,) is outside the shoulder's reach shell."""
    s, f = arm.upper_arm, arm.forearm
    distance = float(np.linalg.norm(wrist - arm.shoulder))
    outer, inner = s + f, abs(s - f)
    if inner <= distance <= outer:
        return
    beyond = distance - outer if distance > outer else inner - distance
    where = "beyond its reach" if distance > outer else "inside its inner reach"
    raise PlanningError(
        UNREACHABLE,
        f"arm {arm.name!r}: {field} puts the wrist {beyond:.6g} {where} (the wrist point "
        f"{np.round(wrist, 6).tolist()} is {distance:.6g} from the shoulder, the arm reaches "
        f"[{inner:.6g}, {outer:.6g}])",
        {
            "field": field,
            "arm": arm.name,
            "beyond": beyond,
            "distance": distance,
            "reach": [inner, outer],
        },
    )


def spread(feasible: FeasibleArmAngles, count: int, own: float) -> np.ndarray:
    """Per pose (row) of ``feasible``, the feasible arm angle nearest ``own`` (rad, in
    (-pi, pi]), then ``count`` arm angles spread evenly over the feasible cells (the middles of
    equal pieces of their total length): shape (N, count + 1) rad, NaN rows where nothing is
    feasible. All rows at once (the cells of :class:`FeasibleArmAngles` are sorted and span
    (-pi, pi])."""
    edges, cells = feasible.edges, feasible.feasible
    lo, hi = edges[:, :-1], edges[:, 1:]
    lengths = np.where(cells, hi - lo, 0.0)
    total = lengths.sum(axis=1)
    along = (np.arange(count) + 0.5) / count * total[:, None]  # (N, count)
    ends = np.cumsum(lengths, axis=1)
    which = np.minimum((ends[:, None, :] <= along[:, :, None]).sum(axis=2), lengths.shape[1] - 1)
    rows = np.arange(len(edges))[:, None]
    spread_out = lo[rows, which] + along - (ends[rows, which] - lengths[rows, which])
    best = np.full(len(edges), np.nan)
    gap = np.full(len(edges), np.inf)
    for shift in (0.0, -TWO_PI, TWO_PI):  # the nearest point of each cell, across the wrap
        point = np.clip(own - shift, lo, hi) + shift
        distance = np.where(cells, np.abs(point - own), np.inf)
        k = np.argmin(distance, axis=1)
        nearer = distance[rows[:, 0], k] < gap
        gap = np.where(nearer, distance[rows[:, 0], k], gap)
        best = np.where(nearer, point[rows[:, 0], k], best)
    out = np.hstack([best[:, None], spread_out])
    return np.where((total > 0)[:, None], out, np.nan)


def _into_limits(q: np.ndarray, limits: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """Joint values (K, 7) shifted by whole turns into ``limits`` (7, 2), nearest
    ``reference`` (7,); NaN where no shift fits."""
    shifted = q[:, :, None] + WRAPS
    inside = (shifted >= limits[:, 0, None]) & (shifted <= limits[:, 1, None])
    distance = np.where(inside, np.abs(shifted - reference[:, None]), np.inf)
    pick = np.argmin(distance, axis=2)
    out = np.take_along_axis(shifted, pick[:, :, None], axis=2)[:, :, 0]
    return np.where(inside.any(axis=2), out, np.nan)


def _joint7(arm: ArmModel, world: np.ndarray, flange: np.ndarray) -> np.ndarray:
    """Joint 7 (K,) rad that turns frame 6 of ``world`` (K, 8, 4, 4) into the flange rotation."""
    turn = np.swapaxes(world[:, 6, :3, :3], 1, 2) @ flange[:3, :3] @ _rx(-arm.dh[6, 1])
    return np.arctan2(turn[:, 1, 0], turn[:, 0, 0]) - arm.dh[6, 3]


@dataclass(frozen=True, eq=False)
class ArmTarget:
    """What one arm's pose goal fixes, computed once per request.

    Attributes:
        flange: shape (4, 4), the flange pose that puts the tool frame on the goal.
        joints: the closed-form joints over the arm angle of all :data:`BRANCHES` (one pose
            per branch, in that order).
    """

    flange: np.ndarray
    joints: ArmAngleJoints


def arm_target(arm: ArmModel, goal: PoseGoal, field: str) -> ArmTarget:
    """The :class:`ArmTarget` of ``goal``; ``UNREACHABLE`` outside the reach shell."""
    flange = flange_target(arm, goal)
    hand_direction = flange[:3, :3] @ _rx(-arm.dh[6, 1])[:, 2]
    wrist = flange[:3, 3] - arm.hand * hand_direction
    _check_reach(arm, wrist, field)
    count = len(BRANCHES)
    signs = np.array(BRANCHES).T  # (3, 8): every branch of the one pose at once
    joints = arm_angle_joints(
        arm,
        np.tile(wrist, (count, 1)),
        np.tile(hand_direction, (count, 1)),
        np.zeros(count),
        (signs[0], signs[1], signs[2]),
    )
    return ArmTarget(flange, joints)


def _candidates(
    arm: ArmModel,
    goal: PoseGoal,
    target: ArmTarget,
    reference: np.ndarray,
    least_hand_cosine: float,
    around: tuple[np.ndarray, tuple[int, ...]] | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Joint values (K, 7), arm angles (K,), branches (K, 3) and frames (K, 8, 4, 4) of the
    closed-form solutions over the feasible arm angles of every branch (or, with ``around``,
    at the given arm angles (M,) rad of one branch), before the limit and pose checks."""
    flange = target.flange
    if around is None:
        branches, joints = BRANCHES, target.joints
    else:
        branches, joints = (around[1],), target.joints.sample(BRANCHES.index(around[1]))
    count = len(branches)
    if around is not None:
        psi = np.asarray(around[0], dtype=float)[None]
    elif goal.arm_angle is not None:
        psi = np.full((count, 1), goal.arm_angle)
    else:
        limits = np.array(arm.position_limits)
        limits[6] = (-np.inf, np.inf)  # joint 7 follows from the flange orientation, below
        own = float(arm_angle(arm, reference[None])[0])
        feasible = feasible_arm_angles(joints, limits, least_hand_cosine)
        psi = spread(feasible, ARM_ANGLE_SAMPLES, own)
    q = joints.joints(np.nan_to_num(psi)).reshape(-1, JOINTS_PER_ARM)
    branch = np.repeat(np.array(branches), psi.shape[1], axis=0)
    given = np.isfinite(psi.ravel())
    q, psi, branch = q[given], psi.ravel()[given], branch[given]
    world = frames(arm, np.nan_to_num(q))
    q[:, 6] = _joint7(arm, world, flange)
    a, alpha, d, offset = arm.dh[6]
    world[:, 7] = world[:, 6] @ dh_matrices(q[:, 6] + offset, a, alpha, d)
    return q, np.angle(np.exp(1j * psi)), branch.astype(int), world


def arm_solutions(
    model: RobotModel,
    index: int,
    goal: PoseGoal,
    reference: np.ndarray,
    scene: Scene,
    safety: float,
    field: str,
    around: tuple[np.ndarray, tuple[int, ...]] | None = None,
    check: bool = True,
    target: ArmTarget | None = None,
) -> ArmSolutions:
    """The IK solutions of arm ``index`` for ``goal``, within limits, with their clearance.

    Args:
        reference: shape (14,), rad: each joint is taken within a turn of it (nearest), and the
            other arm stands there for the checks.
        scene: the request's scene; the arm's pairs but arm against arm are checked.
        safety: the least surface gap, model units.
        field: the goal's field name for messages (``goal_poses[0]``).
        around: only these arm angles (M,) rad of this branch (none found: no error).
        check: whether to compute the gaps now (else :func:`check_own` does, as needed).
        target: the goal's :class:`ArmTarget` if already computed.

    Raises:
        PlanningError: ``UNREACHABLE`` (wrist outside the reach shell) or
            ``NO_SOLUTION_WITHIN_LIMITS``.
    """
    arm = model.arms[index]
    columns = slice(JOINTS_PER_ARM * index, JOINTS_PER_ARM * (index + 1))
    own = reference[columns]
    least_hand = float(least_hand_cosines(model)[index])
    target = arm_target(arm, goal, field) if target is None else target
    q, psi, branch, world = _candidates(arm, goal, target, own, least_hand, around)
    q = _into_limits(q, arm.position_limits, own)  # whole turns: the frames stay
    keep = np.isfinite(q).all(axis=1)
    q, psi, branch, world = q[keep], psi[keep], branch[keep], world[keep]
    position_error, angle_error = pose_errors(arm, q, goal, world)
    forearm = world[:, 6, :3, 3] - world[:, 4, :3, 3]
    hand = world[:, 7, :3, 3] - world[:, 6, :3, 3]
    cosine = np.einsum("ki,ki->k", forearm, hand) / (
        np.linalg.norm(forearm, axis=1) * np.linalg.norm(hand, axis=1)
    )
    keep = (position_error <= POSE_TOLERANCE) & (angle_error <= POSE_TOLERANCE)
    keep &= cosine >= least_hand
    if not keep.any() and around is None:
        pinned = (
            "" if goal.arm_angle is None else f" at the pinned arm angle {goal.arm_angle:.6g} rad"
        )
        raise PlanningError(
            NO_SOLUTION_WITHIN_LIMITS,
            f"arm {arm.name!r}: {field} is within reach but has no IK solution within the joint "
            f"and hand-forearm limits{pinned} on any of the {len(BRANCHES)} branches",
            {"field": field, "arm": arm.name},
        )
    q, psi, branch = q[keep], psi[keep], branch[keep]
    count = len(q)
    solutions = ArmSolutions(
        arm=arm.name,
        q=q,
        arm_angle=psi,
        branch=branch,
        position_error=position_error[keep],
        angle_error=angle_error[keep],
        least_gap=np.full(count, np.nan),
        closest=np.full((count, 2), -1),
        clear=np.zeros(count, dtype=bool),
        checked=np.zeros(count, dtype=bool),
        target=target,
    )
    if check:
        check_own(solutions, scene, index, reference, safety, np.arange(count))
    return solutions


def check_own(
    solutions: ArmSolutions,
    scene: Scene,
    index: int,
    reference: np.ndarray,
    safety: float,
    which: np.ndarray,
) -> None:
    """Compute the gaps of arm ``index``'s solutions ``which`` (indices) not yet checked, in
    place (the other arm at ``reference`` (14,), which its own and world pairs ignore)."""
    which = which[~solutions.checked[which]]
    if not which.size:
        return
    least, closest = _own_gaps(scene, index, solutions.q[which], reference)
    solutions.least_gap[which] = least
    solutions.closest[which] = closest
    solutions.clear[which] = least >= safety
    solutions.checked[which] = True


def _own_gaps(
    scene: Scene, index: int, q: np.ndarray, reference: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Least gap (K,) of arm ``index``'s own and world pairs at its joints q (K, 7), the other
    arm at ``reference`` (14,), and the bodies (K, 2) of that least gap (-1: no pair)."""
    keep = (scene.pair_kind != KINDS.index(ARM_ARM)) & (
        scene.body_arm[scene.pair_bodies[:, 0]] == index
    )
    full = np.tile(reference, (q.shape[0], 1))
    full[:, JOINTS_PER_ARM * index : JOINTS_PER_ARM * (index + 1)] = q
    return least_gaps(scene, keep, full)


_PARTS: WeakKeyDictionary[Scene, dict[bytes, Scene]] = WeakKeyDictionary()
"""Per scene, its subsets by the pairs kept (a scene is immutable; a request asks for the same
two or three subsets many times)."""


def least_gaps(scene: Scene, keep: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Least gap (N,) of the pairs ``keep`` (P,) bool at configurations q (N, 14), and its
    bodies (N, 2) (-1 without pairs)."""
    if not keep.any():
        return np.full(q.shape[0], np.inf), np.full((q.shape[0], 2), -1)
    parts = _PARTS.setdefault(scene, {})
    part = parts.get(key := keep.tobytes())
    if part is None:
        part = parts[key] = scene.subset(keep)
    gaps = part.gaps(part.geometry(q))
    row = np.argmin(gaps, axis=0)
    return gaps[row, np.arange(q.shape[0])], part.pair_bodies[row]


def solve_poses(
    model: RobotModel,
    goals: tuple[PoseGoal, PoseGoal],
    reference: np.ndarray,
    scene: Scene,
    safety: float,
    field: str = "goal_poses",
    check: bool = True,
) -> tuple[ArmSolutions, ArmSolutions]:
    """Both arms' :func:`arm_solutions` (the first arm's errors first)."""
    return per_arm(
        lambda i: arm_solutions(
            model, i, goals[i], reference, scene, safety, f"{field}[{i}]", check=check
        )
    )


__all__ = [
    "ARM_ANGLE_SAMPLES",
    "BRANCHES",
    "POSE_TOLERANCE",
    "ArmSolutions",
    "ArmTarget",
    "PoseGoal",
    "arm_solutions",
    "arm_target",
    "check_own",
    "least_gaps",
    "pose_errors",
    "quaternion_matrix",
    "solve_poses",
]
