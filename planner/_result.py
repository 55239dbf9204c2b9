"""What a plan request asks for and what the planner returns.

Everything in a :class:`Plan` except :class:`Timing` is a deterministic function of the model,
the start, the goal and the options: bit-identical on the same machine.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ._options import (
    DEFAULT_BUDGET_S,
    MAX_BUDGET_S,
    MAX_TIMEOUT_S,
    STRATEGIES,
    PlanOptions,
)

PLANNER_VERSION = "0.3.0"

LINK_NAMES = ("column", "upper_arm", "forearm", "hand")
"""The links of an arm, in order: base-shoulder, shoulder-elbow, elbow-wrist, wrist-hand end."""


@dataclass(frozen=True, eq=False)
class Trajectory:
    """A time-parameterised joint trajectory of both arms.

    Attributes:
        joint_names: 14 names, the model's order.
        time_from_start: shape (N,), s, from 0 to the duration.
        positions: shape (N, 14), rad.
        velocities: shape (N, 14), rad/s.
        accelerations: shape (N, 14), rad/s^2.
    """

    joint_names: tuple[str, ...]
    time_from_start: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray

    @property
    def duration(self) -> float:
        """Time of the last sample, s."""
        return float(self.time_from_start[-1])


@dataclass(frozen=True)
class Waypoint:
    """An intermediate point of one arm (where a push put its wrist).

    Attributes:
        path_parameter: the paper's conditional time t in [0, 1].
        time: s from the start of the trajectory.
        wrist, elbow, hand: shape (3,) points in the world frame, model units.
    """

    path_parameter: float
    time: float
    wrist: tuple[float, float, float]
    elbow: tuple[float, float, float]
    hand: tuple[float, float, float]


CLEARANCE_KINDS = ("arm_arm", "world", "self")
"""The kinds of checked pairs: arm against arm, against the surroundings and the obstacles,
an arm against itself."""


@dataclass(frozen=True)
class Clearance:
    """The closest approach of one kind of pair (or of all) over the trajectory.

    Attributes:
        kind: one of :data:`CLEARANCE_KINDS`.
        gap: least surface gap, model units (negative when overlapping).
        time: s from the start where it occurs.
        bodies: the two bodies' ids (e.g. ``left.forearm``, ``obstacle.box``), the arm body
            first.
        points: the two closest points (on the surfaces), world frame, model units.
    """

    kind: str
    gap: float
    time: float
    bodies: tuple[str, str]
    points: tuple[tuple[float, float, float], tuple[float, float, float]]


@dataclass(frozen=True)
class Timing:
    """Wall-clock planning time, s: the only non-deterministic part of a plan."""

    total: float
    stages: dict[str, float] = field(default_factory=dict)


VERIFIED = "VERIFIED"
"""The outcome of a candidate that was built and passed the verification."""


@dataclass(frozen=True)
class Attempt:
    """One candidate tried for a plan.

    Attributes:
        method: the candidate, one of :data:`STRATEGIES` but ``auto``.
        outcome: :data:`VERIFIED`, or the error code that refused it.
        message: what refused it (empty when verified).
        duration: s, of the verified motion (``None`` when refused).
    """

    method: str
    outcome: str
    message: str = ""
    duration: float | None = None


@dataclass(frozen=True)
class PoseGoalChoice:
    """The goal configuration chosen for one arm's pose goal (:mod:`._pose_goals`).

    Attributes:
        arm_angle: the chosen arm angle, rad.
        branch: the chosen IK branch: signs of sin(theta) of joints 2, 4 and 6.
        position_error: distance of the reached tool frame from the goal's, model units.
        angle_error: rotation angle between the reached and the goal orientation, rad.
        solutions: IK solutions within limits considered for the arm.
        checked: of those, the ones checked for clearance (the solutions of the pairs ranked
            up to the chosen one; the others could not have been quicker).
    """

    arm_angle: float
    branch: tuple[int, int, int]
    position_error: float
    angle_error: float
    solutions: int
    checked: int


@dataclass(frozen=True)
class Report:
    """How the plan was made and what it guarantees.

    Attributes:
        clearance: the least gap of all kinds.
        clearances: the least gap of each kind that has a checked pair, in
            :data:`CLEARANCE_KINDS` order.
        safety_distance: the surface gap the plan keeps, model units.
        intermediate_points: per arm, the intermediate points of the wrist path in order.
        pushes: number of pushes of stage 1.
        push_distance: the wrist separation the pushes restored, model units.
        duration: s.
        goal_transition: per arm, whether the goal needed a joint-space transition because its
            IK branch differs from the start's.
        arm_angle_adjusted: per arm, whether the elbow or the hand left the strategy to respect
            joint limits or keep the arms apart.
        planner_version: version of the planner.
        timing: planning time (not deterministic).
        method: the candidate returned (see :data:`STRATEGIES`).
        tried: every candidate tried, in order, with its outcome.
        goal_poses: per arm, the goal configuration chosen for pose goals (``None``: the
            request gave joints).
    """

    clearance: Clearance
    clearances: tuple[Clearance, ...]
    safety_distance: float
    intermediate_points: tuple[tuple[Waypoint, ...], tuple[Waypoint, ...]]
    pushes: int
    push_distance: float
    duration: float
    goal_transition: tuple[bool, bool]
    arm_angle_adjusted: tuple[bool, bool]
    planner_version: str
    timing: Timing
    method: str
    tried: tuple[Attempt, ...]
    goal_poses: tuple[PoseGoalChoice, PoseGoalChoice] | None = None


@dataclass(frozen=True, eq=False)
class Plan:
    """A verified plan: the trajectory and its report."""

    trajectory: Trajectory
    report: Report


__all__ = [
    "CLEARANCE_KINDS",
    "DEFAULT_BUDGET_S",
    "LINK_NAMES",
    "MAX_BUDGET_S",
    "MAX_TIMEOUT_S",
    "PLANNER_VERSION",
    "STRATEGIES",
    "VERIFIED",
    "Attempt",
    "Clearance",
    "Plan",
    "PlanOptions",
    "PoseGoalChoice",
    "Report",
    "Timing",
    "Trajectory",
    "Waypoint",
]
