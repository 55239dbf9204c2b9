"""Independent check of a sampled plan before it is returned.

Checks, at every sample: joint position, velocity and acceleration limits and, on the arms whose
model sets ``min_hand_forearm_angle``, the hand-forearm angle; and the surface gap of every
checked pair of bodies of the request's :class:`~._scene.Scene` (arm against arm, arms, tools and
held objects against the surroundings and the obstacles, each arm against itself), at every
sample *and between samples*. Between two samples the controller moves on the straight
joint-space line, on which a pair's gap changes by at most the pair's motion bound (the sum of
its bodies' bounds, :mod:`._scene`). An interval whose end gaps ``g0, g1`` of a pair with bound
``B`` satisfy ``(g0 + g1 - B) / 2 >= safety`` keeps that pair apart; an interval where every pair
is kept apart is safe. Other intervals are cut into :data:`SUBDIVISIONS` pieces and checked
again, down to :data:`MAX_SUBDIVISION_DEPTH` levels, after which an uncertified interval fails
the check.

Before that, every pair is checked at the motion's first and last samples (a start or goal in
collision is refused with ``IN_COLLISION``), and pairs that cannot come closer than the least
gap of their kind found there are set aside: the bounding boxes of their two bodies over the
samples, grown by how far a body's points can stray between samples (half its largest motion
bound over an interval), are farther apart than that. The least gap of each kind is then exact
over the samples checked.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ._errors import (
    IN_COLLISION,
    NO_COLLISION_FREE_PATH,
    OUT_OF_LIMITS,
    WORK_LIMIT,
    PlanningError,
)
from ._geometry import dot, norm
from ._kinematics import ELBOW, HAND, WRIST, pair_points
from ._layout import JOINT_COUNT
from ._model import RobotModel
from ._scene import KINDS, Geometry, Scene
from .kernels import compiled, writable

SUBDIVISIONS = 8
"""Pieces each uncertified sample interval is cut into."""
MAX_SUBDIVISION_DEPTH = 4
"""Levels of subdivision before an uncertified interval counts as a collision."""
COARSE_SAMPLES = 200
"""Motions of at least this many samples whose points are not given are first checked on
every :data:`KNOT_SPACING`-th sample only (see :func:`closest_approach`); shorter ones at once
on every sample (two rounds of numpy calls cost more than they save there)."""
KNOT_SPACING = 3
"""Samples from one knot of the first round of a long motion's check to the next."""
MAX_REFINED_ROWS = 1 << 17
"""Configurations that the subdivision of one motion's check may add between its samples, all
levels together; a motion whose refinement would need more is refused as ``WORK_LIMIT`` (a
safety distance that the bodies keep only just, over many sample intervals)."""
_PIECES = np.linspace(0.0, 1.0, SUBDIVISIONS + 1)
"""Shape (SUBDIVISIONS + 1,): where an interval is cut, as fractions of it (ends included;
writable, as the kernels take it, and never written)."""
LIMIT_TOLERANCE = 1e-9
"""Relative slack on velocity and acceleration limits (rounding of the time law)."""
POSITION_TOLERANCE = 1e-12
"""Slack (rad) on position limits."""
HAND_ANGLE_TOLERANCE = 1e-9
"""Slack (dimensionless) on the cosine of the forearm-hand direction angle: the cosine may fall
this far below ``-cos(min_hand_forearm_angle)`` (rounding only)."""


@dataclass(frozen=True)
class ClosestApproach:
    """Least surface gap found of one kind of pair (or of all, with ``by_kind``).

    Attributes:
        gap: model units, negative when the bodies overlap.
        index: sample position (fractional index) where it occurs.
        bodies: the two bodies' ids (the arm body first, the first arm's first).
        points: the two closest points, world frame.
        kind: one of :data:`~._scene.KINDS`.
        by_kind: the least of each kind that has a checked pair, in :data:`~._scene.KINDS`
            order (empty on the per-kind entries themselves).
    """

    gap: float
    index: float
    bodies: tuple[str, str]
    points: tuple[np.ndarray, np.ndarray]
    kind: str
    by_kind: tuple[ClosestApproach, ...] = ()


def arm_points(model: RobotModel, q: np.ndarray) -> np.ndarray:
    """Characteristic points (N, 2, 5, 3) of configurations q (N, 14), both arms in one batch
    (:func:`~._kinematics.pair_points`)."""
    return pair_points(model, q)


LINK_COUNT = 4
"""Links per arm between the characteristic points (for the paper's axis distances)."""
PAIR_COUNT = LINK_COUNT * LINK_COUNT
"""Link pairs, one link of each arm: pair ``4 i + j`` is link i of arm 1 and link j of arm 2."""


