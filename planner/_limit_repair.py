"""The joint-limit repair: a function from a path to a new one that keeps each arm's joints
within their limits by turning its elbow about the shoulder-wrist axis, and its hand about the
forearm, in closed form (:mod:`~._arm_angle_limits`); see :func:`respect_limits`."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np

from ._arm_angle_limits import (
    ArmAngleJoints,
    FeasibleArmAngles,
    arm_angle_joints,
    feasible_arm_angles,
)
from ._clearance_repair import CLEARANCE_MARGIN
from ._geometry import dot, signed_angle, unit, wrap
from ._inverse_kinematics import elbow_circle, reference_direction
from ._layout import ARMS, arm_columns
from ._offsets import CORRECTION_GRID, NO_SPAN, LimitCorrection, Span, bump
from ._path import LIMIT_CLEARANCE, ArmPath
from .kernels import compiled, writable

ROLL_JOINT = 4
"""Index within an arm of joint 5, the forearm's roll: the one joint a hand azimuth turns."""
HAND_FRAME_JOINTS = slice(3, 7)
"""Joints 4 to 7 within an arm: those a hand carried with the elbow (rigid in the forearm's
frame) keeps."""
CORRECTION_SMOOTHING = 0.04
"""Half-width (in t) of the two dilate-and-average passes that smooth a joint-limit
correction; narrower near the start and the goal, where the correction must vanish."""
OFFSET_STEP = np.radians(1.0)
"""Grid (rad) of the arm-angle offsets among which :func:`uniform_corrections` and
:func:`limit_arm_angles` choose."""
ROLL_MARGIN = 0.1
"""Distance (rad) from joint 5's limits, beyond :data:`~._path.LIMIT_CLEARANCE`, that a
hand-azimuth correction leaves where it can (the middle of the feasible offsets where it
cannot): a wrist that hugs its limit leaves the blended, timed motion no room."""
ROUNDING = 1e-9
"""Share of :data:`OFFSET_STEP` below which an offset is taken as on the grid already."""
ELBOW_CHOICE_STEP = np.radians(20.0)
"""Least difference (rad) between the elbow offsets of two uniform limit corrections tried."""
LIMIT_CHOICES = 6
"""Most uniform limit corrections tried for clearance before the farthest apart is taken."""
OFFSET_REACH = 10
"""Grid steps by which :func:`limit_arm_angles`'s offset may change between two samples."""
JOINT_SWING = np.pi
"""Largest change (rad) of a joint's wrapped value between two reference samples that
:func:`limit_arm_angles` accepts: the path joins samples the short way round, so a wider
change is the joint passing through +-pi, the far side of its limits (all inside (-pi, pi))."""
GOAL_MISMATCH = 1e-9
"""Arm angle (rad): a limit-respecting arm angle this far from the path's at the goal does not
reach the goal, and the correction is not made."""
WRAP_SLACK = 1e-9
"""rad: bound on the difference between :func:`~._geometry.wrap`'s size of an angle and the
plain estimate ``|a - 2 pi round(a / 2 pi)|`` (both are within 1e-14 of the exact value)."""
TWO_PI = 2.0 * np.pi
SMOOTHING_ROUNDING = 1e-9
"""Share of a grid step below which a smoothing half-width counts as a whole step."""


def respect_limits(path: ArmPath, limits: np.ndarray, safety: float | None = None) -> ArmPath:
    """Turn an elbow about its shoulder-wrist axis, and its hand about the forearm, where the
    path leaves a joint's limits, in closed form (:mod:`~._arm_angle_limits`).

    On each arm whose joints come within :data:`~._path.LIMIT_CLEARANCE` of ``limits`` (shape
    (14, 2), rad) on the reference path, the feasible arm angles of every reference sample are
    found in closed form for that sample's wrist, hand direction and joint 7 (limits
    :data:`~._path.LIMIT_CLEARANCE` inside, no closer than the start and the goal themselves;
    the hand-forearm angle limit too; joints 4 and 7, which no arm angle moves, are not asked:
    :func:`turnable_limits`). The other arm does not change. In order of preference:

    1. the uniform corrections (:func:`uniform_corrections`): over the violating span
       (:meth:`~._path.ArmPath.span`, C2 ramps), an arm-angle offset with the hand kept, then a
       hand-azimuth offset about the forearm, which turns joint 5 one for one and no other
       joint: it undoes a wrist joint wound past its limit by the hand's own motion, which no
       elbow turn with the hand kept can. The pair that keeps every sample feasible with the
       least added joint excursion, found exactly (no trial steps); with a ``safety``
       distance, one that keeps the links apart (:func:`_limit_repair`);
    2. failing that, the per-sample correction: the feasible arm angle nearest the planned
       one at each sample, continuous (:func:`limit_arm_angles`), smoothed
       (:func:`smooth_correction`); it follows the limits most closely but moves fastest,
       so it is the last resort (on the default preset it doubled one motion's duration).

    A correction that leaves the arm outside its limits or changes the goal's joint-space
    transition (a joint winding a full turn) is not taken. Returns the path unchanged where
    nothing works (the verification then reports it).
    """
    limits = turnable_limits(limits)
    for i in range(2):
        if not path.outside(limits, arm_columns(i)).any():
            continue
        path = _limit_repair(path, i, limits, safety) or path
    return path


