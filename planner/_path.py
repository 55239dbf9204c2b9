"""The geometric path of both arms: the three stages plus the transitions to start and goal.

``q(t)`` for the paper's conditional time ``t`` in [0, 1], one kind of path per class:

:class:`StrategyPath` (the ``paper_strategy`` candidate):

* wrists on the polygon of stage 1;
* elbows at the strategy's point of their circle (stage 2, with its coincident-centres
  case, when stage 1 pushes, on the side :func:`~._elbows.over_side` takes there), turned
  about the shoulder-wrist axis by an arm-angle offset that fades out from the start's own
  offset at ``t = 0`` to zero at the first intermediate point, and in from zero at the last
  intermediate point to the goal's offset at ``t = 1`` (with no push, both windows meet
  at ``t = 1/2``);
* hands along the strategy's direction (stage 3), with the start's and the goal's bend from the
  forearm and azimuth about it faded out and in over the same windows; the bend never drops
  below the 90 deg hand-forearm angle because it is a convex mix of angles that respect it
  (the strategy's is kept :data:`HAND_BEND` 1 deg inside the limit).

:class:`OwnRedundancyPath` (least intervention, the ``paper`` candidate): the wrists are the
same, but the elbows and hands follow the arms' own start-to-goal redundancy: each elbow's arm
angle (measured from the IK's reference direction) and each hand's bend from the forearm and
azimuth about it (measured from the normal of the own arm's plane) are interpolated linearly in
``t`` from the start's to the goal's, and turned towards the strategy's elbow and hand by the
*proximity weight*: 1 over ``offsets.strategy``, the span of ``t`` where the links of that
own-redundancy path come close (:func:`~._clearance_repair.toward_strategy`), fading (C2) to 0
outside it, as the repairs' offsets do (see :meth:`ArmPath.span`). Where the arms never come
that close the motion never visits the strategy's posture.

Both kinds:

* joint 7 (the roll of the hand, which moves no link) linear from start to goal;
* joints by closed-form IK in the start's branches; when the goal lies in another branch (or
  a joint turns a full revolution), the remaining joint difference is added with the same fade
  over the goal window: a joint-space transition, reported as such.

Fades use the C2 quintic smoothstep, so ``q(t)`` is smooth inside each stage-1 segment. A path
is a :class:`~._path_basis.Basis` (what no repair changes) and its :class:`~._offsets.Offsets`
(what the repairs change). The repairs, functions from a path to a new one, are their own
modules: :mod:`~._limit_repair` and :mod:`~._clearance_repair`.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ._geometry import (
    ZERO_LENGTH,
    norm,
    perpendicular_part,
    perpendiculars,
    rotate,
    signed_angle,
    unit,
    wrap,
)
from ._inverse_kinematics import (
    arm_angle,
    solve,
    unwrap_towards,
)
from ._kinematics import ELBOW, HAND, WRIST
from ._layout import ARMS, JOINT_COUNT, arm_columns
from ._model import ArmModel, RobotModel
from ._offsets import (
    CORRECTION_GRID,
    NO_OFFSETS,
    LimitCorrection,
    OffsetKind,
    Offsets,
    Span,
    Turns,
    bump,
)
from ._path_basis import Basis, Frame, basis, end_points
from ._verification import arm_points, link_distances
from ._wrists import WristPath

HALF_PI = np.pi / 2
HAND_BEND = HALF_PI - np.radians(1.0)
"""Bend (rad) of the hand from the forearm direction that the path gives the strategy's hand:
the paper's 90 deg is the limit itself, so the path keeps 1 deg inside it (hand-forearm angle
91 deg), and interpolation cannot cross it."""
LIMIT_CLEARANCE = 0.01
"""Distance (rad) from a joint limit that the reference path must keep, so that the time law's
interpolation between reference samples cannot cross the limit."""
CORRECTION_THRESHOLD = 1e-9
"""Joint difference (rad) at the goal below which no joint-space transition is needed."""


@dataclass(frozen=True)
class Reference:
    """The samples along which a path's joint angles are made continuous and the repairs look.

    Attributes:
        t: conditional times, :data:`~._path_basis.REFERENCE_SAMPLES` per stage-1 segment and 1,
            shape (N,).
        q: the path's joint values there, shape (N, 14), rad.
    """

    t: np.ndarray
    q: np.ndarray


class ArmPath(ABC):
    """Both arms' geometric path ``q(t)``, an immutable value; see the module docstring.

    Nothing changes a path once it is made: the repairs return new paths, made by
    :meth:`with_offsets`, which share the :class:`Basis`. A kind of path says where its
    elbows and hands go before the joint-limit corrections (:meth:`planned_geometry`).

    Args:
        basis: what the offsets do not change.
        offsets: the repairs' offsets and the strategy's span.

    Attributes:
        reference: the path at its reference samples (read-only arrays).
        correction: the goal's joint-space transition, shape (14,), rad (0: none).
    """

    def __init__(self, basis: Basis, offsets: Offsets = NO_OFFSETS) -> None:
        self.basis = basis
        self.offsets = offsets
        t = basis.reference_t
        geometry = self._geometry(t, Turns.of(offsets, t), basis.reference_frame)
        raw = self._ik(t, *geometry)
        self._unwrapped = unwrap_towards(raw, basis.start)
        self.correction = _goal_correction(basis.goal, self._unwrapped[-1])
        q = self._continuous(t, raw)
        for array in (self._unwrapped, self.correction, q, *geometry):
            array.flags.writeable = False
        self.reference = Reference(t, q)
        self._reference_geometry = geometry

    def with_offsets(self, offsets: Offsets) -> ArmPath:
        """The same kind of path on the same basis with other offsets (a new path)."""
        return type(self)(self.basis, offsets)

    @property
    def model(self) -> RobotModel:
        return self.basis.model

    @property
    def arms(self) -> tuple[ArmModel, ArmModel]:
        return self.basis.model.arms

    @property
    def start(self) -> np.ndarray:
        return self.basis.start

    @property
    def goal(self) -> np.ndarray:
        return self.basis.goal

    @property
    def wrists(self) -> WristPath:
        return self.basis.wrists

    @property
    def over(self) -> float:
        return self.basis.over

    @property
    def arm_angle_adjusted(self) -> tuple[bool, bool]:
        """Per arm: whether a repair turned the elbow or the hand off its rule."""
        moved = [self.stepped(i) or self.offsets.limits[i] is not None for i in range(2)]
        return moved[0], moved[1]

    @property
    def goal_transition(self) -> tuple[bool, bool]:
        """Per arm: whether the goal needs the joint-space transition."""
        first, second = (bool(np.any(self.correction[own])) for own in ARMS)
        return first, second

    def stepped(self, i: int) -> bool:
        """Whether arm i has an arm-angle or hand offset over its span."""
        return self.offsets.arm_angle[i] != 0.0 or self.offsets.hand[i] != 0.0

    def span(self, mask: np.ndarray) -> Span:
        """The span (lo, hi, ramp) of the reference samples in ``mask``: full weight over their
        span of t widened by half its distance to the start and to the goal, fading (C2) over
        the other half, so start and goal keep their own elbow and hand; ramp 0 (no weight)
        where the span touches the start or the goal (no room to fade)."""
        t = self.reference.t[mask]
        ramp = min(float(t.min()), float(1.0 - t.max())) / 2.0
        if ramp <= 0.0:
            return 0.0, 0.0, 0.0
        return float(t.min()) - ramp, float(t.max()) + ramp, ramp

    @cached_property
    def clearance(self) -> np.ndarray:
        """Least inter-arm link distance (model units) at each reference sample."""
        q = self.reference.q
        distances = link_distances(arm_points(self.model, q))[0]
        least = distances.reshape(len(q), -1).min(axis=1)
        least.flags.writeable = False
        return least

    def outside(self, limits: np.ndarray, own: slice) -> np.ndarray:
        """Mask (reference samples,) where the joints ``own`` come within
        :data:`LIMIT_CLEARANCE` of their ``limits`` (14, 2) rad."""
        return outside_counts(self.reference.q[None], limits, own, per_sample=True)[0]

    def geometry(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Wrists, elbows and unit hand directions, each (N, 2, 3), at conditional times t:
        :meth:`planned_geometry` with each elbow turned about its shoulder-wrist axis by its
        joint-limit correction (the hands stay), then each hand turned about its forearm by its
        joint-limit azimuth correction."""
        return self._geometry(t, Turns.of(self.offsets, t))

    @property
    def reference_geometry(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`geometry` at the reference samples (read-only arrays, each (N, 2, 3))."""
        return self._reference_geometry

    def _geometry(
        self, t: np.ndarray, turns: Turns, frame: Frame | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`geometry` with the offsets' ``turns`` at t (and the basis's ``frame`` there,
        when known)."""
        wrists, elbows, hands = self.planned_geometry(t, turns, frame)
        for i, correction in enumerate(self.offsets.limits):
            if correction is not None:
                elbows[:, i], hands[:, i] = _limit_turn(
                    self.arms[i], t, correction, wrists[:, i], elbows[:, i], hands[:, i]
                )
        return wrists, elbows, hands

    @abstractmethod
    def planned_geometry(
        self, t: np.ndarray, turns: Turns, frame: Frame | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Wrists, elbows and unit hand directions, each (N, 2, 3), at conditional times t,
        with the offsets' ``turns`` there but before the joint-limit corrections; ``frame``:
        the basis's :meth:`~._path_basis.Basis.frame` at t, if known (else found)."""

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Joint values (N, 14) rad and the geometry (wrists, elbows, hands) at times t (N,).

        Joint angles are made continuous by taking, for each sample, the value nearest to the
        reference path's at the nearest reference sample: the result does not depend on how
        ``t`` is sampled.
        """
        wrists, elbows, hands = self.geometry(t)
        return self._continuous(t, self._ik(t, wrists, elbows, hands)), wrists, elbows, hands

    def _continuous(self, t: np.ndarray, raw: np.ndarray) -> np.ndarray:
        """The joint values (N, 14) rad of :meth:`evaluate` from the IK's ``raw`` ones at t."""
        nearest = np.abs(t[:, None] - self.basis.reference_t[None, :]).argmin(axis=1)
        reference = self._unwrapped[nearest]
        q = reference + np.angle(np.exp(1j * (raw - reference)))
        if np.any(self.correction):
            q += self.basis.fades(t)[1][:, None] * self.correction
        return q

    def trials(
        self, kind: OffsetKind, i: int, steps: np.ndarray, span: Span
    ) -> tuple[np.ndarray, np.ndarray]:
        """The reference paths and goal corrections that :meth:`with_offsets` would give for
        each of arm i's ``kind`` offsets ``steps`` (K,) rad over ``span``, in one evaluation of
        all K paths' samples.

        Returns:
            joint values (K, reference samples, 14) rad and goal corrections (K, 14) rad.
        """
        t = self.basis.reference_t
        k, n = len(steps), len(t)
        tiled = np.tile(t, k)
        turns = Turns.of(self.offsets.offset(kind, i, 0.0, span), tiled)
        turns = turns.with_turn(kind, i, bump(tiled, span) * np.repeat(steps, n))
        frame = self.basis.reference_frame.tiled(k)
        raw = self._ik(tiled, *self._geometry(tiled, turns, frame)).reshape(k, n, JOINT_COUNT)
        start = np.broadcast_to(self.start, (k, 1, JOINT_COUNT))
        reference = np.unwrap(np.concatenate([start, raw], axis=1), axis=1)[:, 1:]
        corrections = _goal_correction(self.goal, reference[:, -1])
        q = reference + np.angle(np.exp(1j * (raw - reference)))
        q += self.basis.fades(t)[1][None, :, None] * corrections[:, None, :]
        return q, corrections

    def _ik(
        self, t: np.ndarray, wrists: np.ndarray, elbows: np.ndarray, hands: np.ndarray
    ) -> np.ndarray:
        """Joint values (N, 14) rad of the geometry at times t in the start's branches."""
        q = np.empty((t.shape[0], JOINT_COUNT))
        start, goal = self.start, self.goal
        for i, arm in enumerate(self.arms):
            own = arm_columns(i)
            joint7 = start[own][-1] + (goal[own][-1] - start[own][-1]) * t
            q[:, own] = solve(
                arm,
                elbows[:, i],
                wrists[:, i],
                hands[:, i],
                joint7,
                self.basis.branches[i],
                start[own],
            )
        return q


def _goal_correction(goal: np.ndarray, reached: np.ndarray) -> np.ndarray:
    """The joint-space transition (..., 14) rad from the joints ``reached`` (..., 14) at the
    goal to ``goal`` (14,): their difference, zero below :data:`CORRECTION_THRESHOLD`."""
    correction = goal - reached
    correction[np.abs(correction) < CORRECTION_THRESHOLD] = 0.0
    return correction


def _limit_turn(
    arm: ArmModel,
    t: np.ndarray,
    correction: LimitCorrection,
    wrists: np.ndarray,
    elbows: np.ndarray,
    hands: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """One arm's elbows and hand directions (each (N, 3)) at times t (N,) turned by its
    joint-limit ``correction``: the elbows about the shoulder-wrist axis (the hands with them
    where carried), then the hands about the forearm."""
    shoulder = arm.shoulder
    axis = unit(wrists - shoulder)
    turn = np.interp(t, CORRECTION_GRID, correction.elbow)
    elbows = shoulder + rotate(elbows - shoulder, axis, turn)
    if correction.carried:
        hands = rotate(hands, axis, turn)
    if correction.hand is not None:
        forearm = unit(wrists - elbows)
        azimuth = np.interp(t, CORRECTION_GRID, correction.hand)
        hands = rotate(hands, forearm, azimuth)
    return elbows, hands


def outside_counts(
    q: np.ndarray, limits: np.ndarray, own: slice, per_sample: bool = False
) -> np.ndarray:
    """Per path of ``q`` (K, samples, 14) rad: the samples where a joint of ``own`` comes
    within :data:`LIMIT_CLEARANCE` of ``limits`` (14, 2) rad; shape (K,), or with
    ``per_sample`` the mask (K, samples)."""
    lo, hi = limits[own, 0] + LIMIT_CLEARANCE, limits[own, 1] - LIMIT_CLEARANCE
    part = q[..., own]
    mask = np.any((part < lo) | (part > hi), axis=2)
    return mask if per_sample else mask.sum(axis=1)


class StrategyPath(ArmPath):
    """The paper's strategy: elbows and hands at the strategy's, the ends' own offsets faded
    out and in over the first and the last segment."""

    def planned_geometry(
        self, t: np.ndarray, turns: Turns, frame: Frame | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        basis = self.basis
        frame = basis.frame(t) if frame is None else frame
        wrists, circles, directions = frame.wrists, frame.circles, frame.directions
        fade_start, fade_goal = frame.fades
        elbows = np.empty_like(wrists)
        for i, ((centre, radius, axis), u) in enumerate(zip(circles, directions, strict=True)):
            offset = (
                fade_start * basis.elbow_offsets[0, i]
                + fade_goal * basis.elbow_offsets[1, i]
                + turns.arm_angle[i]
            )
            elbows[:, i] = centre + radius[:, None] * rotate(u, axis, offset)
        hands = np.empty_like(wrists)
        for i in range(2):
            strategy = basis.strategy_hand(i, elbows, wrists)
            forearm = unit(wrists[:, i] - elbows[:, i])
            azimuth = (
                fade_start * basis.azimuths[0, i] + fade_goal * basis.azimuths[1, i] + turns.hand[i]
            )
            bend = (
                HAND_BEND
                + fade_start * (basis.bends[0, i] - HAND_BEND)
                + fade_goal * (basis.bends[1, i] - HAND_BEND)
            )
            away = rotate(strategy, forearm, azimuth)
            hands[:, i] = np.cos(bend)[:, None] * forearm + np.sin(bend)[:, None] * away
        return wrists, elbows, hands


@dataclass(frozen=True)
class OwnRedundancy:
    """The start's and the goal's arm angles (from the IK's reference direction) and hand
    azimuths about the forearm (from the own arm's plane normal), each (2 ends, 2 arms), rad."""

    arm_angles: np.ndarray
    azimuths: np.ndarray


def own_redundancy(basis: Basis) -> OwnRedundancy:
    """The :class:`OwnRedundancy` of the basis's start and goal."""
    q = np.stack([basis.start, basis.goal])
    actual = np.stack([end_points(basis.model, basis.start), end_points(basis.model, basis.goal)])
    angles = np.empty((2, 2))
    azimuths = np.empty((2, 2))
    for i, arm in enumerate(basis.arms):
        angles[:, i] = arm_angle(arm, q[:, arm_columns(i)])
        elbow, wrist, hand = (actual[:, i, k] for k in (ELBOW, WRIST, HAND))
        forearm = unit(wrist - elbow)
        normal = _plane_normal(arm, elbow, wrist, forearm)
        own = unit(perpendicular_part(unit(hand - wrist), forearm), fallback=normal)
        azimuths[:, i] = signed_angle(normal, own, forearm)
    return OwnRedundancy(angles, azimuths)


def _plane_normal(
    arm: ArmModel, elbow: np.ndarray, wrist: np.ndarray, forearm: np.ndarray
) -> np.ndarray:
    """Unit normal (N, 3) of the arm's shoulder-elbow-wrist plane (perpendicular to the
    forearm), or any perpendicular of the forearm where the arm is stretched."""
    shoulder = arm.shoulder
    normal = np.cross(elbow - shoulder, wrist - shoulder)
    if np.all(norm(normal) > ZERO_LENGTH):  # no fallback taken: found only where needed
        return unit(normal)
    return unit(normal, fallback=perpendiculars(forearm))


class OwnRedundancyPath(ArmPath):
    """Least intervention: the arms' own redundancy, linear from start to goal, turned towards
    the strategy over ``offsets.strategy`` (the proximity weight)."""

    def __init__(
        self, basis: Basis, offsets: Offsets = NO_OFFSETS, own: OwnRedundancy | None = None
    ) -> None:
        self.own = own_redundancy(basis) if own is None else own
        super().__init__(basis, offsets)

    def with_offsets(self, offsets: Offsets) -> OwnRedundancyPath:
        return OwnRedundancyPath(self.basis, offsets, self.own)

    def proximity(self, t: np.ndarray) -> np.ndarray:
        """Weight (N,) in [0, 1] of the strategy in the path at times t."""
        return bump(t, self.offsets.strategy)

    def planned_geometry(
        self, t: np.ndarray, turns: Turns, frame: Frame | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        frame = self.basis.frame(t) if frame is None else frame
        wrists = frame.wrists
        weight = self.proximity(t)
        elbows = self._elbows(t, frame, weight, turns)
        return wrists, elbows, self._hands(t, wrists, elbows, weight, turns)

    def _elbows(self, t: np.ndarray, frame: Frame, weight: np.ndarray, turns: Turns) -> np.ndarray:
        """Elbows (N, 2, 3): the own arm angle turned by ``weight`` (N,) towards the
        strategy's, plus the offsets' turn (``frame``: the basis's at t)."""
        elbows = np.empty_like(frame.wrists)
        references = frame.references(self.arms)
        for i, ((centre, radius, axis), (reference, strategy)) in enumerate(
            zip(frame.circles, references, strict=True)
        ):
            start, goal = self.own.arm_angles[:, i]
            own = start + t * wrap(goal - start)
            psi = own + weight * wrap(strategy - own) + turns.arm_angle[i]
            elbows[:, i] = centre + radius[:, None] * rotate(reference, axis, psi)
        return elbows

    def _hands(
        self,
        t: np.ndarray,
        wrists: np.ndarray,
        elbows: np.ndarray,
        weight: np.ndarray,
        turns: Turns,
    ) -> np.ndarray:
        """Unit hand directions (N, 2, 3): the own bend and azimuth turned by ``weight`` (N,)
        towards the strategy's, plus the offsets' turn."""
        bends = self.basis.bends
        hands = np.empty_like(wrists)
        for i, arm in enumerate(self.arms):
            forearm = unit(wrists[:, i] - elbows[:, i])
            normal = _plane_normal(arm, elbows[:, i], wrists[:, i], forearm)
            strategy = self.basis.strategy_hand(i, elbows, wrists)
            start, goal = self.own.azimuths[:, i]
            own = start + t * wrap(goal - start)
            towards = signed_angle(normal, strategy, forearm)
            azimuth = own + weight * wrap(towards - own) + turns.hand[i]
            own_bend = bends[0, i] + t * (bends[1, i] - bends[0, i])
            bend = own_bend + weight * (HAND_BEND - own_bend)
            away = rotate(normal, forearm, azimuth)
            hands[:, i] = np.cos(bend)[:, None] * forearm + np.sin(bend)[:, None] * away
        return hands


def arm_path(
    model: RobotModel,
    start: np.ndarray,
    goal: np.ndarray,
    wrists: WristPath,
    least_intervention: bool = False,
) -> ArmPath:
    """The path from ``start`` to ``goal`` (14,) rad along stage 1's ``wrists``, no offsets:
    :class:`OwnRedundancyPath` with ``least_intervention``, else :class:`StrategyPath`."""
    found = basis(model, start, goal, wrists)
    return OwnRedundancyPath(found) if least_intervention else StrategyPath(found)


__all__ = [
    "CORRECTION_THRESHOLD",
    "HALF_PI",
    "HAND_BEND",
    "LIMIT_CLEARANCE",
    "ArmPath",
    "OwnRedundancy",
    "OwnRedundancyPath",
    "Reference",
    "StrategyPath",
    "arm_path",
    "outside_counts",
    "own_redundancy",
]
