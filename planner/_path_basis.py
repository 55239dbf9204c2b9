"""What a path's offsets do not change: found once per stage-1 result, shared by every path
made from it (the strategy's sides, the start's and the goal's own offsets, the reference
samples' times); see :mod:`~._path`."""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import cached_property

import numpy as np

from ._elbows import Circle, elbow_circles, over_side, strategy_directions, strategy_elbows
from ._geometry import dot, perpendicular_part, signed_angle, smoothstep, unit
from ._hands import side_of, strategy_hand
from ._inverse_kinematics import Branches, branches_of, reference_direction
from ._kinematics import ELBOW, HAND, WRIST, points
from ._layout import ARMS, arm_columns
from ._model import ArmModel, RobotModel
from ._wrists import WristPath, moving_points_closest_approach

REFERENCE_SAMPLES = 64
"""Samples per stage-1 segment of the reference path along which joint angles are unwrapped."""


@dataclass(frozen=True, eq=False)
class Basis:
    """What a path's offsets do not change, found once per stage-1 result (:func:`basis`).

    Attributes:
        model: the robot.
        start, goal: shape (14,), rad.
        wrists: stage 1's wrist polygon.
        window: the first and the last intermediate times (1/2, 1/2 without any), over which
            the start's and the goal's own offsets fade.
        branches: per arm, the start's IK branches.
        over: the elbows' coincident-centres side (:func:`~._elbows.over_side`).
        sides: per arm, eq. 23's side for its hand.
        elbow_offsets, bends, azimuths: the ends' arm-angle offsets from the strategy's elbow,
            hand bends from the forearm and hand azimuths from the strategy's, each
            (2 ends, 2 arms), rad.
        reference_t: the reference samples' times, shape (N,).
    """

    model: RobotModel
    start: np.ndarray
    goal: np.ndarray
    wrists: WristPath
    window: tuple[float, float]
    branches: tuple[Branches, Branches]
    over: float
    sides: tuple[float, float]
    elbow_offsets: np.ndarray
    bends: np.ndarray
    azimuths: np.ndarray
    reference_t: np.ndarray

    @property
    def arms(self) -> tuple[ArmModel, ArmModel]:
        return self.model.arms

    def strategy_hand(self, i: int, elbows: np.ndarray, wrists: np.ndarray) -> np.ndarray:
        """Arm i's strategy hand direction (N, 3) for elbows and wrists (N, 2, 3)."""
        return _strategy_hand(self.model, self.sides, i, elbows, wrists)

    def frame(self, t: np.ndarray) -> Frame:
        """The :class:`Frame` at conditional times t (N,)."""
        wrists = self.wrists.at(t)
        circles: tuple[Circle, Circle] = elbow_circles(self.arms, wrists)
        directions = strategy_directions(self.arms, circles, self.over)
        return Frame(wrists, self.fades(t), circles, directions)

    @cached_property
    def reference_frame(self) -> Frame:
        """The :class:`Frame` at the reference samples, found once for every path of the
        basis (read-only arrays)."""
        found = self.frame(self.reference_t).with_arm_angles(self.arms)
        for array in found.arrays():
            array.flags.writeable = False
        return found

    def fades(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Weights (N,) of the start's and the goal's offsets at conditional times t (N,)."""
        first, last = self.window
        start = 1.0 - smoothstep(t / first)
        goal = smoothstep((t - last) / (1.0 - last))
        return start, goal


@dataclass(frozen=True)
class Frame:
    """What a path's geometry at N conditional times takes from the basis alone, whatever the
    offsets: the wrists (N, 2, 3), the start's and the goal's fade weights (each (N,)), each
    arm's elbow circle and the unit directions (N, 3) from its centre to the strategy's
    elbow; and, where kept (:meth:`with_arm_angles`), its :meth:`references`."""

    wrists: np.ndarray
    fades: tuple[np.ndarray, np.ndarray]
    circles: tuple[Circle, Circle]
    directions: tuple[np.ndarray, np.ndarray]
    arm_angles: tuple[tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]] | None = None

    def with_arm_angles(self, arms: tuple[ArmModel, ArmModel]) -> Frame:
        """The frame with its :meth:`references` kept."""
        return replace(self, arm_angles=self.references(arms))

    def references(
        self, arms: tuple[ArmModel, ArmModel]
    ) -> tuple[tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]:
        """Per arm, the IK's reference direction (N, 3) of the arm angle and the strategy
        elbow's arm angle (N,) rad from it (those kept, where they are)."""
        if self.arm_angles is not None:
            return self.arm_angles
        found = []
        for arm, (_, _, axis), u in zip(arms, self.circles, self.directions, strict=True):
            reference = reference_direction(arm, axis)
            found.append((reference, signed_angle(reference, u, axis)))
        return found[0], found[1]

    def arrays(self) -> tuple[np.ndarray, ...]:
        """Every array of the frame."""
        return (
            self.wrists,
            *self.fades,
            *(a for circle in self.circles for a in circle),
            *self.directions,
            *(a for pair in self.arm_angles or () for a in pair),
        )

    def tiled(self, k: int) -> Frame:
        """The frame at the same times repeated ``k`` times (``np.tile`` of the times)."""

        def tile(a: np.ndarray) -> np.ndarray:
            return np.tile(a, (k,) + (1,) * (a.ndim - 1))

        first, second = ((tile(c), tile(r), tile(a)) for c, r, a in self.circles)
        angles = None
        if self.arm_angles is not None:
            (r0, s0), (r1, s1) = self.arm_angles
            angles = (tile(r0), tile(s0)), (tile(r1), tile(s1))
        return Frame(
            tile(self.wrists),
            (tile(self.fades[0]), tile(self.fades[1])),
            (first, second),
            (tile(self.directions[0]), tile(self.directions[1])),
            angles,
        )


def basis(model: RobotModel, start: np.ndarray, goal: np.ndarray, wrists: WristPath) -> Basis:
    """The :class:`Basis` of the paths from ``start`` to ``goal`` (14,) rad along ``wrists``."""
    interior = wrists.times[1:-1]
    window = (float(interior[0]), float(interior[-1])) if interior.size else (0.5, 0.5)
    b0, b1 = (branches_of(arm, start[arm_columns(i)]) for i, arm in enumerate(model.arms))
    over, sides = _sides(model, wrists)
    reference_t = np.concatenate(
        [
            np.linspace(a, b, REFERENCE_SAMPLES, endpoint=False)
            for a, b in zip(wrists.times[:-1], wrists.times[1:], strict=True)
        ]
        + [[1.0]]
    )
    reference_t.flags.writeable = False
    elbow_offsets, bends, azimuths = _end_offsets(model, start, goal, over, sides)
    return Basis(
        model,
        start,
        goal,
        wrists,
        window,
        (b0, b1),
        over,
        sides,
        elbow_offsets,
        bends,
        azimuths,
        reference_t,
    )


def _strategy_hand(
    model: RobotModel,
    sides: tuple[float, float],
    i: int,
    elbows: np.ndarray,
    wrists: np.ndarray,
) -> np.ndarray:
    """Arm i's strategy hand direction (N, 3) for elbows and wrists (N, 2, 3) and eq. 23's
    ``sides``."""
    j = 1 - i
    return strategy_hand(
        elbows[:, i],
        wrists[:, i],
        model.arms[j].shoulder,
        elbows[:, j],
        wrists[:, j],
        sides[i],
    )


def _sides(model: RobotModel, path: WristPath) -> tuple[float, tuple[float, float]]:
    """The elbows' coincident-centres side (:func:`over_side`) and eq. 23's side for each
    hand, all taken where the wrists come closest (stage 1's first push, or the closest
    approach of the unpushed lines) and kept for the whole motion. Without a push the
    elbows keep eq. 17-18 (side 0): applied to every motion, the case cost more plans of the
    evaluation suite than it saved; the crossings, which all push, are where it helps (the
    figures: docs/method.md, stage 2)."""
    arms = model.arms
    times, wrists = path.times, path.points
    if times.size > 2:
        instant = float(times[1])
    else:
        instant, _ = moving_points_closest_approach(
            wrists[0, 0], wrists[1, 0], wrists[0, 1], wrists[1, 1]
        )
    w = path.at(np.array([instant]))
    over = over_side(arms, elbow_circles(arms, w)) if path.pushes else 0.0
    e = strategy_elbows(arms, w, over)
    first, second = (
        float(side_of(w[:, i], arms[1 - i].shoulder, e[:, 1 - i], w[:, 1 - i])[0]) for i in (0, 1)
    )
    return over, (first, second)


def end_points(model: RobotModel, q: np.ndarray) -> np.ndarray:
    """Characteristic points (2 arms, 5, 3) of one 14-joint configuration."""
    return np.stack(
        [points(arm, q[None, own])[0] for own, arm in zip(ARMS, model.arms, strict=True)]
    )


def _end_offsets(
    model: RobotModel,
    start: np.ndarray,
    goal: np.ndarray,
    over: float,
    sides: tuple[float, float],
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Arm-angle offsets, hand bends and hand azimuths (each (2 ends, 2 arms), rad) of
    ``start`` and ``goal`` (14,) rad from the strategy's elbow and hand."""
    actual = np.stack([end_points(model, start), end_points(model, goal)])
    wrists = actual[:, :, WRIST]
    circles = elbow_circles(model.arms, wrists)
    directions = strategy_directions(model.arms, circles, over)
    elbow_offsets = np.empty((2, 2))
    for i, ((centre, _, axis), u) in enumerate(zip(circles, directions, strict=True)):
        own = unit(perpendicular_part(actual[:, i, ELBOW] - centre, axis), fallback=u)
        elbow_offsets[:, i] = signed_angle(u, own, axis)
    elbows = actual[:, :, ELBOW]
    bends = np.empty((2, 2))
    azimuths = np.empty((2, 2))
    for i in range(2):
        strategy = _strategy_hand(model, sides, i, elbows, wrists)
        forearm = unit(wrists[:, i] - elbows[:, i])
        hand = unit(actual[:, i, HAND] - wrists[:, i])
        bends[:, i] = np.arccos(np.clip(dot(hand, forearm), -1.0, 1.0))
        own = unit(perpendicular_part(hand, forearm), fallback=strategy)
        azimuths[:, i] = signed_angle(strategy, own, forearm)
    return elbow_offsets, bends, azimuths


__all__ = [
    "REFERENCE_SAMPLES",
    "Basis",
    "Frame",
    "basis",
    "end_points",
]