def turnable_limits(limits: np.ndarray) -> np.ndarray:
    """Joint limits (14, 2) rad with joints 4 and 7 of each arm unbounded: joint 4 follows the
    shoulder-wrist distance and joint 7 is set directly, so no arm angle or hand azimuth
    moves them and :func:`respect_limits` leaves them to the verification."""
    turnable = np.array(limits, dtype=float)
    for own in ARMS:
        rows = np.arange(own.start, own.stop)[[3, 6]]
        turnable[rows] = [-np.inf, np.inf]
    return turnable


def _limit_repair(
    path: ArmPath, i: int, limits: np.ndarray, safety: float | None
) -> ArmPath | None:
    """The path with arm i brought within ``limits`` (14, 2) rad by the corrections of
    :func:`respect_limits`, in its order, or None.

    The uniform corrections are tried cheapest first; with a ``safety`` distance (model
    units), one whose reference path brings the links closer than both
    :data:`~._clearance_repair.CLEARANCE_MARGIN` times it and the uncorrected path does is
    passed over for the next choice with another elbow offset (:data:`ELBOW_CHOICE_STEP`
    apart, at most :data:`LIMIT_CHOICES` tried); if every one does, the one that keeps the
    links farthest apart is taken."""
    problem = limit_problem(path, i, limits[arm_columns(i)])
    floor = -np.inf
    if safety is not None:
        floor = min(safety * CLEARANCE_MARGIN, float(path.clearance.min()))
    best: tuple[float, ArmPath] | None = None
    for correction in problem.uniform_choices():
        found = _corrected(path, i, limits, correction)
        if found is None:
            continue
        least = float(found.clearance.min())
        if least >= floor:
            return found
        if best is None or least > best[0]:
            best = least, found
    if best is not None:
        return best[1]
    return _corrected(path, i, limits, problem.per_sample())


def _corrected(
    path: ArmPath, i: int, limits: np.ndarray, correction: LimitCorrection | None
) -> ArmPath | None:
    """The path with arm i's limit ``correction``, if there is one and it brings the arm
    within ``limits`` (14, 2) rad and keeps its goal transition; else None."""
    if correction is None:
        return None
    own = arm_columns(i)
    candidate = path.with_offsets(path.offsets.limited(i, correction))
    if np.array_equal(candidate.correction[own], path.correction[own]) and not (
        candidate.outside(limits, own).any()
    ):
        return candidate
    return None


