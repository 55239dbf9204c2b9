"""The independent checker of twinarm trajectories (the tests' judge, usable outside them).

Everything here is written from first principles and works from the plain model *document*
(design section 3, ``RobotModel.to_document()``); it imports nothing from ``twinarm.planner``
(only numpy), so a bug in the planner's kinematics or verification cannot hide a bad plan.
The test suite checks the planner with it (``from twinarm.evaluation import checker``);
``twinarm evaluate`` checks every plan with :func:`check_trajectory`.

Conventions (design section 3): the kinematics of :mod:`._forward_kinematics`; the collision
world of :mod:`._world_model` (link capsules, tool, held objects, surroundings, request obstacles;
the pairs arm_arm, world and self); the distances of :mod:`._world_geometry` (golden-section
search with a certified bound, not the planner's closed forms). The legacy axis functions
(:func:`arm_points`, :func:`segment_distance`, :func:`link_distance`) measure between the arm's
kinematic points base, shoulder (frame-2 origin), elbow (frame 4), wrist (frame 6) and hand end
(frame 7), without radii.

Lengths are in the model's units, angles in rad, times in s.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import _world_geometry as world_geometry
from ._forward_kinematics import (  # noqa: F401 (the checker's public kinematics)
    JOINTS_PER_ARM,
    base_transform,
    dh_transform,
    frames,
    rpy_matrix,
)
from ._world_model import KINDS, Placed, World, WorldError, surface_gap  # noqa: F401

ARM_COUNT = 2
JOINT_COUNT = ARM_COUNT * JOINTS_PER_ARM
POINT_FRAMES = (0, 2, 4, 6, 7)
"""Frame indices whose origins are the arm's points: base, shoulder, elbow, wrist, hand end."""
POINT_NAMES = ("base", "shoulder", "elbow", "wrist", "hand end")
LINK_NAMES = ("column", "upper_arm", "forearm", "hand")
"""Links in order: base-shoulder, shoulder-elbow, elbow-wrist, wrist-hand end."""

# --- tolerances (each named once) ---------------------------------------------------------------

TIME_TOLERANCE = 1e-9
"""s: allowed deviation of time_from_start[0] from 0 and of each interval from the period."""
ENDPOINT_TOLERANCE = 1e-9
"""rad: allowed |positions[0] - start| and |positions[-1] - goal| per joint."""
POSITION_LIMIT_TOLERANCE = 1e-9
"""rad: allowed excursion of a joint beyond its position limits."""
LIMIT_RELATIVE_TOLERANCE = 1e-6
"""Dimensionless: |v| and |a| may exceed limit * scale by this fraction of it (rounding only)."""
REST_TOLERANCE = 1e-9
"""rad/s and rad/s^2: allowed |v| and |a| at the first and last sample (rest to rest)."""
CONSISTENCY_ABSOLUTE_TOLERANCE = 1e-9
"""rad (positions) and rad/s (velocities): slack for floating-point rounding of the integrations."""
ACCELERATION_CONSISTENCY_FRACTION = 0.02
"""Dimensionless: the mean acceleration over an interval may leave the range spanned by the sampled
accelerations at its ends by this fraction of the joint's (scaled) acceleration limit."""
CLEARANCE_SAMPLE_TOLERANCE = 1e-9
"""Dimensionless: a sampled gap may fall short of the least allowed gap by this fraction of the
longest arm's chain length (:func:`length_scale`; rounding only, and far above the
golden-section bound of :mod:`._world_geometry`, 4e-14 of a segment's length)."""
CLEARANCE_BETWEEN_SAMPLES_FRACTION = 1e-3
"""Dimensionless: between samples the gap is certified to be at least gap * (1 - this fraction)
(or gap - the length share below, whichever is lower); the subdivision stops once proved."""
CLEARANCE_BETWEEN_SAMPLES_LENGTH_SHARE = 1e-5
"""Dimensionless: the least shortfall allowed between samples, as a share of the longest arm's
chain length (for a gap of 0: 13 um on the dual-iiwa14)."""
CLEARANCE_MAX_BISECTIONS = 40
"""Safety stop of the between-samples subdivision (never reached for finite inputs)."""
HAND_ANGLE_TOLERANCE = 1e-9
"""Dimensionless: dot(forearm, hand) may be as low as -(cos(limit) + this) * |forearm| * |hand|,
where limit is the arm's ``min_hand_forearm_angle``."""
MAX_REPORTED = 3
"""How many occurrences of one kind of violation are spelled out (the count is always given)."""


# --- kinematics ---------------------------------------------------------------------------------


