"""The geometric path of both arms: the three stages plus the transitions to start and goal.

``q(t)`` for the paper's conditional time ``t`` in [0, 1]:

* wrists on the polygon of stage 1;
* elbows at the strategy's point of their circle (stage 2, with its coincident-centres
  case, when stage 1 pushes, on the side :func:`~.elbows.over_side` takes there), turned
  about the shoulder-wrist axis by an arm-angle offset that fades out from the start's own
  offset at ``t = 0`` to zero at the first intermediate point, and in from zero at the last
  intermediate point to the goal's offset at ``t = 1`` (with no push, both windows meet
  at ``t = 1/2``);
* hands along the strategy's direction (stage 3), with the start's and the goal's bend from the
  forearm and azimuth about it faded out and in over the same windows; the bend never drops
  below the 90 deg hand-forearm angle because it is a convex mix of angles that respect it
  (the strategy's is kept :data:`HAND_BEND` 1 deg inside the limit);
* joint 7 (the roll of the hand, which moves no link) linear from start to goal;
* joints by closed-form IK in the start's branches; when the goal lies in another branch (or
  a joint turns a full revolution), the remaining joint difference is added with the same fade
  over the goal window: a joint-space transition, reported as such.

Fades use the C2 quintic smoothstep, so ``q(t)`` is smooth inside each stage-1 segment.

With ``least_intervention`` (the ``paper`` candidate) the wrists are the same, but the elbows
and hands follow the arms' own start-to-goal redundancy: each elbow's arm angle (measured from
the IK's reference direction) and each hand's bend from the forearm and azimuth about it
(measured from the normal of the own arm's plane) are interpolated linearly in ``t`` from the
start's to the goal's, and turned towards the strategy's elbow and hand by the *proximity
weight*: 1 over the span of ``t`` where the links of that own-redundancy path come closer than
:data:`PROXIMITY_FAR` times the safety distance, fading (C2) to 0 outside it, as the repairs'
offsets do (see :meth:`ArmPath._span`). Where the arms never come that close the motion never
visits the strategy's posture.
"""

from __future__ import annotations

import copy
from collections.abc import Callable, Iterator
from dataclasses import dataclass, replace

import numpy as np

from .arm_angle_limits import (
    ArmAngleJoints,
    FeasibleArmAngles,
    arm_angle_joints,
    feasible_arm_angles,
)
from .elbows import Circle, elbow_circles, over_side, strategy_directions, strategy_elbows
from .geometry import (
    dot,
    perpendicular_part,
    perpendiculars,
    rotate,
    signed_angle,
    smoothstep,
    unit,
)
from .hands import side_of, strategy_hand
from .inverse_kinematics import (
    arm_angle,
    branches_of,
    elbow_circle,
    reference_direction,
    solve,
    unwrap_towards,
)
from .kinematics import ELBOW, HAND, WRIST, points
from .layout import ARMS, JOINT_COUNT, arm_columns
from .model import RobotModel
from .verification import arm_points, link_distances
from .wrists import WristPath, closest_approach

HALF_PI = np.pi / 2
ROLL_JOINT = 4
"""Index within an arm of joint 5, the forearm's roll: the one joint a hand azimuth turns."""
HAND_FRAME_JOINTS = slice(3, 7)
"""Joints 4 to 7 within an arm: those a hand carried with the elbow (rigid in the forearm's
frame) keeps."""
HAND_BEND = HALF_PI - np.radians(1.0)
"""Bend (rad) of the hand from the forearm direction that the path gives the strategy's hand:
the paper's 90 deg is the limit itself, so the path keeps 1 deg inside it (hand-forearm angle
91 deg), and interpolation cannot cross it."""
REFERENCE_SAMPLES = 64
"""Samples per stage-1 segment of the reference path along which joint angles are unwrapped."""
ARM_ANGLE_STEPS = tuple(np.radians(sign * step) for step in range(20, 181, 20) for sign in (1, -1))
"""Hand-azimuth and arm-angle offsets (rad) :func:`keep_clear` tries, smallest first."""
CORRECTION_GRID = np.linspace(0.0, 1.0, 257)
"""Times t at which a joint-limit correction of the arm angle is stored (linear in between)."""
CORRECTION_SMOOTHING = 0.04
"""Half-width (in t) of the two dilate-and-average passes that smooth a joint-limit
correction; narrower near the start and the goal, where the correction must vanish."""
OFFSET_STEP = np.radians(1.0)
"""Grid (rad) of the arm-angle offsets among which :func:`uniform_corrections` and
:func:`limit_arm_angles` choose."""
ROLL_MARGIN = 0.1
"""Distance (rad) from joint 5's limits, beyond :data:`LIMIT_CLEARANCE`, that a hand-azimuth
correction leaves where it can (the middle of the feasible offsets where it cannot): a wrist
that hugs its limit leaves the blended, timed motion no room."""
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
SEARCH_BATCH = 6
"""Trial offsets of :data:`ARM_ANGLE_STEPS` that one evaluation of :func:`_search` takes
together (the three smallest magnitudes, both signs, first)."""
GOAL_MISMATCH = 1e-9
"""Arm angle (rad): a limit-respecting arm angle this far from the path's at the goal does not
reach the goal, and the correction is not made."""
LIMIT_CLEARANCE = 0.01
"""Distance (rad) from a joint limit that the reference path must keep, so that the time law's
interpolation between reference samples cannot cross the limit."""
CLEARANCE_MARGIN = 1.1
"""Share of the safety distance that :meth:`ArmPath.keep_clear` asks of the reference path."""
CORRECTION_THRESHOLD = 1e-9
"""Joint difference (rad) at the goal below which no joint-space transition is needed."""
PROXIMITY_FAR = 1.5
"""Least link distance, as a multiple of the safety distance, below which the
least-intervention path turns its elbows and hands towards the strategy's."""