@dataclass(frozen=True)
class LimitProblem:
    """Arm i's joint-limit problem on one path (:func:`limit_problem`) and its corrections.

    Attributes:
        joints: the arm's joints as functions of its arm angle at each reference sample.
        kept: the limits asked, shape (7, 2), rad.
        least_cosine: least forearm-hand direction cosine asked (-inf: none).
        planned: the path's arm angle at each reference sample, shape (N,), rad.
        roll: the path's joint 5 at each reference sample, shape (N,), rad.
        t: the reference samples' conditional times, shape (N,).
        span: where the arm leaves ``kept``.
    """

    joints: ArmAngleJoints
    kept: np.ndarray
    least_cosine: float
    planned: np.ndarray
    roll: np.ndarray
    t: np.ndarray
    span: Span

    def uniform_choices(self) -> Iterator[LimitCorrection]:
        """The uniform corrections over the span (:func:`uniform_corrections`), hand kept and
        hand carried, least added joint excursion first, one per elbow offset
        :data:`ELBOW_CHOICE_STEP` apart and way of the hand, at most :data:`LIMIT_CHOICES`."""
        weight = bump(self.t, self.span)
        found = [*self._choices(weight, False), *self._choices(weight, True)]
        grid_weight = bump(CORRECTION_GRID, self.span)
        for _, carried, elbow, hand in sorted(found, key=lambda choice: choice[0])[:LIMIT_CHOICES]:
            yield LimitCorrection(elbow * grid_weight, hand * grid_weight, carried)

    def _choices(self, weight: np.ndarray, carried: bool) -> list[tuple[float, bool, float, float]]:
        """The uniform corrections of one way of the hand as (excursion, carried, elbow, hand)
        rad, the cheapest of each :data:`ELBOW_CHOICE_STEP` bucket of elbow offsets."""
        free = self.kept.copy()
        free[HAND_FRAME_JOINTS if carried else ROLL_JOINT] = [-np.inf, np.inf]
        least_cosine = -np.inf if carried else self.least_cosine
        feasible = feasible_arm_angles(self.joints, free, least_cosine)
        offsets, excursion = uniform_corrections(
            self.joints, feasible, self.planned, weight, self.roll, self.kept[ROLL_JOINT], carried
        )
        buckets = np.round(offsets[:, 0] / ELBOW_CHOICE_STEP)
        _, first = np.unique(buckets, return_index=True)
        return [
            (float(excursion[k]), carried, float(offsets[k, 0]), float(offsets[k, 1]))
            for k in np.sort(first)
        ]

    def per_sample(self) -> LimitCorrection | None:
        """The elbow's smoothed per-sample correction (:func:`limit_arm_angles`,
        :func:`smooth_correction`), the hand kept; or None."""
        feasible = feasible_arm_angles(self.joints, self.kept, self.least_cosine)
        chosen = limit_arm_angles(self.joints, feasible, self.planned)
        if chosen is None or abs(chosen[-1] - self.planned[-1]) > GOAL_MISMATCH:
            return None
        turn = np.interp(CORRECTION_GRID, self.t, chosen - self.planned)
        return LimitCorrection(smooth_correction(turn))


def limit_problem(path: ArmPath, i: int, limits: np.ndarray) -> LimitProblem:
    """Arm i's joint-limit problem on ``path`` for ``limits`` (7, 2) rad: its joints as
    functions of the arm angle at every reference sample, for that sample's wrist, hand
    direction and joint 7; the limits :data:`~._path.LIMIT_CLEARANCE` inside but no closer than
    the start and the goal; the hand-forearm angle limit where the arm has one."""
    arm = path.arms[i]
    own = arm_columns(i)
    t = path.reference.t
    wrists, elbows, hands = path.reference_geometry
    joint7 = path.start[own][-1] + (path.goal[own][-1] - path.start[own][-1]) * t
    joints = arm_angle_joints(arm, wrists[:, i], hands[:, i], joint7, path.basis.branches[i])
    kept = _kept_limits(limits, np.stack([path.start[own], path.goal[own]]))
    least_cosine = -np.inf
    if arm.min_hand_forearm_angle is not None:
        forearm = unit(wrists[[0, -1], i] - elbows[[0, -1], i])
        end_cosines = dot(forearm, hands[[0, -1], i])
        least_cosine = min(-np.cos(arm.min_hand_forearm_angle + LIMIT_CLEARANCE), *end_cosines)
    centre, _, axis = elbow_circle(arm, wrists[:, i])
    planned = np.unwrap(signed_angle(reference_direction(arm, axis), elbows[:, i] - centre, axis))
    q = path.reference.q[:, own]
    violating = np.any((q < kept[:, 0]) | (q > kept[:, 1]), axis=1)
    span = path.span(violating) if violating.any() else NO_SPAN
    roll = q[:, ROLL_JOINT].copy()
    return LimitProblem(joints, kept, float(least_cosine), planned, roll, t, span)