def arm_points(arm_doc: Mapping[str, Any], q: np.ndarray) -> np.ndarray:
    """World points of one arm.

    Args:
        arm_doc: one entry of the model document's ``arms``.
        q: shape (N, 7) or (7,), joint positions, rad.

    Returns:
        Shape (N, 5, 3), model units: base origin, shoulder (frame-2 origin), elbow (frame-4
        origin), wrist (frame-6 origin), hand end (frame-7 origin).
    """
    return frames(arm_doc, q)[:, list(POINT_FRAMES)][..., :3, 3]


def joint_reach(arm_doc: Mapping[str, Any]) -> np.ndarray:
    """Shape (7,), model units: for each joint j, a bound on the distance from joint j's axis of
    any point of the arm that joint j moves.

    Joint j's axis is the z axis of frame j-1 and passes through that frame's origin o_{j-1}.
    Every point moved by joint j lies on a link downstream of o_{j-1}, i.e. on a segment between
    consecutive frame origins o_{i-1}, o_i with i >= j, and o_i - o_{i-1} = d_i z_{i-1} + a_i x_i.
    By the triangle inequality (and convexity of the distance along a segment) such a point is
    within sum_{i >= j} (|a_i| + |d_i|) of o_{j-1}, hence at most that far from the axis. The
    bound never exceeds the arm's total length sum_i (|a_i| + |d_i|).
    """
    dh = np.asarray(arm_doc["dh"], dtype=float)
    lengths = np.abs(dh[:, 0]) + np.abs(dh[:, 2])
    return np.cumsum(lengths[::-1])[::-1]


def hand_forearm_limit(arm_doc: Mapping[str, Any]) -> float | None:
    """The arm's least allowed hand-forearm angle (rad), its document's optional
    ``min_hand_forearm_angle``; ``None`` when absent (no limit beyond the joint limits)."""
    limit = arm_doc.get("min_hand_forearm_angle")
    return None if limit is None else float(limit)


def hand_forearm_angle(arm_doc: Mapping[str, Any], q: np.ndarray) -> np.ndarray:
    """Hand-forearm angle of one arm: pi minus the angle between the forearm direction (elbow to
    wrist) and the hand direction (wrist to hand end), so pi is a straight wrist.

    Args:
        arm_doc: one entry of the model document's ``arms``.
        q: shape (N, 7) or (7,), joint positions, rad.

    Returns:
        Shape (N,), rad, in [0, pi].
    """
    pts = arm_points(arm_doc, q)
    forearm = pts[:, 3] - pts[:, 2]
    hand = pts[:, 4] - pts[:, 3]
    lengths = np.linalg.norm(forearm, axis=1) * np.linalg.norm(hand, axis=1)
    cosine = np.einsum("nk,nk->n", forearm, hand) / np.maximum(lengths, np.finfo(float).tiny)
    return np.pi - np.arccos(np.clip(cosine, -1.0, 1.0))


# --- segment distance ---------------------------------------------------------------------------


segment_distance = world_geometry.segment_segment_distance_closed_form
"""The exact closed-form segment distance (:mod:`._world_geometry`), kept under its old name."""


# --- link distance ------------------------------------------------------------------------------


