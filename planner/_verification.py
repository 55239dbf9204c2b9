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
_PIECES.setflags(write=False)
"""Shape (SUBDIVISIONS + 1,): where an interval is cut, as fractions of it (ends included)."""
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


class _Least:
    """The least gap of each kind found so far: per kind the gap, the sample position, and
    where to find the closest points again (the scene, the pair's row, the configuration)."""

    def __init__(self, scene: Scene) -> None:
        self.found: dict[int, tuple[float, float, Scene, int, Geometry, int]] = {}
        self.kinds = scene.kinds_present

    def update(self, scene: Scene, gaps: np.ndarray, index: np.ndarray, g: Geometry) -> None:
        """Take in the gaps (P, N) of ``scene``'s pairs at the configurations of g at sample
        positions ``index`` (N,). Equal gaps go to the earliest sample, then to the pair whose
        body ids come first (so the answer does not depend on the order of the checks)."""
        kinds = len(KINDS)
        values = np.empty(kinds)
        firsts, samples = np.empty(kinds, dtype=np.int64), np.empty(kinds, dtype=np.int64)
        least = compiled("pairs").kind_least
        least(gaps, scene.pair_kinds, scene.pair_rank, writable(index), values, firsts, samples)
        for kind in self.kinds:
            if scene.kind_rows[kind].size == 0:
                continue
            value = float(values[kind])
            known = self.found.get(kind)
            if known is not None and value > known[0]:
                continue
            row, sample = int(firsts[kind]), int(samples[kind])
            candidate = (value, float(index[sample]), _pair_ids(scene, row))
            if known is None or candidate < (known[0], known[1], _pair_ids(known[2], known[3])):
                self.found[kind] = (value, candidate[1], scene, row, g, sample)

    @property
    def least(self) -> float:
        return min((v[0] for v in self.found.values()), default=np.inf)

    def of(self, kind: int) -> float:
        known = self.found.get(kind)
        return np.inf if known is None else known[0]

    def result(self) -> ClosestApproach:
        """The least of every kind, with its closest points, and the least of all first."""
        each = []
        for kind in self.kinds:
            value, index, scene, row, g, sample = self.found[kind]
            a, b = scene.witness(g, row, sample)
            u, v = scene.pair_bodies[row]
            each.append(
                ClosestApproach(
                    gap=value,
                    index=index,
                    bodies=(scene.ids[u], scene.ids[v]),
                    points=(a, b),
                    kind=KINDS[kind],
                )
            )
        if not each:
            return ClosestApproach(
                gap=np.inf,
                index=0.0,
                bodies=("", ""),
                points=(np.zeros(3), np.zeros(3)),
                kind=KINDS[0],
            )
        least = min(each, key=lambda c: c.gap)
        return ClosestApproach(
            gap=least.gap,
            index=least.index,
            bodies=least.bodies,
            points=least.points,
            kind=least.kind,
            by_kind=tuple(each),
        )