def _kept_limits(limits: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """The limits (7, 2) rad asked of an arm: ``limits`` (7, 2) rad
    :data:`~._path.LIMIT_CLEARANCE` inside, but no closer than its ``ends`` (2, 7) rad."""
    return np.stack(
        [
            np.minimum(limits[:, 0] + LIMIT_CLEARANCE, ends.min(axis=0)),
            np.maximum(limits[:, 1] - LIMIT_CLEARANCE, ends.max(axis=0)),
        ],
        axis=1,
    )


def _offset_grid() -> np.ndarray:
    """Arm-angle offsets (M,) rad on the :data:`OFFSET_STEP` grid over a turn, 0 among them."""
    offsets = np.arange(-np.pi, np.pi, OFFSET_STEP)
    return offsets - offsets[np.argmin(np.abs(offsets))]


def uniform_corrections(
    joints: ArmAngleJoints,
    feasible: FeasibleArmAngles,
    planned: np.ndarray,
    weight: np.ndarray,
    roll: np.ndarray,
    roll_limits: np.ndarray,
    carried: bool,
) -> tuple[np.ndarray, np.ndarray]:
    """The uniform offsets (c, d) rad, arm angle and hand azimuth, such that the arm angles
    ``planned + c * weight`` (N,) rad are in ``feasible`` (which leaves joint 5 free) and swing
    no joint by more than :data:`JOINT_SWING` between samples, and joint 5 stays within
    ``roll_limits`` ``[lo, hi]`` rad; with ``carried``, the hand turns with the elbow, so
    joints 4 to 7 keep their values and only joints 1 to 3 follow the arm angle.

    Returns:
        the offsets, shape (K, 2) rad, least added joint excursion first (the sum over
        joints of the largest change over samples), and those excursions (K,) rad; K = 0
        where the weight is zero everywhere or nothing fits.

    ``c`` is taken on a grid of :data:`OFFSET_STEP`; all of them are checked in one
    evaluation of the closed-form joints. The hand's azimuth about the forearm turns joint 5
    one for one and no other joint, so for each ``c`` joint 5 at a sample is its path value
    ``roll`` (N,) rad plus the change the arm angle brings plus ``d * weight``: each sample
    bounds ``d`` to an interval, and ``d`` is the value nearest zero of their intersection
    (rounded outwards to :data:`OFFSET_STEP` where that stays inside)."""
    none = np.empty((0, 2)), np.empty(0)
    if not np.any(weight > 0.0):
        return none
    offsets = _offset_grid()
    offsets = offsets[np.argsort(np.abs(offsets), kind="stable")]
    psi = planned[:, None] + weight[:, None] * offsets[None, :]
    good = np.all(feasible.contains(psi), axis=0)
    if not good.any():
        return none
    q = joints.joints(psi[:, good])
    q0 = joints.joints(planned[:, None])
    if carried:
        q[..., HAND_FRAME_JOINTS] = q0[..., HAND_FRAME_JOINTS]
    others = [k for k in range(7) if k != ROLL_JOINT]
    steady = np.all(np.abs(np.diff(q[..., others], axis=0)) <= JOINT_SWING, axis=(0, 2))
    change = np.unwrap(wrap(q[..., ROLL_JOINT] - q0[..., ROLL_JOINT]), axis=0)
    bounds = _RollBounds.of(roll[:, None] + change, weight, roll_limits)
    fits = steady & bounds.fixed & (bounds.least <= bounds.most)
    if not fits.any():
        return none
    azimuth = bounds.azimuths()
    others_moved = _largest_turns(q[..., others] - q0[..., others]).sum(axis=1)
    roll_moved = np.abs(change + weight[:, None] * azimuth[None, :]).max(axis=0)
    excursion = others_moved + roll_moved
    order = np.flatnonzero(fits)[np.argsort(excursion[fits], kind="stable")]
    return np.stack([offsets[good][order], azimuth[order]], axis=1), excursion[order]


def _largest_turns(change: np.ndarray) -> np.ndarray:
    """``np.abs(wrap(change)).max(axis=0)`` for ``change`` (N, ...) rad, with :func:`wrap` (a
    complex exponential) taken only where the size of the wrapped change can be the largest:
    within :data:`WRAP_SLACK` of the largest of a plain estimate of it (a zero change wraps to
    zero exactly)."""
    estimate = np.abs(change - TWO_PI * np.round(change / TWO_PI))
    top = estimate.max(axis=0)
    near = (estimate >= top - WRAP_SLACK) & (change != 0.0)
    size = np.where(change == 0.0, 0.0, -np.inf)
    size[near] = np.abs(wrap(change[near]))
    return np.where(np.isnan(top), np.nan, size.max(axis=0))


@dataclass(frozen=True)
class _RollBounds:
    """What joint 5's limits leave of a hand-azimuth offset d (rad), per arm-angle offset (K,).

    Attributes:
        fixed: whether joint 5 is within its limits where the weight is zero.
        least, most: the offsets d that keep it within them elsewhere (empty where least >
            most).
        inner_least, inner_most: the same, :data:`ROLL_MARGIN` inside the limits.
    """

    fixed: np.ndarray
    least: np.ndarray
    most: np.ndarray
    inner_least: np.ndarray
    inner_most: np.ndarray

    @staticmethod
    def of(joint5: np.ndarray, weight: np.ndarray, roll_limits: np.ndarray) -> _RollBounds:
        """The bounds for joint 5 (N, K) rad with no hand offset, the offset's ``weight`` (N,)
        and joint 5's ``roll_limits`` [lo, hi] rad."""
        moved = weight > 0.0
        lo, hi = float(roll_limits[0]), float(roll_limits[1])
        share = weight[moved, None]
        return _RollBounds(
            fixed=np.all((joint5[~moved] >= lo) & (joint5[~moved] <= hi), axis=0),
            least=np.max((lo - joint5[moved]) / share, axis=0),
            most=np.min((hi - joint5[moved]) / share, axis=0),
            inner_least=np.max((lo + ROLL_MARGIN - joint5[moved]) / share, axis=0),
            inner_most=np.min((hi - ROLL_MARGIN - joint5[moved]) / share, axis=0),
        )

    def azimuths(self) -> np.ndarray:
        """The hand-azimuth offset (K,) rad: nearest zero within the inner bounds (their
        middle where there are none), rounded outwards to :data:`OFFSET_STEP` where that
        stays within the bounds."""
        roomy = self.inner_least <= self.inner_most
        nearest = np.where(
            roomy,
            np.minimum(np.maximum(0.0, self.inner_least), self.inner_most),
            0.5 * (self.least + self.most),
        )
        steps = np.ceil(np.abs(nearest) / OFFSET_STEP - ROUNDING)
        rounded = np.copysign(steps * OFFSET_STEP, nearest)
        return np.where((self.least <= rounded) & (rounded <= self.most), rounded, nearest)


def limit_arm_angles(
    joints: ArmAngleJoints, feasible: FeasibleArmAngles, planned: np.ndarray
) -> np.ndarray | None:
    """The arm angle (N,) rad at each sample, continuous, feasible and near ``planned`` (N,)
    rad, equal to it at the first and the last sample; None where there is none.

    Which feasible interval to take at each sample is a shortest path over samples: offsets
    from ``planned`` on a grid of :data:`OFFSET_STEP` (the planned angle itself included),
    feasible ones only, changing from one sample to the next as :func:`_offset_shifts` allows
    and swinging no joint by more than :data:`JOINT_SWING`; the cost is the offset's size
    plus its change. In the chosen interval the arm angle is then the planned one clipped to
    it (the feasible angle nearest the planned one), where that keeps the joints' swing.
    """
    offsets = _offset_grid()
    zero = int(np.argmin(np.abs(offsets)))
    psi = planned[:, None] + offsets[None, :]
    came_from = _cheapest_offsets(
        joints.joints(psi), feasible.contains(psi), planned, offsets, zero
    )
    if came_from is None:
        return None
    index = np.empty(len(planned), dtype=int)
    index[-1] = zero
    for k in range(len(planned) - 1, 0, -1):
        index[k - 1] = came_from[k, index[k]]
    chosen = planned + offsets[index]
    return _clipped_to_intervals(joints, feasible, planned, chosen)


def _cheapest_offsets(
    q: np.ndarray, allowed: np.ndarray, planned: np.ndarray, offsets: np.ndarray, zero: int
) -> np.ndarray | None:
    """The shortest path of :func:`limit_arm_angles` from offset ``zero`` at the first sample
    to it at the last (:func:`~.kernels._offset_paths.cheapest_offsets`): for each sample and
    offset (N, M), the offset it is reached from (row 0 unused); None where the last sample
    cannot be reached at offset ``zero``.

    Args:
        q: joints at each sample and offset, shape (N, M, 7) rad.
        allowed: whether each offset is feasible at each sample, shape (N, M).
        planned: the planned arm angles (N,) rad.
        offsets: the offsets (M,) rad.
        zero: the index of offset 0.
    """
    came_from = np.zeros(allowed.shape, dtype=np.int64)
    lo, hi = _offset_shifts(planned)
    reached = compiled("offset_paths").cheapest_offsets(
        writable(q),
        np.asarray(allowed, dtype=bool),
        writable(offsets),
        zero,
        lo,
        hi,
        OFFSET_STEP,
        JOINT_SWING,
        came_from,
    )
    return came_from if reached else None


def _offset_shifts(planned: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The least and the most grid steps (N,) by which the offset may change into each sample
    (entry 0 unused), from the planned arm angles ``planned`` (N,) rad: from keeping the
    offset (the arm angle follows the planned one) to keeping the arm angle (the offset takes
    up the planned step), widened by :data:`OFFSET_REACH` on each side."""
    back = -np.diff(planned)
    lo = np.floor(np.where(back < 0.0, back, 0.0) / OFFSET_STEP).astype(np.int64) - OFFSET_REACH
    hi = np.ceil(np.where(back > 0.0, back, 0.0) / OFFSET_STEP).astype(np.int64) + OFFSET_REACH
    return np.concatenate([[0], lo]), np.concatenate([[0], hi])


def _clipped_to_intervals(
    joints: ArmAngleJoints, feasible: FeasibleArmAngles, planned: np.ndarray, chosen: np.ndarray
) -> np.ndarray:
    """``chosen`` (N,) rad with each sample moved to the angle of its feasible interval
    nearest ``planned`` (N,) rad, where that swings no joint by more than
    :data:`JOINT_SWING` from its neighbours (the samples' own choices otherwise, and
    everywhere if the clipped samples together still do)."""
    clipped = chosen.copy()
    for k in range(len(chosen)):
        interval = feasible.interval_of(k, float(chosen[k]))
        if interval is not None:
            clipped[k] = min(max(float(planned[k]), interval[0]), interval[1])
    q_chosen = joints.joints(chosen[:, None])[:, 0]
    q_clipped = joints.joints(clipped[:, None])[:, 0]
    previous = np.vstack([q_chosen[:1], q_chosen[:-1]])
    following = np.vstack([q_chosen[1:], q_chosen[-1:]])
    steady = np.all(
        (np.abs(q_clipped - previous) <= JOINT_SWING)
        & (np.abs(q_clipped - following) <= JOINT_SWING),
        axis=1,
    )
    result = np.where(steady, clipped, chosen)
    q_result = joints.joints(result[:, None])[:, 0]
    if np.any(np.abs(np.diff(q_result, axis=0)) > JOINT_SWING):
        return chosen
    return result


def smooth_correction(correction: np.ndarray) -> np.ndarray:
    """A correction (rad) at :data:`~._path.CORRECTION_GRID` smoothed so that the time law can
    follow it and at least as large: its positive and negative parts are each dilated (running
    maximum over twice the half-width) and averaged over the half-width, twice; the
    half-width is :data:`CORRECTION_SMOOTHING`, shrinking to zero at the ends so that the
    correction still vanishes at the start and the goal."""
    step = float(CORRECTION_GRID[1] - CORRECTION_GRID[0])
    reach = np.minimum(CORRECTION_SMOOTHING, np.minimum(CORRECTION_GRID, 1.0 - CORRECTION_GRID) / 2)
    width = np.floor(reach / step + SMOOTHING_ROUNDING).astype(int)
    parts = []
    for part in (np.maximum(correction, 0.0), np.maximum(-correction, 0.0)):
        for _ in range(2):
            part = _windowed(part, 2 * width, np.max)
            part = _windowed(part, width, np.mean)
        parts.append(part)
    return parts[0] - parts[1]


def _windowed(values: np.ndarray, width: np.ndarray, reduce: Callable[..., float]) -> np.ndarray:
    """``reduce`` of values (N,) over the window of half-width ``width[k]`` samples about each
    sample k."""
    n = len(values)
    return np.array(
        [reduce(values[max(0, k - w) : min(n, k + w + 1)]) for k, w in enumerate(width)]
    )


__all__ = [
    "CORRECTION_SMOOTHING",
    "ELBOW_CHOICE_STEP",
    "GOAL_MISMATCH",
    "HAND_FRAME_JOINTS",
    "JOINT_SWING",
    "LIMIT_CHOICES",
    "OFFSET_REACH",
    "OFFSET_STEP",
    "ROLL_JOINT",
    "ROLL_MARGIN",
    "ROUNDING",
    "SMOOTHING_ROUNDING",
    "WRAP_SLACK",
    "LimitProblem",
    "limit_arm_angles",
    "limit_problem",
    "respect_limits",
    "smooth_correction",
    "turnable_limits",
    "uniform_corrections",
]