Span = tuple[float, float, float]
"""Where a weight applies on the path: (lo, hi, ramp) in t, 1 on [lo, hi], fading (C2) over
``ramp`` on each side; ramp 0 is no weight anywhere."""
NO_SPAN: Span = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class LimitCorrection:
    """One arm's joint-limit correction, at the :data:`CORRECTION_GRID` times.

    Attributes:
        elbow: the elbow's turn about the shoulder-wrist axis, shape (grid,), rad.
        hand: then the hand's turn about the forearm, which turns joint 5 by as much and no
            other joint, shape (grid,), rad; None: no turn.
        carried: whether the hand turns with the elbow, rigid in the forearm's frame (joints
            4 to 7 unchanged), or stays where the rest of the path puts it (the wrist joints
            take up the elbow's turn).
    """

    elbow: np.ndarray
    hand: np.ndarray | None = None
    carried: bool = False


@dataclass(frozen=True)
class Offsets:
    """What the repairs and the least-intervention turn change on a path.

    Attributes:
        arm_angle: per arm, the elbow's arm-angle offset, rad.
        hand: per arm, the hand's azimuth offset about the forearm, rad.
        spans: per arm, where its offsets apply.
        strategy: where the least-intervention path turns towards the strategy.
        limits: per arm, its joint-limit correction or None (see :func:`respect_limits`).
    """

    arm_angle: tuple[float, float] = (0.0, 0.0)
    hand: tuple[float, float] = (0.0, 0.0)
    spans: tuple[Span, Span] = (NO_SPAN, NO_SPAN)
    strategy: Span = NO_SPAN
    limits: tuple[LimitCorrection | None, LimitCorrection | None] = (None, None)

    def offset(self, kind: str, arm: int, value: float, span: Span) -> Offsets:
        """These offsets with arm ``arm``'s ``kind`` (``"arm_angle"`` or ``"hand"``) set to
        ``value`` over ``span``."""
        values = list(getattr(self, kind))
        values[arm] = value
        spans = list(self.spans)
        spans[arm] = span
        return replace(self, **{kind: tuple(values)}, spans=tuple(spans))  # type: ignore[arg-type]


def _bump(t: np.ndarray, span: Span) -> np.ndarray:
    """Weight (N,) at t of a span (lo, hi, ramp): 1 on [lo, hi], fading (C2) over ``ramp`` on
    each side; 0 everywhere for ramp 0."""
    lo, hi, ramp = span
    if ramp <= 0.0:
        return np.zeros_like(t)
    return smoothstep((t - (lo - ramp)) / ramp) * smoothstep(((hi + ramp) - t) / ramp)


def _wrap(angle: np.ndarray) -> np.ndarray:
    """Angles (rad) wrapped into (-pi, pi]."""
    return np.angle(np.exp(1j * angle))


