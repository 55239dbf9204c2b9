"""Goals as hand poses: the goal configuration chosen by the closed-form S-R-S inverse kinematics.

A plan request may give ``goal_poses`` instead of ``goal``: per arm, where its tool frame is to
go (the flange, or the arm's ``tool_frame`` of the model), a position (world frame, model
units), a unit quaternion ``[x, y, z, w]`` and optionally the arm angle
(:func:`parse_pose_goals`). :func:`plan_to_poses`:

1. gathers each arm's closed-form IK solutions within limits (:mod:`._pose_solutions`:
   ``UNREACHABLE``, ``NO_SOLUTION_WITHIN_LIMITS``);
2. chooses the pairs to plan to (:mod:`._goal_pairs`: ranked by the straight-line duration from
   the start, clear, straight lines that are valid first, the first refined;
   ``ALL_SOLUTIONS_IN_COLLISION``);
3. plans to them with :func:`~._planning.plan`, in order, until one verifies; a refusal another
   goal could mend (:data:`RETRIED_CODES`) moves on to the next pair. The trajectory ends exactly
   at the chosen configuration, and the report says per arm the arm angle, the branch, the pose
   error and the number of solutions considered.

:func:`ik_query` answers the standalone IK query: every solution of each arm, with whether it
is clear.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from ._errors import INVALID_INPUT, NO_COLLISION_FREE_PATH, OUT_OF_LIMITS, WORK_LIMIT, PlanningError
from ._goal_pairs import GoalPair, choose_pairs, line_durations, line_limits, order_pairs, refine
from ._layout import ARM_COUNT, arm_columns, per_arm
from ._model import RobotModel
from ._pose_solutions import (
    POSE_TOLERANCE,
    ArmSolutions,
    PoseGoal,
    quaternion_matrix,
    solve_poses,
)
from ._result import Plan, PlanOptions, PoseGoalChoice, Timing

QUATERNION_NORM_TOLERANCE = 1e-6
"""Largest | |orientation| - 1 | of a goal's quaternion (dimensionless); within it the
quaternion is normalised, beyond it the goal is refused."""
RETRIED_CODES = frozenset({NO_COLLISION_FREE_PATH, OUT_OF_LIMITS, WORK_LIMIT})
"""Refusals of a plan to one goal configuration after which the next pair is tried."""


def parse_pose_goals(value: Any, field: str = "goal_poses") -> tuple[PoseGoal, PoseGoal]:
    """Validate pose goals: one mapping per arm with ``position`` (3 finite numbers),
    ``orientation`` (a quaternion ``[x, y, z, w]`` of norm within
    :data:`QUATERNION_NORM_TOLERANCE` of 1, normalised) and optionally ``arm_angle`` (finite,
    rad); :class:`PoseGoal` values are taken as they are.

    Raises:
        PlanningError: ``INVALID_INPUT`` naming the field (e.g. ``goal_poses[1].orientation``).
    """
    if isinstance(value, str | bytes | Mapping) or not isinstance(value, Sequence):
        raise _invalid(field, f"{field} must list {ARM_COUNT} poses, one per arm (arm order)")
    if len(value) != ARM_COUNT:
        raise _invalid(
            field,
            f"{field} must list {ARM_COUNT} poses, one per arm (arm order), got {len(value)}",
        )
    return per_arm(lambda i: _pose_goal(value[i], f"{field}[{i}]"))


def _pose_goal(entry: Any, field: str) -> PoseGoal:
    if isinstance(entry, PoseGoal):
        return entry
    if not isinstance(entry, Mapping):
        raise _invalid(field, f"{field} must be {{'position', 'orientation', 'arm_angle'?}}")
    unknown = set(entry) - {"position", "orientation", "arm_angle"}
    if unknown:
        raise _invalid(field, f"{field}: unknown field(s) {sorted(unknown)}")
    position = _numbers(entry.get("position"), 3, f"{field}.position")
    quaternion = _numbers(entry.get("orientation"), 4, f"{field}.orientation")
    size = float(np.linalg.norm(quaternion))
    if not abs(size - 1.0) <= QUATERNION_NORM_TOLERANCE:
        raise _invalid(
            f"{field}.orientation",
            f"{field}.orientation must be a unit quaternion [x, y, z, w] (norm within "
            f"{QUATERNION_NORM_TOLERANCE:g} of 1), got norm {size:.9g}",
        )
    angle = entry.get("arm_angle")
    if angle is not None:
        if (
            isinstance(angle, bool)
            or not isinstance(angle, int | float)
            or not math.isfinite(angle)
        ):
            raise _invalid(f"{field}.arm_angle", f"{field}.arm_angle must be a finite number (rad)")
        angle = float(angle)
    return PoseGoal(position, quaternion_matrix(quaternion / size), angle)


def _numbers(value: Any, count: int, field: str) -> np.ndarray:
    """``count`` finite numbers (no booleans)."""
    if (
        isinstance(value, str | bytes | Mapping)
        or not isinstance(value, Sequence | np.ndarray)
        or len(value) != count
        or any(isinstance(v, bool) or not isinstance(v, int | float | np.number) for v in value)
    ):
        raise _invalid(field, f"{field} must be {count} numbers")
    array = np.array(value, dtype=float)
    if not np.isfinite(array).all():
        raise _invalid(field, f"{field} must be finite, got {array.tolist()}")
    return array


def _invalid(field: str, message: str) -> PlanningError:
    return PlanningError(INVALID_INPUT, message, {"field": field, "path": f"$.{field}"})


def ik_query(
    model: RobotModel,
    poses: Any,
    reference: Sequence[float] | np.ndarray | None = None,
) -> tuple[tuple[ArmSolutions, np.ndarray], tuple[ArmSolutions, np.ndarray]]:
    """The IK solutions of one tool-frame pose per arm (``poses`` as :func:`parse_pose_goals`),
    within limits, each with whether it is clear of the arm itself and the model's world at the
    model's safety distance.

    Args:
        reference: 14 joints, rad (default: every joint at 0, clipped to its limits): joints
            are taken within a turn of it, and each arm's solutions sorted by the duration of
            the time-optimal straight joint line from it.

    Returns:
        Per arm, its solutions (sorted) and their durations (K,) s.

    Raises:
        PlanningError: ``INVALID_INPUT`` (naming ``poses[i]...`` or ``reference``),
            ``UNREACHABLE`` or ``NO_SOLUTION_WITHIN_LIMITS``.
    """
    from ._planning import _joints
    from ._scene import build_scene

    goals = parse_pose_goals(poses, "poses")
    if reference is None:
        limits = model.position_limits
        q_reference = np.clip(np.zeros(limits.shape[0]), limits[:, 0], limits[:, 1])
    else:
        q_reference = _joints(model, "reference", reference)
    scene = build_scene(model)
    arms = solve_poses(model, goals, q_reference, scene, model.safety_distance, "poses")

    def sorted_by_duration(i: int) -> tuple[ArmSolutions, np.ndarray]:
        columns = arm_columns(i)
        durations = line_durations(
            *line_limits(
                arms[i].q - q_reference[columns],
                model.velocity_limits[columns],
                model.acceleration_limits[columns],
            )
        )
        order = np.argsort(durations, kind="stable")
        return arms[i].take(order), durations[order]

    return per_arm(sorted_by_duration)


def plan_to_poses(
    model: RobotModel,
    start: Sequence[float] | np.ndarray,
    goal_poses: Any,
    options: PlanOptions | None = None,
    *,
    goal: Any = None,
    obstacles: Sequence[Any] = (),
    held: Sequence[Sequence[Any]] = ((), ()),
    deadline: float | None = None,
) -> Plan:
    """Plan from ``start`` (14 joints, rad) to the tool-frame poses ``goal_poses`` (see
    :func:`parse_pose_goals`); the other arguments as :func:`~._planning.plan`'s. ``goal`` must
    be ``None`` (exactly one of ``goal`` and ``goal_poses``).

    Returns:
        A verified plan ending exactly at the chosen configuration; ``report.goal_poses`` says
        per arm the arm angle, the branch, the pose errors and the solutions considered.

    Raises:
        PlanningError: ``INVALID_INPUT``, ``UNREACHABLE``, ``NO_SOLUTION_WITHIN_LIMITS``,
            ``ALL_SOLUTIONS_IN_COLLISION``, or the refusal of the plan to the first pair (with
            every pair's in ``detail["goal_pairs"]``).
    """
    from ._planning import DEFAULT_OPTIONS, _joints, plan, request_scene

    clock = time.perf_counter()
    if goal is not None:
        raise _invalid("goal_poses", "give exactly one of goal (14 joints) and goal_poses")
    if goal_poses is None:
        raise _invalid("goal", "give a goal: goal (14 joints, rad) or goal_poses (one per arm)")
    options = options or DEFAULT_OPTIONS
    q_start = _joints(model, "start", start)
    goals = parse_pose_goals(goal_poses)
    scene = request_scene(model, obstacles, held)
    safety = model.safety_distance if options.safety_distance is None else options.safety_distance
    arms = solve_poses(model, goals, q_start, scene, safety, check=False)
    velocity = model.velocity_limits * options.velocity_scale
    acceleration = model.acceleration_limits * options.acceleration_scale
    candidates = choose_pairs(scene, q_start, arms, velocity, acceleration, safety)
    pairs, straight = order_pairs(scene, q_start, candidates, safety)
    if straight:
        targets = (arms[0].target, arms[1].target)
        pairs[0] = refine(
            model, scene, goals, q_start, pairs[0], velocity, acceleration, safety, targets
        )
    choosing = time.perf_counter() - clock
    refusals: list[PlanningError] = []
    for pair in pairs:
        try:
            result = plan(
                model, q_start, pair.q, options, obstacles=obstacles, held=held, deadline=deadline
            )
        except PlanningError as error:
            if error.code not in RETRIED_CODES:
                raise
            refusals.append(error)
            continue
        return _with_choice(result, arms, pair, choosing, clock)
    first = refusals[0]
    raise PlanningError(
        first.code,
        f"{first.message} (planning to the best of {len(pairs)} goal configurations; every one "
        "was refused)",
        {
            **first.detail,
            "goal_pairs": [{"code": e.code, "message": e.message} for e in refusals],
        },
    )


def _with_choice(
    result: Plan,
    arms: tuple[ArmSolutions, ArmSolutions],
    pair: GoalPair,
    choosing: float,
    clock: float,
) -> Plan:
    """``result`` with the report of the chosen pair and the time spent choosing it."""
    choices = per_arm(
        lambda i: PoseGoalChoice(
            arm_angle=pair.arm_angles[i],
            branch=pair.branches[i],
            position_error=pair.position_errors[i],
            angle_error=pair.angle_errors[i],
            solutions=len(arms[i].q),
            checked=int(arms[i].checked.sum()),
        )
    )
    timing = Timing(
        total=time.perf_counter() - clock,
        stages={**result.report.timing.stages, "goal_poses": choosing},
    )
    report = replace(result.report, goal_poses=choices, timing=timing)
    return replace(result, report=report)


__all__ = [
    "POSE_TOLERANCE",
    "QUATERNION_NORM_TOLERANCE",
    "PoseGoal",
    "ik_query",
    "parse_pose_goals",
    "plan_to_poses",
]