def _pair_ids(scene: Scene, row: int) -> tuple[str, str]:
    """The body ids of pair ``row`` of ``scene``."""
    u, v = scene.pair_bodies[row]
    return scene.ids[u], scene.ids[v]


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

    ``checkpoint``, if given, is called before each level of subdivision; it stops the check by
    raising (e.g. when the request's deadline has passed).

    Raises:
        PlanningError: ``IN_COLLISION`` if the first or the last sample is closer than
            ``safety``; ``NO_COLLISION_FREE_PATH`` if a gap drops below ``safety`` at a sample,
            or between samples where the subdivision cannot certify it; ``WORK_LIMIT`` if the
            subdivision would add more than :data:`MAX_REFINED_ROWS` configurations.
    """
    least = _Least(scene)
    count = q.shape[0]
    if scene.pair_count == 0:
        return least.result()
    long_motion = count >= COARSE_SAMPLES and p is None
    knots = _knots(count) if long_motion else np.arange(count)
    g = scene.geometry(q[knots])
    ends = np.array([0] if count == 1 else [0, len(knots) - 1])  # columns of g
    if count > 1:
        steps = np.abs(q[1:] - q[:-1])  # (N - 1, 14)
        body_steps = steps @ scene.body_reach  # (N - 1, B)
        spans = np.add.reduceat(body_steps, knots[:-1], axis=0) if long_motion else body_steps
        spread = spans.max(axis=0) / 2.0
    else:
        spread = np.zeros(len(scene.ids))
    lower = scene.lower_bounds(g, spread)
    # The least gap of each kind at the ends, over the pairs of each kind with the lowest
    # bounds: pairs that cannot come that close anywhere are set aside (they keep more than
    # the safety distance, and no least gap of their kind is theirs).
    seeds = scene.subset(_lowest_of_each_kind(scene, lower))
    g_ends = g.columns(ends)
    at_ends = seeds.gaps(g_ends)
    least.update(seeds, at_ends, knots[ends].astype(float), g_ends)
    if float(at_ends.min()) < safety:
        raise _end_collision(scene, g_ends, safety)
    threshold = np.array([least.of(kind) for kind in range(len(KINDS))])
    active = scene.subset(lower <= threshold[scene.pair_kind])
    if active.pair_count == 0:
        return least.result()
    gaps = active.gaps(g)
    if float(gaps[:, ends].min()) < safety:
        raise _end_collision(scene, g_ends, safety)
    if count == 1:
        least.update(active, gaps, knots.astype(float), g)
        return least.result()
    index: np.ndarray | None = None  # fractional sample index of each row (None: row k is k)
    # Whether each pair of consecutive rows of q is an interval of the path: after a
    # subdivision q holds the pieces of several intervals one after another, and the step from
    # the last point of one to the first of the next is no motion of the path (None: every
    # pair is, before any subdivision).
    interval: np.ndarray | None = None
    if long_motion:
        least.update(active, gaps, knots.astype(float), g)
        if least.least >= safety:
            pair_steps = active.bounds(np.add.reduceat(steps, knots[:-1], axis=0))  # (P, S)
            kept = np.array([least.of(kind) for kind in range(len(KINDS))])[active.pair_kind]
            lower = gaps[:, :-1] + gaps[:, 1:] - pair_steps
            open_spans = np.flatnonzero((lower < 2.0 * kept[:, None]).any(axis=0))
            if open_spans.size == 0:
                return least.result()
            marks = np.zeros(count + 1, dtype=int)  # +1 where an open span starts, -1 after
            marks[knots[open_spans]] += 1
            marks[knots[open_spans + 1] + 1] -= 1
            rows = np.flatnonzero(np.cumsum(marks[:-1]))  # the open spans' samples, knots too
            interval = np.diff(rows) == 1  # not from one open span's last knot to the next's
            q, index = q[rows], rows.astype(float)
        else:  # a knot is too close: every sample is checked, and names the closest
            index = None
        g = active.geometry(q)
        gaps = active.gaps(g)
    refined = 0  # configurations added by the subdivision so far
    for depth in range(MAX_SUBDIVISION_DEPTH + 1):
        if depth > 0:
            g = active.geometry(q)
            gaps = active.gaps(g)
        rows_index = np.arange(q.shape[0], dtype=float) if index is None else index
        least.update(active, gaps, rows_index, g)
        if least.least < safety:
            raise _collision(least.result(), safety)
        if q.shape[0] < 2:
            return least.result()
        bounds = active.bounds(np.abs(q[1:] - q[:-1]))  # (P, M - 1)
        lower = (gaps[:, :-1] + gaps[:, 1:] - bounds).min(axis=0)
        unsafe = lower < 2.0 * safety
        uncertain = np.flatnonzero(unsafe if interval is None else unsafe & interval)
        if uncertain.size == 0:
            return least.result()
        if depth == MAX_SUBDIVISION_DEPTH:
            worst = int(uncertain[0])
            found = least.result()
            raise _collision(
                ClosestApproach(
                    gap=float(lower[worst] / 2),
                    index=float(rows_index[worst]),
                    bodies=found.bodies,
                    points=found.points,
                    kind=found.kind,
                ),
                safety,
                certified=False,
            )
        refined += uncertain.size * (SUBDIVISIONS + 1)
        if refined > MAX_REFINED_ROWS:
            raise _work_limit(safety, uncertain.size, depth)
        if checkpoint is not None:
            checkpoint()
        q0, q1 = q[uncertain], q[uncertain + 1]
        q = (q0[:, None] + _PIECES[None, :, None] * (q1 - q0)[:, None]).reshape(-1, JOINT_COUNT)
        i0 = rows_index[uncertain]
        i1 = rows_index[uncertain + 1]
        index = (i0[:, None] + _PIECES[None, :] * (i1 - i0)[:, None]).reshape(-1)
        interval = np.arange(len(index) - 1) % (SUBDIVISIONS + 1) != SUBDIVISIONS
    raise AssertionError("unreachable")  # pragma: no cover


SEED_PAIRS = 4
"""Pairs of each kind, those with the lowest bounds, whose gaps at the motion's ends give the
threshold above which the other pairs are set aside."""


def _lowest_of_each_kind(scene: Scene, lower: np.ndarray) -> np.ndarray:
    """Shape (P,) bool: the :data:`SEED_PAIRS` pairs of each kind with the lowest ``lower``,
    among its capsule-capsule and capsule-plane pairs where it has any (the cheapest to
    compute; any pairs give a threshold that is safe to use)."""
    keep = np.zeros(scene.pair_count, dtype=bool)
    cheap = scene.cheap_pairs
    for rows in scene.kind_rows.values():
        if rows.size:
            some = rows[cheap[rows]] if cheap[rows].any() else rows
            keep[some[np.argsort(lower[some], kind="stable")[:SEED_PAIRS]]] = True
    return keep


def _end_collision(scene: Scene, g_ends: Geometry, safety: float) -> PlanningError:
    """The ``IN_COLLISION`` error of a motion whose first or last sample (the configurations of
    ``g_ends``, first and last) has a pair closer than ``safety``: the closest pair of every
    pair of the scene there, the start's first."""
    gaps = scene.gaps(g_ends)
    column = 0 if float(gaps[:, 0].min()) < safety else gaps.shape[1] - 1
    which = "start" if column == 0 else "goal"
    return in_collision(scene, which, gaps[:, column], g_ends, column, safety)


def _knots(count: int) -> np.ndarray:
    """Every :data:`KNOT_SPACING`-th sample of ``count``, and the last."""
    knots = np.arange(0, count, KNOT_SPACING)
    if knots[-1] != count - 1:
        knots = np.concatenate((knots, (count - 1,)))
    return knots


def in_collision(
    scene: Scene, which: str, gaps: np.ndarray, g: Geometry, sample: int, safety: float
) -> PlanningError:
    """The ``IN_COLLISION`` error of a start or goal (``which``) whose pairs' gaps (P,) at
    sample ``sample`` of g drop below ``safety``: the closest pair, named."""
    row = int(gaps.argmin())
    u, v = (scene.ids[i] for i in scene.pair_bodies[row])
    gap = float(gaps[row])
    return PlanningError(
        IN_COLLISION,
        f"{which}: {body_label(u)} against {body_label(v)}: gap {gap:.3f}{_units(scene)} "
        f"(least allowed {safety:.3f}{_units(scene)})",
        {"which": which, "bodies": [u, v], "gap": gap, "safety_distance": safety},
    )


def _units(scene: Scene) -> str:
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
    ``1 +`` :data:`LIMIT_TOLERANCE` (the same as comparing with both signed bounds)."""
    if (
        _within(q, *_position_bounds(model))
        and bool((np.abs(v) <= velocity_limits * (1 + LIMIT_TOLERANCE)).all())
        and bool((np.abs(a) <= acceleration_limits * (1 + LIMIT_TOLERANCE)).all())
    ):
        return
    _raise_limit(model, time, q, v, a, velocity_limits, acceleration_limits)


def _position_bounds(model: RobotModel) -> tuple[np.ndarray, np.ndarray]:
    """Shapes (14,), (14,), rad: the position limits widened by :data:`POSITION_TOLERANCE`."""
    limits = model.position_limits
    return limits[:, 0] - POSITION_TOLERANCE, limits[:, 1] + POSITION_TOLERANCE


def _within(values: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> bool:
    """Whether every row of values (N, 14) lies within [lo, hi] (each (14,))."""
    return bool(((values >= lo) & (values <= hi)).all())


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
]