class ArmPath:
    """Both arms' geometric path ``q(t)``, an immutable value; see the module docstring.

    Nothing changes a path once it is made: the repairs (:func:`respect_limits`,
    :func:`keep_clear`, :func:`toward_strategy`) return new paths, made by
    :meth:`with_offsets`, which share everything that does not depend on the offsets.

    Args:
        model: the robot.
        start, goal: shape (14,), rad.
        wrists: stage 1's wrist polygon.
        least_intervention: follow the arms' own redundancy, turned towards the strategy only
            over ``offsets.strategy`` (see the module docstring).
        offsets: the repairs' offsets and the strategy's span.
    """

    def __init__(
        self,
        model: RobotModel,
        start: np.ndarray,
        goal: np.ndarray,
        wrists: WristPath,
        least_intervention: bool = False,
        offsets: Offsets = Offsets(),
    ) -> None:
        self.model = model
        self.least_intervention = least_intervention
        self.arms = model.arms
        self.start = start
        self.goal = goal
        self.wrists = wrists
        interior = wrists.times[1:-1]
        self.window = (float(interior[0]), float(interior[-1])) if interior.size else (0.5, 0.5)
        self.branches = [branches_of(arm, start[arm_columns(i)]) for i, arm in enumerate(self.arms)]
        self.over, self.sides = self._sides()
        ends = np.array([0.0, 1.0])
        self._elbow_offsets, self._bends, self._azimuths = self._end_offsets(ends)
        if least_intervention:
            self._own_arm_angles, self._own_azimuths = self._own_redundancy()
        self._reference_t = np.concatenate(
            [
                np.linspace(a, b, REFERENCE_SAMPLES, endpoint=False)
                for a, b in zip(wrists.times[:-1], wrists.times[1:], strict=True)
            ]
            + [[1.0]]
        )
        self.offsets = offsets
        self._rebuild()

    def with_offsets(self, offsets: Offsets) -> ArmPath:
        """The same path with other offsets (a new path; this one is unchanged)."""
        path = copy.copy(self)
        path.offsets = offsets
        path._rebuild()
        return path

    def _rebuild(self) -> None:
        """Unwrap the reference path, derive the goal's joint-space correction, and keep the
        reference path's joints (its link distances are derived on demand) for the repairs."""
        self.correction = np.zeros(JOINT_COUNT)
        self._reference_q = unwrap_towards(self._raw_joints(self._reference_t), self.start)
        correction = self.goal - self._reference_q[-1]
        correction[np.abs(correction) < CORRECTION_THRESHOLD] = 0.0
        self.correction = correction
        self._reference_path = self.evaluate(self._reference_t)[0]
        self._reference_clearance: np.ndarray | None = None

    @property
    def arm_angle_adjusted(self) -> tuple[bool, bool]:
        """Per arm: whether a repair turned the elbow or the hand off its rule."""
        moved = [self.stepped(i) or self.offsets.limits[i] is not None for i in range(2)]
        return moved[0], moved[1]

    def stepped(self, i: int) -> bool:
        """Whether arm i has an arm-angle or hand offset over its span (:func:`keep_clear`)."""
        return self.offsets.arm_angle[i] != 0.0 or self.offsets.hand[i] != 0.0

    def span(self, mask: np.ndarray) -> Span:
        """The span (lo, hi, ramp) of the reference samples in ``mask``: full weight over their
        span of t widened by half its distance to the start and to the goal, fading (C2) over
        the other half, so start and goal keep their own elbow and hand; ramp 0 (no weight)
        where the span touches the start or the goal (no room to fade)."""
        t = self._reference_t[mask]
        ramp = min(float(t.min()), float(1.0 - t.max())) / 2.0
        if ramp <= 0.0:
            return 0.0, 0.0, 0.0
        return float(t.min()) - ramp, float(t.max()) + ramp, ramp

    def clearance(self) -> np.ndarray:
        """Least inter-arm link distance (model units) at each reference sample."""
        if self._reference_clearance is None:
            q = self._reference_path
            distances = link_distances(arm_points(self.model, q))[0]
            self._reference_clearance = distances.reshape(len(q), -1).min(axis=1)
        return self._reference_clearance

    def outside(self, limits: np.ndarray, own: slice) -> np.ndarray:
        """Mask (reference samples,) where the arm's joints come within
        :data:`LIMIT_CLEARANCE` of their limits."""
        q = self._reference_path[:, own]
        lo, hi = limits[own, 0] + LIMIT_CLEARANCE, limits[own, 1] - LIMIT_CLEARANCE
        return np.any((q < lo) | (q > hi), axis=1)

    @property
    def goal_transition(self) -> tuple[bool, bool]:
        """Per arm: whether the goal needs the joint-space transition."""
        return tuple(bool(np.any(self.correction[own])) for own in ARMS)

    def fades(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Weights (N,) of the start's and the goal's offsets at conditional times t (N,)."""
        first, last = self.window
        start = 1.0 - smoothstep(t / first)
        goal = smoothstep((t - last) / (1.0 - last))
        return start, goal

    def _end_offsets(self, ends: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Arm-angle offsets, hand bends and hand azimuths (each (2 ends, 2 arms), rad)."""
        actual = np.stack([self._points(self.start), self._points(self.goal)])  # (2, 2, 5, 3)
        wrists = actual[:, :, WRIST]
        circles = elbow_circles(self.arms, wrists)
        directions = strategy_directions(self.arms, circles, self.over)
        elbow_offsets = np.empty((2, 2))
        for i, ((centre, _, axis), u) in enumerate(zip(circles, directions, strict=True)):
            own = unit(perpendicular_part(actual[:, i, ELBOW] - centre, axis), fallback=u)
            elbow_offsets[:, i] = signed_angle(u, own, axis)
        elbows = actual[:, :, ELBOW]
        bends = np.empty((2, 2))
        azimuths = np.empty((2, 2))
        for i in range(2):
            strategy = self._strategy_hand(i, elbows, wrists)
            forearm = unit(wrists[:, i] - elbows[:, i])
            hand = unit(actual[:, i, HAND] - wrists[:, i])
            bends[:, i] = np.arccos(np.clip(dot(hand, forearm), -1.0, 1.0))
            own = unit(perpendicular_part(hand, forearm), fallback=strategy)
            azimuths[:, i] = signed_angle(strategy, own, forearm)
        return elbow_offsets, bends, azimuths

    def _sides(self) -> tuple[float, tuple[float, float]]:
        """The elbows' coincident-centres side (:func:`over_side`) and eq. 23's side for each
        hand, all taken where the wrists come closest (stage 1's first push, or the closest
        approach of the unpushed lines) and kept for the whole motion. Without a push the
        elbows keep eq. 17-18 (side 0): applied to every motion, the case cost 25 plans of the
        random half of the 3000-scenario evaluation suite and saved 12; the crossings, which
        all push, are where it helps."""
        times, wrists = self.wrists.times, self.wrists.points
        if times.size > 2:
            instant = float(times[1])
        else:
            instant, _ = closest_approach(wrists[0, 0], wrists[1, 0], wrists[0, 1], wrists[1, 1])
        w = self.wrists.at(np.array([instant]))
        over = over_side(self.arms, elbow_circles(self.arms, w)) if self.wrists.pushes else 0.0
        e = strategy_elbows(self.arms, w, over)
        hands = tuple(
            float(side_of(w[:, i], self.arms[1 - i].shoulder, e[:, 1 - i], w[:, 1 - i])[0])
            for i in range(2)
        )
        return over, hands  # type: ignore[return-value]

    def _points(self, q: np.ndarray) -> np.ndarray:
        """Characteristic points (2 arms, 5, 3) of one 14-joint configuration."""
        return np.stack(
            [points(arm, q[None, own])[0] for own, arm in zip(ARMS, self.arms, strict=True)]
        )

    def _strategy_hand(self, i: int, elbows: np.ndarray, wrists: np.ndarray) -> np.ndarray:
        j = 1 - i
        return strategy_hand(
            elbows[:, i],
            wrists[:, i],
            self.arms[j].shoulder,
            elbows[:, j],
            wrists[:, j],
            self.sides[i],
        )

    def bump(self, t: np.ndarray, arm: int) -> np.ndarray:
        """Weight (N,) of an arm's joint-limit arm-angle offset at t: 1 on [lo, hi], fading
        over ``ramp`` on each side."""
        return _bump(t, self.offsets.spans[arm])

    def _own_redundancy(self) -> tuple[np.ndarray, np.ndarray]:
        """The start's and the goal's arm angles and hand azimuths about the forearm from the
        own arm's plane normal, each (2 ends, 2 arms), rad."""
        q = np.stack([self.start, self.goal])
        actual = np.stack([self._points(self.start), self._points(self.goal)])
        angles = np.empty((2, 2))
        azimuths = np.empty((2, 2))
        for i, arm in enumerate(self.arms):
            angles[:, i] = arm_angle(arm, q[:, arm_columns(i)])
            elbow, wrist, hand = (actual[:, i, k] for k in (ELBOW, WRIST, HAND))
            forearm = unit(wrist - elbow)
            normal = self._plane_normal(i, elbow, wrist, forearm)
            own = unit(perpendicular_part(unit(hand - wrist), forearm), fallback=normal)
            azimuths[:, i] = signed_angle(normal, own, forearm)
        return angles, azimuths

    def _plane_normal(
        self, i: int, elbow: np.ndarray, wrist: np.ndarray, forearm: np.ndarray
    ) -> np.ndarray:
        """Unit normal (N, 3) of arm i's shoulder-elbow-wrist plane (perpendicular to the
        forearm), or any perpendicular of the forearm where the arm is stretched."""
        shoulder = self.arms[i].shoulder
        normal = np.cross(elbow - shoulder, wrist - shoulder)
        return unit(normal, fallback=perpendiculars(forearm))

    def proximity(self, t: np.ndarray) -> np.ndarray:
        """Weight (N,) in [0, 1] of the strategy in the least-intervention path at times t."""
        return _bump(t, self.offsets.strategy)

    def _least_intervention(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`geometry` of the least-intervention path."""
        wrists = self.wrists.at(t)
        weight = self.proximity(t)
        circles: tuple[Circle, Circle] = elbow_circles(self.arms, wrists)
        directions = strategy_directions(self.arms, circles, self.over)
        elbows = np.empty_like(wrists)
        for i, ((centre, radius, axis), u) in enumerate(zip(circles, directions, strict=True)):
            reference = reference_direction(self.arms[i], axis)
            start, goal = self._own_arm_angles[:, i]
            own = start + t * _wrap(goal - start)
            strategy = signed_angle(reference, u, axis)
            psi = own + weight * _wrap(strategy - own) + self.bump(t, i) * self.offsets.arm_angle[i]
            elbows[:, i] = centre + radius[:, None] * rotate(reference, axis, psi)
        hands = np.empty_like(wrists)
        for i in range(2):
            forearm = unit(wrists[:, i] - elbows[:, i])
            normal = self._plane_normal(i, elbows[:, i], wrists[:, i], forearm)
            strategy = self._strategy_hand(i, elbows, wrists)
            start, goal = self._own_azimuths[:, i]
            own = start + t * _wrap(goal - start)
            towards = signed_angle(normal, strategy, forearm)
            azimuth = own + weight * _wrap(towards - own) + self.bump(t, i) * self.offsets.hand[i]
            own_bend = self._bends[0, i] + t * (self._bends[1, i] - self._bends[0, i])
            bend = own_bend + weight * (HAND_BEND - own_bend)
            away = rotate(normal, forearm, azimuth)
            hands[:, i] = np.cos(bend)[:, None] * forearm + np.sin(bend)[:, None] * away
        return wrists, elbows, hands

    def geometry(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Wrists, elbows and unit hand directions, each (N, 2, 3), at conditional times t:
        :meth:`planned_geometry` with each elbow turned about its shoulder-wrist axis by its
        joint-limit correction (the hands stay), then each hand turned about its forearm by its
        joint-limit azimuth correction."""
        wrists, elbows, hands = self.planned_geometry(t)
        for i, correction in enumerate(self.offsets.limits):
            if correction is None:
                continue
            shoulder = self.arms[i].shoulder
            axis = unit(wrists[:, i] - shoulder)
            turn = np.interp(t, CORRECTION_GRID, correction.elbow)
            elbows[:, i] = shoulder + rotate(elbows[:, i] - shoulder, axis, turn)
            if correction.carried:
                hands[:, i] = rotate(hands[:, i], axis, turn)
            if correction.hand is not None:
                forearm = unit(wrists[:, i] - elbows[:, i])
                azimuth = np.interp(t, CORRECTION_GRID, correction.hand)
                hands[:, i] = rotate(hands[:, i], forearm, azimuth)
        return wrists, elbows, hands

    def planned_geometry(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Wrists, elbows and unit hand directions, each (N, 2, 3), at conditional times t,
        before the joint-limit corrections."""
        if self.least_intervention:
            return self._least_intervention(t)
        wrists = self.wrists.at(t)
        fade_start, fade_goal = self.fades(t)
        circles: tuple[Circle, Circle] = elbow_circles(self.arms, wrists)
        directions = strategy_directions(self.arms, circles, self.over)
        elbows = np.empty_like(wrists)
        for i, ((centre, radius, axis), u) in enumerate(zip(circles, directions, strict=True)):
            offset = (
                fade_start * self._elbow_offsets[0, i]
                + fade_goal * self._elbow_offsets[1, i]
                + self.bump(t, i) * self.offsets.arm_angle[i]
            )
            elbows[:, i] = centre + radius[:, None] * rotate(u, axis, offset)
        hands = np.empty_like(wrists)
        for i in range(2):
            strategy = self._strategy_hand(i, elbows, wrists)
            forearm = unit(wrists[:, i] - elbows[:, i])
            azimuth = (
                fade_start * self._azimuths[0, i]
                + fade_goal * self._azimuths[1, i]
                + self.bump(t, i) * self.offsets.hand[i]
            )
            bend = (
                HAND_BEND
                + fade_start * (self._bends[0, i] - HAND_BEND)
                + fade_goal * (self._bends[1, i] - HAND_BEND)
            )
            away = rotate(strategy, forearm, azimuth)
            hands[:, i] = np.cos(bend)[:, None] * forearm + np.sin(bend)[:, None] * away
        return wrists, elbows, hands

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Joint values (N, 14) rad and the geometry (wrists, elbows, hands) at times t (N,).

        Joint angles are made continuous by taking, for each sample, the value nearest to the
        reference path's at the nearest reference sample: the result does not depend on how
        ``t`` is sampled.
        """
        wrists, elbows, hands = self.geometry(t)
        raw = self._ik(t, wrists, elbows, hands)
        nearest = np.abs(t[:, None] - self._reference_t[None, :]).argmin(axis=1)
        reference = self._reference_q[nearest]
        q = reference + np.angle(np.exp(1j * (raw - reference)))
        if np.any(self.correction):
            q += self.fades(t)[1][:, None] * self.correction
        return q, wrists, elbows, hands

    def _raw_joints(self, t: np.ndarray) -> np.ndarray:
        """Joint values (N, 14) by IK, first joints of each pair in (-pi, pi]."""
        return self._ik(t, *self.geometry(t))

    def _ik(
        self, t: np.ndarray, wrists: np.ndarray, elbows: np.ndarray, hands: np.ndarray
    ) -> np.ndarray:
        q = np.empty((t.shape[0], JOINT_COUNT))
        for i, arm in enumerate(self.arms):
            own = arm_columns(i)
            joint7 = self.start[own][-1] + (self.goal[own][-1] - self.start[own][-1]) * t
            q[:, own] = solve(
                arm,
                elbows[:, i],
                wrists[:, i],
                hands[:, i],
                joint7,
                self.branches[i],
                self.start[own],
            )
        return q


# --- repairs: functions from a path to a new one ---------------------------------------------


def toward_strategy(path: ArmPath, safety: float) -> ArmPath:
    """The least-intervention path turned towards the strategy over the span where its links
    come within :data:`PROXIMITY_FAR` times ``safety`` (model units); unchanged elsewhere."""
    close = path.clearance() < PROXIMITY_FAR * safety
    if not close.any():
        return path
    return path.with_offsets(replace(path.offsets, strategy=path.span(close)))


def respect_limits(path: ArmPath, limits: np.ndarray, safety: float | None = None) -> ArmPath:
    """Turn an elbow about its shoulder-wrist axis, and its hand about the forearm, where the
    path leaves a joint's limits, in closed form (:mod:`~.arm_angle_limits`).

    On each arm whose joints come within :data:`LIMIT_CLEARANCE` of ``limits`` (shape (14, 2),
    rad) on the reference path, the feasible arm angles of every reference sample are found in
    closed form for that sample's wrist, hand direction and joint 7 (limits
    :data:`LIMIT_CLEARANCE` inside, no closer than the start and the goal themselves; the
    hand-forearm angle limit too; joints 4 and 7, which no arm angle moves, are not asked:
    :func:`turnable_limits`). The other arm does not change. In order of preference:

    1. the uniform corrections (:func:`uniform_corrections`): over the violating span
       (:meth:`ArmPath.span`, C2 ramps), an arm-angle offset with the hand kept, then a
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
    units), one whose reference path brings the links closer than both :data:`CLEARANCE_MARGIN`
    times it and the uncorrected path does is passed over for the next choice with another
    elbow offset (:data:`ELBOW_CHOICE_STEP` apart, at most :data:`LIMIT_CHOICES` tried); if
    every one does, the one that keeps the links farthest apart is taken."""
    problem = limit_problem(path, i, limits[arm_columns(i)])
    floor = -np.inf
    if safety is not None:
        floor = min(safety * CLEARANCE_MARGIN, float(path.clearance().min()))
    best: tuple[float, ArmPath] | None = None
    for correction in problem.uniform_choices():
        found = _corrected(path, i, limits, correction)
        if found is None:
            continue
        least = float(found.clearance().min())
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
    corrections = list(path.offsets.limits)
    corrections[i] = correction
    candidate = path.with_offsets(replace(path.offsets, limits=tuple(corrections)))  # type: ignore[arg-type]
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
        weight = _bump(self.t, self.span)
        found = []
        for carried in (False, True):
            free = self.kept.copy()
            free[HAND_FRAME_JOINTS if carried else ROLL_JOINT] = [-np.inf, np.inf]
            least_cosine = -np.inf if carried else self.least_cosine
            feasible = feasible_arm_angles(self.joints, free, least_cosine)
            offsets, excursion = uniform_corrections(
                self.joints,
                feasible,
                self.planned,
                weight,
                self.roll,
                self.kept[ROLL_JOINT],
                carried,
            )
            buckets = np.round(offsets[:, 0] / ELBOW_CHOICE_STEP)
            _, first = np.unique(buckets, return_index=True)
            found += [(float(excursion[k]), carried, *offsets[k]) for k in np.sort(first)]
        grid_weight = _bump(CORRECTION_GRID, self.span)
        for _, carried, elbow, hand in sorted(found, key=lambda choice: choice[0])[:LIMIT_CHOICES]:
            yield LimitCorrection(elbow * grid_weight, hand * grid_weight, carried)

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
    direction and joint 7; the limits :data:`LIMIT_CLEARANCE` inside but no closer than the
    start and the goal; the hand-forearm angle limit where the arm has one."""
    arm = path.arms[i]
    own = arm_columns(i)
    t = path._reference_t
    wrists, elbows, hands = path.geometry(t)
    joint7 = path.start[own][-1] + (path.goal[own][-1] - path.start[own][-1]) * t
    joints = arm_angle_joints(arm, wrists[:, i], hands[:, i], joint7, path.branches[i])
    ends = np.stack([path.start[own], path.goal[own]])
    kept = np.stack(
        [
            np.minimum(limits[:, 0] + LIMIT_CLEARANCE, ends.min(axis=0)),
            np.maximum(limits[:, 1] - LIMIT_CLEARANCE, ends.max(axis=0)),
        ],
        axis=1,
    )
    least_cosine = -np.inf
    if arm.min_hand_forearm_angle is not None:
        forearm = unit(wrists[[0, -1], i] - elbows[[0, -1], i])
        end_cosines = dot(forearm, hands[[0, -1], i])
        least_cosine = min(-np.cos(arm.min_hand_forearm_angle + LIMIT_CLEARANCE), *end_cosines)
    centre, _, axis = elbow_circle(arm, wrists[:, i])
    planned = np.unwrap(signed_angle(reference_direction(arm, axis), elbows[:, i] - centre, axis))
    q = path._reference_path[:, own]
    violating = np.any((q < kept[:, 0]) | (q > kept[:, 1]), axis=1)
    span = path.span(violating) if violating.any() else NO_SPAN
    roll = q[:, ROLL_JOINT].copy()
    return LimitProblem(joints, kept, float(least_cosine), planned, roll, t, span)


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
    offsets = np.arange(-np.pi, np.pi, OFFSET_STEP)
    offsets = offsets - offsets[np.argmin(np.abs(offsets))]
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
    change = np.unwrap(_wrap(q[..., ROLL_JOINT] - q0[..., ROLL_JOINT]), axis=0)
    joint5 = roll[:, None] + change
    moved = weight > 0.0
    lo, hi = float(roll_limits[0]), float(roll_limits[1])
    fixed = np.all((joint5[~moved] >= lo) & (joint5[~moved] <= hi), axis=0)
    least = np.max((lo - joint5[moved]) / weight[moved, None], axis=0)
    most = np.min((hi - joint5[moved]) / weight[moved, None], axis=0)
    fits = steady & fixed & (least <= most)
    if not fits.any():
        return none
    inner_least = np.max((lo + ROLL_MARGIN - joint5[moved]) / weight[moved, None], axis=0)
    inner_most = np.min((hi - ROLL_MARGIN - joint5[moved]) / weight[moved, None], axis=0)
    roomy = inner_least <= inner_most
    nearest = np.where(
        roomy, np.minimum(np.maximum(0.0, inner_least), inner_most), 0.5 * (least + most)
    )
    rounded = np.copysign(np.ceil(np.abs(nearest) / OFFSET_STEP - ROUNDING) * OFFSET_STEP, nearest)
    azimuth = np.where((least <= rounded) & (rounded <= most), rounded, nearest)
    others_moved = np.abs(_wrap(q[..., others] - q0[..., others])).max(axis=0).sum(axis=1)
    roll_moved = np.abs(change + weight[:, None] * azimuth[None, :]).max(axis=0)
    excursion = others_moved + roll_moved
    order = np.flatnonzero(fits)[np.argsort(excursion[fits], kind="stable")]
    return np.stack([offsets[good][order], azimuth[order]], axis=1), excursion[order]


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
    offsets = np.arange(-np.pi, np.pi, OFFSET_STEP)
    offsets = offsets - offsets[np.argmin(np.abs(offsets))]
    zero = int(np.argmin(np.abs(offsets)))
    psi = planned[:, None] + offsets[None, :]
    allowed = feasible.contains(psi)
    q = joints.joints(psi)
    n, m = psi.shape
    cost = np.full(m, np.inf)
    cost[zero] = 0.0
    came_from = np.zeros((n, m), dtype=int)
    for k in range(1, n):
        best = np.full(m, np.inf)
        for shift in _offset_shifts(float(planned[k] - planned[k - 1])):
            source = np.arange(m) - shift
            valid = (source >= 0) & (source < m)
            src = np.clip(source, 0, m - 1)
            steady = np.all(np.abs(q[k] - q[k - 1, src]) <= JOINT_SWING, axis=1)
            total = cost[src] + abs(shift) * OFFSET_STEP
            total = np.where(valid & steady & allowed[k], total, np.inf)
            better = total < best
            best = np.where(better, total, best)
            came_from[k] = np.where(better, src, came_from[k])
        cost = best + np.abs(offsets)
        if not np.isfinite(cost).any():
            return None
    if not np.isfinite(cost[zero]):
        return None
    index = np.empty(n, dtype=int)
    index[-1] = zero
    for k in range(n - 1, 0, -1):
        index[k - 1] = came_from[k, index[k]]
    chosen = planned + offsets[index]
    return _clipped_to_intervals(joints, feasible, planned, chosen)


def _offset_shifts(planned_step: float) -> range:
    """Grid steps by which the offset may change between two samples whose planned arm
    angles differ by ``planned_step`` rad: from keeping the offset (the arm angle follows the
    planned one) to keeping the arm angle (the offset takes up the planned step), widened by
    :data:`OFFSET_REACH` on each side."""
    lo = int(np.floor(min(0.0, -planned_step) / OFFSET_STEP)) - OFFSET_REACH
    hi = int(np.ceil(max(0.0, -planned_step) / OFFSET_STEP)) + OFFSET_REACH
    return range(lo, hi + 1)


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
    """A correction (rad) at :data:`CORRECTION_GRID` smoothed so that the time law can follow
    it and at least as large: its positive and negative parts are each dilated (running
    maximum over twice the half-width) and averaged over the half-width, twice; the
    half-width is :data:`CORRECTION_SMOOTHING`, shrinking to zero at the ends so that the
    correction still vanishes at the start and the goal."""
    step = float(CORRECTION_GRID[1] - CORRECTION_GRID[0])
    reach = np.minimum(CORRECTION_SMOOTHING, np.minimum(CORRECTION_GRID, 1.0 - CORRECTION_GRID) / 2)
    width = np.floor(reach / step + 1e-9).astype(int)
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


def keep_clear(path: ArmPath, safety: float, limits: np.ndarray) -> ArmPath:
    """Turn a hand, then an elbow, off its rule where the arms come too close.

    Where the least link distance on the reference path drops below ``safety`` times
    :data:`CLEARANCE_MARGIN`, each arm in turn (on top of its joint-limit corrections)
    tries the hand azimuth offsets, then the arm-angle offsets, of :data:`ARM_ANGLE_STEPS`
    over :meth:`ArmPath.span` of the close samples, and keeps the first that clears the whole
    reference path without adding joint-limit violations. The stage-1 wrists are not moved.
    The reference path is only sampled: the verification of the timed trajectory stays the
    judge.
    """
    target = safety * CLEARANCE_MARGIN
    every = slice(0, JOINT_COUNT)
    for i in range(2):
        if path.stepped(i):
            continue
        close = path.clearance() < target
        span = path.span(close) if close.any() else NO_SPAN
        if span[2] <= 0.0:
            continue
        allowed = int(path.outside(limits, every).sum())

        def accept(q: np.ndarray, allowed: int = allowed) -> np.ndarray:
            within = _outside_counts(q, limits, every) <= allowed
            clear = np.zeros(len(q), dtype=bool)
            if within.any():
                clear[within] = np.all(_clearances(path.model, q[within]) >= target, axis=1)
            return within & clear

        found = _search(path, i, span, accept, ("hand", "arm_angle"))
        if found is not None:
            return found
    return path


def _search(
    path: ArmPath,
    i: int,
    span: Span,
    accept: Callable[[np.ndarray], np.ndarray],
    kinds: tuple[str, ...],
) -> ArmPath | None:
    """The first path, trying :data:`ARM_ANGLE_STEPS` on arm i's offsets of each of ``kinds``
    in turn over ``span``, that ``accept`` takes and that keeps the goal's joint-space
    transition as it was; None if there is none. The steps are tried
    :data:`SEARCH_BATCH` at a time in one evaluation (:func:`_trial_paths`); ``accept`` takes
    the trials' reference paths (K, samples, 14) rad and returns (K,) bool."""
    own = arm_columns(i)
    transition = path.correction[own]
    for kind in kinds:
        for first in range(0, len(ARM_ANGLE_STEPS), SEARCH_BATCH):
            steps = np.array(ARM_ANGLE_STEPS[first : first + SEARCH_BATCH])
            q, corrections = _trial_paths(path, kind, i, steps, span)
            kept = np.all(corrections[:, own] == transition, axis=1)
            taken = np.zeros(len(steps), dtype=bool)
            if kept.any():
                taken[kept] = accept(q[kept])
            if taken.any():
                step = float(steps[int(np.flatnonzero(taken)[0])])
                return path.with_offsets(path.offsets.offset(kind, i, step, span))
    return None


def _trial_paths(
    path: ArmPath, kind: str, i: int, steps: np.ndarray, span: Span
) -> tuple[np.ndarray, np.ndarray]:
    """The reference paths and goal corrections that :meth:`ArmPath.with_offsets` would give
    for each of arm i's ``kind`` offsets ``steps`` (K,) rad over ``span``, in one evaluation
    of all K paths' samples.

    Returns:
        joint values (K, reference samples, 14) rad and goal corrections (K, 14) rad.
    """
    t = path._reference_t
    k, n = len(steps), len(t)
    trial = copy.copy(path)
    trial.offsets = path.offsets.offset(kind, i, np.repeat(steps, n), span)  # type: ignore[arg-type]
    tiled = np.tile(t, k)
    raw = trial._raw_joints(tiled).reshape(k, n, JOINT_COUNT)
    start = np.broadcast_to(path.start, (k, 1, JOINT_COUNT))
    reference = np.unwrap(np.concatenate([start, raw], axis=1), axis=1)[:, 1:]
    corrections = path.goal - reference[:, -1]
    corrections[np.abs(corrections) < CORRECTION_THRESHOLD] = 0.0
    q = reference + np.angle(np.exp(1j * (raw - reference)))
    q += path.fades(t)[1][None, :, None] * corrections[:, None, :]
    return q, corrections


def _outside_counts(q: np.ndarray, limits: np.ndarray, own: slice) -> np.ndarray:
    """Per trial path (K, samples, 14) rad: the samples where a joint of ``own`` comes within
    :data:`LIMIT_CLEARANCE` of ``limits`` (14, 2) rad; shape (K,)."""
    lo, hi = limits[own, 0] + LIMIT_CLEARANCE, limits[own, 1] - LIMIT_CLEARANCE
    part = q[..., own]
    return np.any((part < lo) | (part > hi), axis=2).sum(axis=1)


def _clearances(model: RobotModel, q: np.ndarray) -> np.ndarray:
    """Least inter-arm link distance (model units) at each sample of trial paths
    (K, samples, 14) rad: shape (K, samples)."""
    k, n = q.shape[:2]
    distances = link_distances(arm_points(model, q.reshape(k * n, JOINT_COUNT)))[0]
    return distances.reshape(k * n, -1).min(axis=1).reshape(k, n)
