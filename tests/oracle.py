"""The independent test oracle: :mod:`twinarm.evaluation.checker`, under its old name.

The oracle's code moved into the installed package so that ``twinarm evaluate`` can check plans
outside the tests; it still imports nothing from ``twinarm.planner``. Tests keep writing
``import oracle`` / ``oracle.check_trajectory(...)``.
"""

from typing import Any

from twinarm.evaluation.checker import (
    ACCELERATION_CONSISTENCY_FRACTION,
    ARM_COUNT,
    CLEARANCE_BETWEEN_SAMPLES_FRACTION,
    CLEARANCE_MAX_BISECTIONS,
    CLEARANCE_SAMPLE_TOLERANCE,
    CONSISTENCY_ABSOLUTE_TOLERANCE,
    ENDPOINT_TOLERANCE,
    HAND_ANGLE_TOLERANCE,
    JOINT_COUNT,
    JOINTS_PER_ARM,
    LIMIT_RELATIVE_TOLERANCE,
    LINK_NAMES,
    MAX_REPORTED,
    POINT_FRAMES,
    POINT_NAMES,
    POSITION_LIMIT_TOLERANCE,
    REST_TOLERANCE,
    SEGMENT_PARALLEL_TOLERANCE,
    TIME_TOLERANCE,
    arm_points,
    base_transform,
    check_trajectory,
    dh_transform,
    frames,
    hand_forearm_angle,
    hand_forearm_limit,
    joint_reach,
    link_distance,
    rpy_matrix,
    segment_distance,
)


def plan_violations(document: Any, start: Any, goal: Any, result: Any, **options: Any) -> list[str]:
    """:func:`check_trajectory` of a plan (anything with a ``trajectory`` holding
    ``time_from_start``, ``positions``, ``velocities`` and ``accelerations``)."""
    t = result.trajectory
    return check_trajectory(
        document,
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
    "CLEARANCE_MAX_BISECTIONS",
    "CLEARANCE_SAMPLE_TOLERANCE",
    "CONSISTENCY_ABSOLUTE_TOLERANCE",
    "ENDPOINT_TOLERANCE",
    "HAND_ANGLE_TOLERANCE",
    "JOINTS_PER_ARM",
    "JOINT_COUNT",
    "LIMIT_RELATIVE_TOLERANCE",
    "LINK_NAMES",
    "MAX_REPORTED",
    "POINT_FRAMES",
    "POINT_NAMES",
    "POSITION_LIMIT_TOLERANCE",
    "REST_TOLERANCE",
    "SEGMENT_PARALLEL_TOLERANCE",
    "TIME_TOLERANCE",
    "arm_points",
    "base_transform",
    "check_trajectory",
    "dh_transform",
    "frames",
    "hand_forearm_angle",
    "hand_forearm_limit",
    "joint_reach",
    "link_distance",
    "plan_violations",
    "rpy_matrix",
    "segment_distance",
]
