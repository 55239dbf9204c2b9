"""The joint layout of the robot: two arms of seven joints, one array of 14 joint columns.

Every joint array of the planner (a configuration (14,), a path (N, 14)) holds the first arm's
seven joints, base to hand, then the second arm's, in the model's ``joint_names`` order.
"""

from collections.abc import Callable
from typing import TypeVar

ARM_COUNT = 2
JOINTS_PER_ARM = 7
JOINT_COUNT = ARM_COUNT * JOINTS_PER_ARM


def arm_columns(arm: int) -> slice:
    """The seven joint columns of arm ``arm`` (0 or 1) in a 14-joint array."""
    return slice(JOINTS_PER_ARM * arm, JOINTS_PER_ARM * (arm + 1))


ARMS = tuple(arm_columns(arm) for arm in range(ARM_COUNT))
"""The joint columns of each arm, in arm order."""

_Value = TypeVar("_Value")


def per_arm(value_of: Callable[[int], _Value]) -> tuple[_Value, _Value]:
    """``(value_of(0), value_of(1))``: one value per arm, in arm order, typed as a pair."""
    return value_of(0), value_of(1)


__all__ = [
    "ARMS",
    "ARM_COUNT",
    "JOINTS_PER_ARM",
    "JOINT_COUNT",
    "arm_columns",
    "per_arm",
]