def link_distance(model_doc: Mapping[str, Any], q14: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Least distance between a link of the first arm and a link of the second.

    Args:
        model_doc: the model document.
        q14: shape (N, 14) or (14,), joint positions of both arms, rad.

    Returns:
        ``(distance, pair)``: shape (N,) least distance over the 4 x 4 link pairs (model units),
        and shape (N, 2) int, the indices into :data:`LINK_NAMES` of the first and second arm's
        link of the closest pair.
    """
    q14 = np.atleast_2d(np.asarray(q14, dtype=float))
    if q14.shape[1:] != (JOINT_COUNT,):
        raise ValueError(f"q14 must have shape (N, {JOINT_COUNT}), got {q14.shape}")
    arm1, arm2 = model_doc["arms"]
    pts1 = arm_points(arm1, q14[:, :JOINTS_PER_ARM])
    pts2 = arm_points(arm2, q14[:, JOINTS_PER_ARM:])
    # Links as (N, 4, 1, 3) against (N, 1, 4, 3): all 16 pairs at once.
    dist, _, _ = segment_distance(
        pts1[:, :-1, None], pts1[:, 1:, None], pts2[:, None, :-1], pts2[:, None, 1:]
    )
    flat = dist.reshape(len(q14), -1)
    index = np.argmin(flat, axis=1)
    links = len(LINK_NAMES)
    return flat[np.arange(len(q14)), index], np.stack([index // links, index % links], axis=1)


# --- collision world ----------------------------------------------------------------------------


@dataclass(frozen=True)
class Clearance:
    """The least surface gap of one kind of pair over a trajectory.

    Attributes:
        kind: ``"arm_arm"``, ``"world"`` or ``"self"``.
        gap: the least gap found, model units (negative: the bodies overlap by that much).
        time: s, when (at a sample or at a point evaluated between samples).
        bodies: the ids of the two bodies.
    """

    kind: str
    gap: float
    time: float
    bodies: tuple[str, str]


def length_scale(model_doc: Mapping[str, Any]) -> float:
    """Model units: the longest arm's chain length (sum of |a| + |d|), the scale of the
    checker's absolute length tolerances."""
    return max(float(joint_reach(arm)[0]) for arm in model_doc["arms"])


def least_gaps(
    world: World,
    q: np.ndarray,
    kind: str,
    placed: Placed | None = None,
    closed_form: bool = False,
) -> tuple[np.ndarray, np.ndarray]:
    """Shape (N,) least gap of ``kind`` at configurations q (N, 14) and (N,) the index of the
    closest pair in ``world.pairs[kind]``; ``placed``: the bodies already placed at q;
    ``closed_form``: as for :meth:`._world_model.World.gaps`."""
    gaps = world.gaps(world.place(q) if placed is None else placed, kind, closed_form)
    pair = np.argmin(gaps, axis=1)
    return gaps[np.arange(len(gaps)), pair], pair


def first_collisions(
    world: World, q: np.ndarray, gap: float, closed_form: bool = True
) -> list[tuple[str, str, str, float] | None]:
    """For each configuration of q (N, 14): ``None`` if every pair keeps ``gap`` (less the
    rounding slack), else ``(kind, body, body, gap)`` of the first kind (:data:`KINDS` order)
    that does not, with its closest pair. Capsule pairs by the closed form by default (this
    decides configurations, fast; trajectories are judged by the search)."""
    q = np.atleast_2d(np.asarray(q, dtype=float))
    slack = CLEARANCE_SAMPLE_TOLERANCE * length_scale(world.model_doc)
    world.decision_gap = gap
    placed = world.place(q)
    found: list[tuple[str, str, str, float] | None] = [None] * len(q)
    for kind in world.kinds():
        least, pair = least_gaps(world, q, kind, placed, closed_form)
        for n in np.flatnonzero(least < gap - slack):
            if found[n] is None:
                found[n] = (kind, *_pair_name(world, kind, int(pair[n])), float(least[n]))
    return found


def configuration_collisions(
    world: World, q: np.ndarray, gap: float
) -> list[tuple[str, str, str, float]]:
    """The kinds whose least gap at one configuration q (14,) is below ``gap`` (less the
    rounding slack): ``(kind, body, body, gap)`` per offending kind, :data:`KINDS` order."""
    q = np.asarray(q, dtype=float)[None]
    slack = CLEARANCE_SAMPLE_TOLERANCE * length_scale(world.model_doc)
    placed = world.place(q)
    found = []
    for kind in world.kinds():
        least, pair = least_gaps(world, q, kind, placed)
        if least[0] < gap - slack:
            found.append((kind, *_pair_name(world, kind, int(pair[0])), float(least[0])))
    return found


def _pair_name(world: World, kind: str, pair: int) -> tuple[str, str]:
    i, j = world.pairs[kind][pair]
    return world.bodies[i].id, world.bodies[j].id


def _sampled_clearance(
    world: World, kind: str, times: np.ndarray, positions: np.ndarray, gap: float
) -> tuple[Clearance, np.ndarray, list[str]]:
    """Least gap of ``kind`` at the samples: the clearance, the (N,) gaps and the violations."""
    least, pair = least_gaps(world, positions, kind)
    k = int(np.argmin(least))
    clearance = Clearance(kind, float(least[k]), float(times[k]), _pair_name(world, kind, pair[k]))
    floor = gap - CLEARANCE_SAMPLE_TOLERANCE * length_scale(world.model_doc)
    violations: list[str] = []
    _report(
        violations,
        "clearance",
        (least < floor)[:, None],
        lambda k, _: (
            f"{kind}: sample {k} (t = {_fmt(times[k])} s): "
            f"{' against '.join(_pair_name(world, kind, pair[k]))}, gap {_fmt(least[k])}, "
            f"less than the least allowed {_fmt(gap)}"
        ),
    )
    return clearance, least, violations


def _clearance_between_samples(
    world: World,
    kind: str,
    times: np.ndarray,
    positions: np.ndarray,
    sampled: np.ndarray,
    gap: float,
) -> tuple[tuple[float, float, tuple[str, str]] | None, list[str]]:
    """Check the gaps of ``kind`` between samples, on the joint-space linear interpolant.

    Argument. Along q(lam) = q_k + lam (q_{k+1} - q_k), lam in [0, 1], the velocity of any point
    p of a body is sum_j (z_j x (p - o_j)) dq_j with |z_j x (p - o_j)| at most the body's reach
    for joint j (:attr:`._world_model.Body.reach`). So over a sub-interval of width w each body
    of a pair stays within Hausdorff distance w B of where it was, and the least gap D(lam) of the
    kind is Lipschitz with constant K, the largest sum of both bodies' bounds over the pairs
    (:meth:`._world_model.World.pair_rates`). On a sub-interval [lam_a, lam_b] with end values
    D_a, D_b, D >= (D_a + D_b - K w) / 2. A sub-interval is certified when that bound is at least
    gap - shortfall, shortfall = max(CLEARANCE_BETWEEN_SAMPLES_FRACTION * gap,
    CLEARANCE_BETWEEN_SAMPLES_LENGTH_SHARE * length scale); otherwise it is bisected and the
    midpoint evaluated (a midpoint below the gap is a violation). Once K w / 2 <= the shortfall,
    ends at the gap certify, so the subdivision is finite (about log2(K / shortfall) levels).

    The interpolant is what the samples define; a smooth motion through the same samples
    deviates from it by at most a_max h^2 / 8 per joint within an interval of length h.

    Returns the least gap found at an evaluated midpoint (gap, time, bodies) or ``None``, and
    the violations.
    """
    scale = length_scale(world.model_doc)
    floor = gap - max(
        CLEARANCE_BETWEEN_SAMPLES_FRACTION * gap, CLEARANCE_BETWEEN_SAMPLES_LENGTH_SHARE * scale
    )
    sample_floor = gap - CLEARANCE_SAMPLE_TOLERANCE * scale
    rates = world.pair_rates(np.diff(positions, axis=0), kind)
    k = np.arange(len(positions) - 1)
    lam_a, lam_b = np.zeros(len(k)), np.ones(len(k))
    d_a, d_b = sampled[:-1], sampled[1:]
    failures: list[tuple[float, float, tuple[str, str]]] = []
    least: tuple[float, float, tuple[str, str]] | None = None
    for _ in range(CLEARANCE_MAX_BISECTIONS):
        bound = 0.5 * (d_a + d_b - rates[k] * (lam_b - lam_a))
        pending = (bound < floor) & (d_a >= sample_floor) & (d_b >= sample_floor)
        if not pending.any():
            break
        k, lam_a, lam_b, d_a, d_b = (x[pending] for x in (k, lam_a, lam_b, d_a, d_b))
        lam_m = 0.5 * (lam_a + lam_b)
        q_m = positions[k] + lam_m[:, None] * (positions[k + 1] - positions[k])
        d_m, pair = least_gaps(world, q_m, kind)
        t_m = times[k] + lam_m * (times[k + 1] - times[k])
        lowest = int(np.argmin(d_m))
        if least is None or d_m[lowest] < least[0]:
            least = (float(d_m[lowest]), float(t_m[lowest]), _pair_name(world, kind, pair[lowest]))
        failures.extend(
            (float(t_m[m]), float(d_m[m]), _pair_name(world, kind, pair[m]))
            for m in np.flatnonzero(d_m < sample_floor)
        )
        k, lam_a, lam_b, d_a, d_b = (
            np.concatenate(pair)
            for pair in ((k, k), (lam_a, lam_m), (lam_m, lam_b), (d_a, d_m), (d_m, d_b))
        )
    else:
        return least, [
            f"clearance between samples: {kind}: could not certify {len(k)} sub-interval(s) in "
            f"{CLEARANCE_MAX_BISECTIONS} bisections"
        ]
    if not failures:
        return least, []
    failures.sort()
    first, worst = failures[0], min(failures, key=lambda f: f[1])
    return least, [
        f"clearance between samples: {kind}: the interpolated motion comes closer than the least "
        f"allowed gap {_fmt(gap)} at {len(failures)} point(s), first at t = {first[0]:.6g} s "
        f"({' against '.join(first[2])}, gap {first[1]:.6g}), least {worst[1]:.6g} at "
        f"t = {worst[0]:.6g} s ({' against '.join(worst[2])})"
    ]


def collision_check(
    world: World, times: np.ndarray, positions: np.ndarray, gap: float
) -> tuple[list[Clearance], list[str]]:
    """Every kind of pair of ``world`` over a sampled motion (N, 14) at ``times`` (N,), at the
    samples and between them: one :class:`Clearance` per kind with pairs (:data:`KINDS` order)
    and the violations (kinds ``clearance`` and ``clearance between samples``, each message
    naming the kind and the two bodies)."""
    clearances: list[Clearance] = []
    violations: list[str] = []
    for kind in world.kinds():
        clearance, sampled, found = _sampled_clearance(world, kind, times, positions, gap)
        violations += found
        if len(positions) > 1:
            between, found = _clearance_between_samples(world, kind, times, positions, sampled, gap)
            violations += found
            if between is not None and between[0] < clearance.gap:
                clearance = Clearance(kind, *between)
        clearances.append(clearance)
    return clearances, violations


def trajectory_clearances(
    model_doc: Mapping[str, Any],
    time_from_start: Any,
    positions: Any,
    *,
    obstacles: Sequence[Mapping[str, Any]] = (),
    held: Sequence[Sequence[Mapping[str, Any]]] = ((), ()),
    safety_distance: float | None = None,
) -> list[Clearance]:
    """The least gap of each kind (arm_arm, world, self) over a sampled motion, with the bodies
    and the time (see :func:`collision_check`); ``safety_distance`` only steers where the check
    between samples looks (in the document's meaning, see :func:`._world_model.surface_gap`)."""
    world = World(model_doc, obstacles, held)
    gap = surface_gap(model_doc, safety_distance)
    times = np.asarray(time_from_start, dtype=float)
    return collision_check(world, times, np.asarray(positions, dtype=float), gap)[0]


# --- trajectory check ---------------------------------------------------------------------------


def _fmt(value: float) -> str:
    """A number as Python prints a float (no numpy scalar decoration)."""
    return repr(float(value))


def _joint_label(model_doc: Mapping[str, Any], joint: int) -> str:
    names = model_doc.get("joint_names") or []
    name = names[joint] if joint < len(names) else f"joint {joint}"
    arm = model_doc["arms"][joint // JOINTS_PER_ARM]["name"]
    return f"joint {joint} ({name!r}, joint {joint % JOINTS_PER_ARM + 1} of arm {arm!r})"


def _report(violations: list[str], kind: str, mask: np.ndarray, describe: Any) -> None:
    """Append one message for the occurrences in ``mask`` (shape (N, J)), naming the first few."""
    hits = np.argwhere(mask)
    if hits.size == 0:
        return
    shown = "; ".join(describe(*(int(i) for i in hit)) for hit in hits[:MAX_REPORTED])
    more = f" (and {len(hits) - MAX_REPORTED} more)" if len(hits) > MAX_REPORTED else ""
    violations.append(f"{kind}: {len(hits)} violation(s): {shown}{more}")


def _limits(model_doc: Mapping[str, Any], field: str) -> np.ndarray:
    return np.concatenate([np.asarray(arm[field], dtype=float) for arm in model_doc["arms"]])


@dataclass(frozen=True)
class _Motion:
    """A trajectory's arrays: times (N,) s; pos, vel, acc (N, 14) rad, rad/s, rad/s^2."""

    times: np.ndarray
    pos: np.ndarray
    vel: np.ndarray
    acc: np.ndarray


def _shape_violations(start: np.ndarray, goal: np.ndarray, motion: _Motion) -> list[str]:
    """Wrong shapes, then (if none) non-finite values."""
    times = motion.times
    n = times.shape[0] if times.ndim == 1 else -1
    arrays = (
        ("start", start, (JOINT_COUNT,)),
        ("goal", goal, (JOINT_COUNT,)),
        ("time_from_start", times, (max(n, 1),)),
        ("positions", motion.pos, (max(n, 1), JOINT_COUNT)),
        ("velocities", motion.vel, (max(n, 1), JOINT_COUNT)),
        ("accelerations", motion.acc, (max(n, 1), JOINT_COUNT)),
    )
    v = [
        f"shape: {name} has shape {list(array.shape)}, expected {list(shape)}"
        for name, array, shape in arrays
        if array.shape != shape
    ]
    if v:
        return v
    for name, array, _ in arrays:
        if not np.all(np.isfinite(array)):
            bad = tuple(int(i) for i in np.argwhere(~np.isfinite(array))[0])
            v.append(f"finite: {name}{list(bad)} = {_fmt(array[bad])} is not finite")
    return v


def _time_violations(times: np.ndarray, sample_period: float) -> list[str]:
    """time_from_start starts at 0, increases, and steps by the sample period (the last step at
    most that)."""
    v: list[str] = []
    if abs(times[0]) > TIME_TOLERANCE:
        v.append(f"time: time_from_start[0] = {_fmt(times[0])} s, expected 0")
    dt = np.diff(times)
    if np.any(dt <= 0):
        k = int(np.argmax(dt <= 0))
        v.append(
            f"time: not strictly increasing: time_from_start[{k + 1}] = "
            f"{_fmt(times[k + 1])} s <= time_from_start[{k}] = {_fmt(times[k])} s"
        )
    if len(dt) > 1:
        off = np.abs(dt[:-1] - sample_period) > TIME_TOLERANCE
        if off.any():
            k = int(np.argmax(off))
            v.append(
                f"time: {int(off.sum())} interval(s) differ from the sample period "
                f"{_fmt(sample_period)} s, first time_from_start[{k + 1}] - "
                f"time_from_start[{k}] = {_fmt(dt[k])} s"
            )
    if len(dt) and dt[-1] > sample_period + TIME_TOLERANCE:
        v.append(
            f"time: the last interval {_fmt(dt[-1])} s is longer than the sample period "
            f"{_fmt(sample_period)} s"
        )
    return v


def _endpoint_violations(
    model_doc: Mapping[str, Any], start: np.ndarray, goal: np.ndarray, pos: np.ndarray
) -> list[str]:
    """The first sample is the start and the last the goal."""
    v: list[str] = []
    for kind, sample, target in (("start", 0, start), ("goal", len(pos) - 1, goal)):
        _report(
            v,
            kind,
            (np.abs(pos[sample] - target) > ENDPOINT_TOLERANCE)[None],
            lambda _, j, sample=sample, target=target, kind=kind: (
                f"positions[{sample}][{j}] = {_fmt(pos[sample, j])} rad but {kind} "
                f"{_joint_label(model_doc, j)} is {_fmt(target[j])} rad"
            ),
        )
    return v


def _limit_violations(
    model_doc: Mapping[str, Any], motion: _Motion, vmax: np.ndarray, amax: np.ndarray
) -> list[str]:
    """Positions within the limits; |velocities| and |accelerations| within the scaled ones."""
    v: list[str] = []
    pos = motion.pos
    lim = np.vstack([np.asarray(arm["position_limits"], dtype=float) for arm in model_doc["arms"]])
    _report(
        v,
        "position limit",
        (pos < lim[:, 0] - POSITION_LIMIT_TOLERANCE) | (pos > lim[:, 1] + POSITION_LIMIT_TOLERANCE),
        lambda k, j: (
            f"positions[{k}][{j}] = {_fmt(pos[k, j])} rad of {_joint_label(model_doc, j)} is "
            f"outside [{_fmt(lim[j, 0])}, {_fmt(lim[j, 1])}]"
        ),
    )
    for kind, values, bound, unit in (
        ("velocity limit", motion.vel, vmax, "rad/s"),
        ("acceleration limit", motion.acc, amax, "rad/s^2"),
    ):
        _report(
            v,
            kind,
            np.abs(values) > bound * (1.0 + LIMIT_RELATIVE_TOLERANCE),
            lambda k, j, values=values, bound=bound, unit=unit: (
                f"|{_fmt(values[k, j])}| {unit} at sample {k} of {_joint_label(model_doc, j)} "
                f"exceeds {_fmt(bound[j])}"
            ),
        )
    return v


def _consistency_violations(
    model_doc: Mapping[str, Any], motion: _Motion, amax: np.ndarray
) -> list[str]:
    """Positions, velocities and accelerations integrate into each other (see
    :func:`check_trajectory`)."""
    v: list[str] = []
    pos, vel, acc = motion.pos, motion.vel, motion.acc
    dt = np.diff(motion.times)
    if not (len(dt) and np.all(dt > 0)):
        return v
    label = lambda j: _joint_label(model_doc, j)  # noqa: E731
    h = dt[:, None]
    a_bound = amax * (1.0 + LIMIT_RELATIVE_TOLERANCE)
    pos_error = np.abs(np.diff(pos, axis=0) - h * (vel[:-1] + vel[1:]) / 2)
    pos_tol = a_bound * h**2 / 4 + CONSISTENCY_ABSOLUTE_TOLERANCE
    _report(
        v,
        "position/velocity consistency",
        pos_error > pos_tol,
        lambda k, j: (
            f"interval {k}-{k + 1} of {label(j)}: positions change by "
            f"{_fmt(pos[k + 1, j] - pos[k, j])} rad, the velocities integrate to "
            f"{_fmt(dt[k] * (vel[k, j] + vel[k + 1, j]) / 2)} rad "
            f"(tolerance {pos_tol[k, j]:.3g})"
        ),
    )
    mean_acc = np.diff(vel, axis=0) / h
    slack = ACCELERATION_CONSISTENCY_FRACTION * a_bound + CONSISTENCY_ABSOLUTE_TOLERANCE / h
    low = np.minimum(acc[:-1], acc[1:]) - slack
    high = np.maximum(acc[:-1], acc[1:]) + slack
    _report(
        v,
        "velocity/acceleration consistency",
        (mean_acc < low) | (mean_acc > high),
        lambda k, j: (
            f"interval {k}-{k + 1} of {label(j)}: mean acceleration "
            f"{_fmt(mean_acc[k, j])} rad/s^2 is outside the sampled range "
            f"[{_fmt(acc[k : k + 2, j].min())}, {_fmt(acc[k : k + 2, j].max())}] rad/s^2 "
            f"(slack {slack[k, j]:.3g})"
        ),
    )
    return v


def _rest_violations(model_doc: Mapping[str, Any], motion: _Motion) -> list[str]:
    """Zero velocity and acceleration at the first and the last sample."""
    v: list[str] = []
    for sample in sorted({0, len(motion.pos) - 1}):
        for what, values, unit in (
            ("velocity", motion.vel, "rad/s"),
            ("acceleration", motion.acc, "rad/s^2"),
        ):
            _report(
                v,
                "rest",
                (np.abs(values[sample]) > REST_TOLERANCE)[None],
                lambda _, j, sample=sample, what=what, values=values, unit=unit: (
                    f"{what} at sample {sample} of {_joint_label(model_doc, j)} is "
                    f"{_fmt(values[sample, j])} {unit}, expected 0"
                ),
            )
    return v


def _hand_angle_violations(model_doc: Mapping[str, Any], pos: np.ndarray) -> list[str]:
    """The hand-forearm angle at every sample, on the arms that set a limit."""
    v: list[str] = []
    for m, arm in enumerate(model_doc["arms"]):
        limit = hand_forearm_limit(arm)
        if limit is None:
            continue
        own = pos[:, m * JOINTS_PER_ARM : (m + 1) * JOINTS_PER_ARM]
        pts = arm_points(arm, own)
        forearm = pts[:, 3] - pts[:, 2]
        hand = pts[:, 4] - pts[:, 3]
        dot = np.einsum("nk,nk->n", forearm, hand)
        lengths = np.linalg.norm(forearm, axis=1) * np.linalg.norm(hand, axis=1)
        floor = -(np.cos(limit) + HAND_ANGLE_TOLERANCE) * lengths
        angle = hand_forearm_angle(arm, own)
        _report(
            v,
            "hand-forearm angle",
            (dot < floor)[:, None],
            lambda k, _, arm=arm, angle=angle, limit=limit: (
                f"sample {k} of arm "
                f"{arm['name']!r}: the hand-forearm angle {np.degrees(angle[k]):.6g} deg is "
                f"below the arm's limit {np.degrees(limit):.6g} deg"
            ),
        )
    return v


def check_trajectory(model_doc: Mapping[str, Any], *args: Any, **options: Any) -> list[str]:
    """Every way the trajectory breaks the contract (empty = OK): the violations of
    :func:`check_with_clearances` (same arguments)."""
    return check_with_clearances(model_doc, *args, **options)[0]


def check_with_clearances(
    model_doc: Mapping[str, Any],
    start: Any,
    goal: Any,
    time_from_start: Any,
    positions: Any,
    velocities: Any,
    accelerations: Any,
    *,
    safety_distance: float | None = None,
    velocity_scale: float = 1.0,
    acceleration_scale: float = 1.0,
    sample_period: float = 0.01,
    obstacles: Sequence[Mapping[str, Any]] = (),
    held: Sequence[Sequence[Mapping[str, Any]]] = ((), ()),
) -> tuple[list[str], list[Clearance]]:
    """Every way the trajectory breaks the contract, as human-readable messages (empty = OK),
    and the least gap of each kind of pair (:func:`collision_check`; empty if the arrays'
    shapes or values are unusable).

    Args:
        model_doc: the model document (version 2, or version 1 mapped as
            :mod:`._world_model` says).
        start, goal: shape (14,), rad.
        time_from_start: shape (N,), s.
        positions: shape (N, 14), rad.
        velocities: shape (N, 14), rad/s.
        accelerations: shape (N, 14), rad/s^2.
        safety_distance: the least allowed surface gap, model units (``None``: the model's), in
            the document's meaning (:func:`._world_model.surface_gap`).
        velocity_scale, acceleration_scale: fractions of the limits that apply.
        sample_period: s.
        obstacles: the request's obstacle shape documents (world frame).
        held: per arm, the held objects' shape documents (flange frame).

    Raises:
        WorldError: an obstacle, held or world document it cannot read (naming the field).

    Each message starts with its kind: ``shape``, ``finite``, ``time``, ``start``, ``goal``,
    ``position limit``, ``velocity limit``, ``acceleration limit``, ``position/velocity
    consistency``, ``velocity/acceleration consistency``, ``rest``, ``clearance``, ``clearance
    between samples`` (both naming the pair kind, arm_arm, world or self, and the two bodies),
    ``hand-forearm angle``.

    Consistency (per interval k of length h = t_{k+1} - t_k, per joint j, A_j = acceleration
    limit * scale * (1 + LIMIT_RELATIVE_TOLERANCE)):

    * positions from velocities: |q_{k+1} - q_k - h (v_k + v_{k+1}) / 2| <= A_j h^2 / 4 + eps.
      Justification: e(t) = v(t) - chord(t) vanishes at both ends and, with |dv/dt| <= A and
      chord slope m, has slope in [-A - m, A - m]; hence e <= min((A - m) t, (A + m) (h - t)) and
      |integral of e| <= (A^2 - m^2) h^2 / (4 A) <= A h^2 / 4. This is sound for any motion with
      bounded acceleration, including acceleration jumps (trapezoidal velocity profiles).
    * velocities from accelerations: no jerk bound is known, and accelerations may jump inside an
      interval, so the trapezoid rule is not usable with a small tolerance. Instead the mean
      acceleration (v_{k+1} - v_k) / h must lie in [min(a_k, a_{k+1}), max(a_k, a_{k+1})]
      widened by ACCELERATION_CONSISTENCY_FRACTION * A_j + eps / h. This holds exactly when the
      acceleration is monotone within each interval (linear, or constant with one jump); a
      smooth acceleration with an extremum inside an interval exceeds the range by about
      h^2 |a''| / 8, far below 2 % of the limit at a 10 ms period.
    """
    start = np.asarray(start, dtype=float)
    goal = np.asarray(goal, dtype=float)
    motion = _Motion(
        *(
            np.asarray(x, dtype=float)
            for x in (time_from_start, positions, velocities, accelerations)
        )
    )
    world = World(model_doc, obstacles, held)
    v = _shape_violations(start, goal, motion)
    if v:
        return v, []
    vmax = _limits(model_doc, "velocity_limits") * velocity_scale
    amax = _limits(model_doc, "acceleration_limits") * acceleration_scale
    v += _time_violations(motion.times, sample_period)
    v += _endpoint_violations(model_doc, start, goal, motion.pos)
    v += _limit_violations(model_doc, motion, vmax, amax)
    v += _consistency_violations(model_doc, motion, amax)
    v += _rest_violations(model_doc, motion)
    gap = surface_gap(model_doc, safety_distance)
    clearances, collisions = collision_check(world, motion.times, motion.pos, gap)
    v += collisions
    v += _hand_angle_violations(model_doc, motion.pos)
    return v, clearances


def plan_violations(
    model_doc: Mapping[str, Any], start: Any, goal: Any, plan: Any, **options: Any
) -> list[str]:
    """:func:`check_trajectory` of a plan: anything with a ``trajectory`` holding
    ``time_from_start`` (N,) s, ``positions``, ``velocities`` and ``accelerations`` (N, 14)
    in rad, rad/s and rad/s^2; ``options`` as for :func:`check_trajectory`."""
    t = plan.trajectory
    return check_trajectory(
        model_doc,
        start,
        goal,
        t.time_from_start,
        t.positions,
        t.velocities,
        t.accelerations,
        **options,
    )


__all__ = [
    "ACCELERATION_CONSISTENCY_FRACTION",
    "ARM_COUNT",
    "CLEARANCE_BETWEEN_SAMPLES_FRACTION",
    "CLEARANCE_BETWEEN_SAMPLES_LENGTH_SHARE",
    "CLEARANCE_MAX_BISECTIONS",
    "CLEARANCE_SAMPLE_TOLERANCE",
    "CONSISTENCY_ABSOLUTE_TOLERANCE",
    "ENDPOINT_TOLERANCE",
    "HAND_ANGLE_TOLERANCE",
    "JOINT_COUNT",
    "LIMIT_RELATIVE_TOLERANCE",
    "LINK_NAMES",
    "MAX_REPORTED",
    "POINT_FRAMES",
    "POINT_NAMES",
    "POSITION_LIMIT_TOLERANCE",
    "REST_TOLERANCE",
    "TIME_TOLERANCE",
    "Clearance",
    "arm_points",
    "check_trajectory",
    "check_with_clearances",
    "collision_check",
    "configuration_collisions",
    "first_collisions",
    "hand_forearm_angle",
    "hand_forearm_limit",
    "joint_reach",
    "least_gaps",
    "length_scale",
    "link_distance",
    "plan_violations",
    "segment_distance",
    "trajectory_clearances",
]