def link_distances(p: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Axis distances (N, 4, 4) between the segment i of arm 1 and j of arm 2 between the
    characteristic points p (N, 2, 5, 3) (base-shoulder, shoulder-elbow, elbow-wrist,
    wrist-hand end), with the s, t params (N, 4, 4): the paper's distances between link axes,
    which its method (:mod:`._path`) steers by. Not the collision check
    (:class:`~._scene.Scene`)."""
    count = p.shape[0]
    return tuple(  # type: ignore[return-value]
        x.T.reshape(count, LINK_COUNT, LINK_COUNT) for x in pair_distances(p)
    )


def pair_distances(p: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The 16 axis pairs' distances of points p (N, 2, 5, 3), with the s, t params of the
    closest points: each shape (16, N), pair ``k = 4 i + j`` (segment i of arm 1, j of arm 2)
    (compiled: :func:`.kernels._pairs.axis_distances`)."""
    count = p.shape[0]
    out = tuple(np.empty((PAIR_COUNT, count)) for _ in range(3))
    compiled("pairs").axis_distances(writable(p), *out)
    return out  # type: ignore[return-value]


def joint_reach(model: RobotModel) -> np.ndarray:
    """Shape (14,): chain length (model units) beyond each joint's frame origin (read-only,
    computed once per model)."""
    return model.joint_reach


class _Check:
    """The arrays one motion's compiled check (:mod:`.kernels._approach`) fills: the least gap of
    each kind found so far (value, sample position, pair row, configuration, closest points),
    the pairs checked, and the rows of the level of subdivision checked last."""

    def __init__(self, scene: Scene, rows: int) -> None:
        kinds = len(KINDS)
        self.value = np.empty(kinds)
        self.where = np.empty(kinds)
        self.row = np.empty(kinds, dtype=np.int64)
        self.config = np.empty((kinds, JOINT_COUNT))
        self.witness = np.empty((kinds, 2, 3))
        self.active = np.empty(scene.pair_count, dtype=bool)
        self.counts = np.zeros(2, dtype=np.int64)  # the level's rows, its uncertain intervals
        self.worst = np.zeros(2)  # the first uncertain interval's bound and sample position
        self.level(rows)

    def level(self, rows: int) -> None:
        """Room for a level of ``rows`` rows (the previous level's are kept for :meth:`next`)."""
        self.q = np.empty((rows, JOINT_COUNT))
        self.index = np.empty(rows)
        self.uncertain = np.empty(rows, dtype=np.int64)

    def state(self) -> tuple[np.ndarray, ...]:
        """The arrays, in the kernels' order."""
        return (
            self.value,
            self.where,
            self.row,
            self.config,
            self.witness,
            self.active,
            self.q,
            self.index,
            self.uncertain,
            self.counts,
            self.worst,
        )

    def next(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The last level's rows, sample positions and uncertain intervals, and room for the
        next level's: each uncertain interval cut into :data:`SUBDIVISIONS` pieces."""
        rows, uncertain = (int(n) for n in self.counts)
        last = self.q[:rows], self.index[:rows], self.uncertain[:uncertain]
        self.level(uncertain * (SUBDIVISIONS + 1))
        return last

    def result(self, scene: Scene) -> ClosestApproach:
        """The least of every kind, with its closest points, and the least of all first."""
        each = []
        for kind in scene.kinds_present:
            row = int(self.row[kind])
            a, b = self.witness[kind]
            each.append(
                ClosestApproach(
                    gap=float(self.value[kind]),
                    index=float(self.where[kind]),
                    bodies=pair_ids(scene, row),
                    points=(b, a) if scene.pair_swapped[row] else (a, b),
                    kind=KINDS[kind],
                )
            )
        if not each:
            return _NO_APPROACH
        least = min(each, key=lambda c: c.gap)
        return ClosestApproach(
            gap=least.gap,
            index=least.index,
            bodies=least.bodies,
            points=least.points,
            kind=least.kind,
            by_kind=tuple(each),
        )


_NO_APPROACH = ClosestApproach(
    gap=np.inf, index=0.0, bodies=("", ""), points=(np.zeros(3), np.zeros(3)), kind=KINDS[0]
)
"""The closest approach of a scene without pairs."""


def closest_approach(
    scene: Scene,
    q: np.ndarray,
    safety: float,
    p: np.ndarray | None = None,
    checkpoint: Callable[[], None] | None = None,
) -> ClosestApproach:
    """Least surface gap of each kind over the samples q (N, 14) (least over the samples, or
    lower, at a point between samples), with the proof that the joint path through them keeps
    ``safety`` everywhere; ``p`` (N, 2, 5, 3), if given, are the samples' characteristic points
    (:func:`arm_points` of q): the caller has every sample's points already, and the motion is
    checked sample by sample at once (the gaps' geometry is computed from q by the kernels).

    A motion of :data:`COARSE_SAMPLES` or more whose points are not given is first checked at
    knots, every :data:`KNOT_SPACING`-th sample and the last: between two knots, each pair's gap
    changes by at most the sum of its bounds over the samples between, so a span whose knots'
    gaps keep every pair, under those sums, at least as far apart as the least gap of its kind
    found at the knots holds no sample closer than that and is safe. Only the other spans are
    then checked sample by sample, as a short motion is.

    The check is compiled (:func:`.kernels._approach.check`), one call for the samples and one
    per level of subdivision. ``checkpoint``, if given, is called before each level of
    subdivision; it stops the check by raising (e.g. when the request's deadline has passed).

    Raises:
        PlanningError: ``IN_COLLISION`` if the first or the last sample is closer than
            ``safety``; ``NO_COLLISION_FREE_PATH`` if a gap drops below ``safety`` at a sample,
            or between samples where the subdivision cannot certify it; ``WORK_LIMIT`` if the
            subdivision would add more than :data:`MAX_REFINED_ROWS` configurations.
    """
    count = q.shape[0]
    if scene.pair_count == 0:
        return _NO_APPROACH
    kernels = compiled("approach")
    arrays = scene.approach_arrays
    check = _Check(scene, count)
    q = np.ascontiguousarray(writable(q))  # the kernel takes C-ordered arrays
    long_motion = count >= COARSE_SAMPLES and p is None
    none = np.empty(0, dtype=np.int64)
    status = kernels.check(
        0,
        q,
        _PIECES,
        none,
        _PIECES,
        long_motion,
        KNOT_SPACING,
        SEED_PAIRS,
        safety,
        *arrays,
        *check.state(),
    )
    refined = 0  # configurations added by the subdivision so far
    for depth in range(MAX_SUBDIVISION_DEPTH + 1):
        if status != kernels.UNCERTAIN:
            break
        uncertain = int(check.counts[1])
        if depth == MAX_SUBDIVISION_DEPTH:
            found = check.result(scene)
            raise _collision(
                ClosestApproach(
                    gap=float(check.worst[0]),
                    index=float(check.worst[1]),
                    bodies=found.bodies,
                    points=found.points,
                    kind=found.kind,
                ),
                safety,
                certified=False,
            )
        refined += uncertain * (SUBDIVISIONS + 1)
        if refined > MAX_REFINED_ROWS:
            raise _work_limit(safety, uncertain, depth)
        if checkpoint is not None:
            checkpoint()
        last = check.next()  # the level checked; the next one's room
        status = kernels.check(
            depth + 1, *last, _PIECES, False, 0, 0, safety, *arrays, *check.state()
        )
    if status == kernels.END_COLLISION:
        ends = [0] if count == 1 else [0, count - 1]
        raise _end_collision(scene, scene.geometry(q[ends]), safety)
    found = check.result(scene)
    if status == kernels.COLLISION:
        raise _collision(found, safety)
    return found


SEED_PAIRS = 4
"""Pairs of each kind, those with the lowest bounds, whose gaps at the motion's ends give the
threshold above which the other pairs are set aside."""


def _end_collision(scene: Scene, g_ends: Geometry, safety: float) -> PlanningError:
    """The ``IN_COLLISION`` error of a motion whose first or last sample (the configurations of
    ``g_ends``, first and last) has a pair closer than ``safety``: the closest pair of every
    pair of the scene there, the start's first."""
    gaps = scene.gaps(g_ends)
    column = 0 if float(gaps[:, 0].min()) < safety else gaps.shape[1] - 1
    which = "start" if column == 0 else "goal"
    return in_collision(scene, which, gaps[:, column], g_ends, column, safety)


def in_collision(
    scene: Scene, which: str, gaps: np.ndarray, g: Geometry, sample: int, safety: float
) -> PlanningError:
    """The ``IN_COLLISION`` error of a start or goal (``which``) whose pairs' gaps (P,) at
    sample ``sample`` of g drop below ``safety``: the closest pair, named."""
    row = int(gaps.argmin())
    u, v = pair_ids(scene, row)
    gap = float(gaps[row])
    units = unit_suffix(scene)
    return PlanningError(
        IN_COLLISION,
        f"{which}: {body_label(u)} against {body_label(v)}: gap {gap:.3f}{units} "
        f"(least allowed {safety:.3f}{units})",
        {"which": which, "bodies": [u, v], "gap": gap, "safety_distance": safety},
    )


def pair_ids(scene: Scene, row: int) -> tuple[str, str]:
    """The body ids of pair ``row`` of ``scene``, as messages and details name them."""
    u, v = scene.pair_bodies[row]
    return scene.ids[u], scene.ids[v]


def unit_suffix(scene: Scene) -> str:
    """The model's length unit as a message appends it to a number (`` m``), or nothing."""
    units = scene.model.units
    return f" {units}" if units else ""


def body_label(body: str) -> str:
    """A body id as a message prints it: ``obstacle 'box'`` for ``obstacle.box``, else the id."""
    if body.startswith("obstacle."):
        return f"obstacle {body[len('obstacle.') :]!r}"
    return body


def _work_limit(safety: float, intervals: int, depth: int) -> PlanningError:
    """The ``WORK_LIMIT`` refusal of a subdivision that would pass :data:`MAX_REFINED_ROWS`:
    ``intervals`` still uncertain after ``depth`` levels."""
    return PlanningError(
        WORK_LIMIT,
        f"the check between samples would need more than {MAX_REFINED_ROWS} configurations "
        f"({intervals} sample intervals still uncertain after {depth} subdivisions): the bodies "
        f"stay only just at options.safety_distance = {safety:.9g} over much of the motion; "
        f"choose a safety distance farther from it",
        {
            "field": "options.safety_distance",
            "safety_distance": safety,
            "intervals": intervals,
            "max_refined_rows": MAX_REFINED_ROWS,
        },
    )


def _collision(approach: ClosestApproach, safety: float, certified: bool = True) -> PlanningError:
    first, second = approach.bodies
    what = "are" if certified else "cannot be shown to stay"
    return PlanningError(
        NO_COLLISION_FREE_PATH,
        f"{body_label(first)} and {body_label(second)} {what} {approach.gap:.6g} apart "
        f"(surface gap) near sample {approach.index:.3f}, below the safety distance {safety:.6g}",
        {
            "bodies": [first, second],
            "kind": approach.kind,
            "gap": approach.gap,
            "sample": approach.index,
            "safety_distance": safety,
        },
    )


def check_limits(
    model: RobotModel,
    time: np.ndarray,
    q: np.ndarray,
    v: np.ndarray,
    a: np.ndarray,
    velocity_limits: np.ndarray,
    acceleration_limits: np.ndarray,
) -> None:
    """Raise ``OUT_OF_LIMITS`` naming the joint and time of the first limit violation.

    The position check compares with the limits widened by :data:`POSITION_TOLERANCE`, the
    velocity and acceleration checks ``|value|`` with the limits times
    ``1 +`` :data:`LIMIT_TOLERANCE` (the same as comparing with both signed bounds), all in
    one compiled pass (:func:`.kernels._limits.within_limits`)."""
    within = compiled("limits").within_limits
    slack = 1 + LIMIT_TOLERANCE
    if within(
        q,
        v,
        a,
        model.position_limits,
        POSITION_TOLERANCE,
        velocity_limits,
        acceleration_limits,
        slack,
    ):
        return
    _raise_limit(model, time, q, v, a, velocity_limits, acceleration_limits)


def _raise_limit(
    model: RobotModel,
    time: np.ndarray,
    q: np.ndarray,
    v: np.ndarray,
    a: np.ndarray,
    velocity_limits: np.ndarray,
    acceleration_limits: np.ndarray,
) -> None:
    """Raise the ``OUT_OF_LIMITS`` error of :func:`check_limits`' first violation."""
    limits = model.position_limits
    checks = (
        (
            "position",
            q,
            limits[:, 0] - POSITION_TOLERANCE,
            limits[:, 1] + POSITION_TOLERANCE,
            "rad",
        ),
        (
            "velocity",
            v,
            -velocity_limits * (1 + LIMIT_TOLERANCE),
            velocity_limits * (1 + LIMIT_TOLERANCE),
            "rad/s",
        ),
        (
            "acceleration",
            a,
            -acceleration_limits * (1 + LIMIT_TOLERANCE),
            acceleration_limits * (1 + LIMIT_TOLERANCE),
            "rad/s^2",
        ),
    )
    for quantity, values, lo, hi, unit in checks:
        bad = np.argwhere((values < lo) | (values > hi))
        if bad.size:
            k, j = (int(x) for x in bad[0])
            name = model.joint_names[j]
            raise PlanningError(
                OUT_OF_LIMITS,
                f"joint {name}: {quantity} {values[k, j]:.6g} {unit} at t = {time[k]:.3f} s is "
                f"outside [{lo[j]:.6g}, {hi[j]:.6g}]",
                {
                    "joint": name,
                    "quantity": quantity,
                    "time": float(time[k]),
                    "value": float(values[k, j]),
                },
            )


def hand_direction_cosines(p: np.ndarray) -> np.ndarray:
    """Shape (N, 2): cosine of the angle between each arm's forearm direction (elbow -> wrist)
    and hand direction (wrist -> hand end), from points p (N, 2, 5, 3). The hand-forearm angle
    is pi minus that angle."""
    forearm = p[:, :, WRIST] - p[:, :, ELBOW]
    hand = p[:, :, HAND] - p[:, :, WRIST]
    return dot(forearm, hand) / (norm(forearm) * norm(hand))


def least_hand_cosines(model: RobotModel) -> np.ndarray:
    """Shape (2,): least allowed :func:`hand_direction_cosines` of each arm,
    ``-cos(min_hand_forearm_angle) - HAND_ANGLE_TOLERANCE``; -inf where the arm sets no limit."""
    return np.array(
        [
            -np.inf
            if arm.min_hand_forearm_angle is None
            else -np.cos(arm.min_hand_forearm_angle) - HAND_ANGLE_TOLERANCE
            for arm in model.arms
        ]
    )


def hand_violation(model: RobotModel, p: np.ndarray) -> dict[str, Any] | None:
    """The first sample where a hand-forearm angle drops below its arm's
    ``min_hand_forearm_angle`` (arms without one are not checked), or ``None``; p (N, 2, 5, 3).

    Returned as an error detail: ``arm`` (name), ``sample`` (index), ``angle`` and ``limit`` (deg).
    """
    if all(arm.min_hand_forearm_angle is None for arm in model.arms):
        return None
    cosines = hand_direction_cosines(p)
    least = least_hand_cosines(model)
    if bool((cosines >= least).all()):
        return None
    for i, arm in enumerate(model.arms):
        if arm.min_hand_forearm_angle is None:
            continue
        bad = np.flatnonzero(cosines[:, i] < least[i])
        if bad.size:
            k = int(bad[0])
            angle = float(np.degrees(np.pi - np.arccos(np.clip(cosines[k, i], -1, 1))))
            limit = float(np.degrees(arm.min_hand_forearm_angle))
            return {"arm": arm.name, "sample": k, "angle": angle, "limit": limit}
    return None


def hand_message(violation: dict[str, Any], where: str = "") -> str:
    """The words of a :func:`hand_violation`; ``where`` (e.g. ``" at t = 1.000 s"``) follows
    the angle."""
    return (
        f"arm {violation['arm']!r}: hand-forearm angle {violation['angle']:.3f} deg{where} "
        f"is below {violation['limit']:.6g} deg"
    )


def check_hands(model: RobotModel, time: np.ndarray, p: np.ndarray) -> None:
    """Raise ``OUT_OF_LIMITS`` at the first :func:`hand_violation` of samples at ``time`` (N,) s;
    p (N, 2, 5, 3)."""
    violation = hand_violation(model, p)
    if violation is not None:
        at = float(time[violation.pop("sample")])
        raise PlanningError(
            OUT_OF_LIMITS,
            hand_message(violation, f" at t = {at:.3f} s"),
            {
                "arm": violation["arm"],
                "time": at,
                "angle": violation["angle"],
                "limit": violation["limit"],
            },
        )


__all__ = [
    "COARSE_SAMPLES",
    "HAND_ANGLE_TOLERANCE",
    "KNOT_SPACING",
    "LIMIT_TOLERANCE",
    "LINK_COUNT",
    "MAX_REFINED_ROWS",
    "MAX_SUBDIVISION_DEPTH",
    "PAIR_COUNT",
    "POSITION_TOLERANCE",
    "SEED_PAIRS",
    "SUBDIVISIONS",
    "ClosestApproach",
    "arm_points",
    "body_label",
    "check_hands",
    "check_limits",
    "closest_approach",
    "hand_direction_cosines",
    "hand_message",
    "hand_violation",
    "in_collision",
    "joint_reach",
    "least_hand_cosines",
    "link_distances",
    "pair_distances",
    "pair_ids",
    "unit_suffix",
]
