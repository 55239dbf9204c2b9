"""The compiled limit check (:mod:`twinarm.planner.kernels._limits`): a sample exactly at a
limit widened by its slack is within, the next float beyond is not, for each quantity."""

from __future__ import annotations

import numpy as np
import pytest
from twinarm.planner.kernels import compiled

JOINTS = 14
POSITIONS = np.stack([np.full(JOINTS, -2.0), np.full(JOINTS, 2.0)], axis=1)
VELOCITY = np.linspace(1.0, 2.0, JOINTS)
ACCELERATION = np.linspace(5.0, 9.0, JOINTS)
POSITION_SLACK = 1e-12
RATE_SLACK = 1 + 1e-9


def within(q: np.ndarray, v: np.ndarray, a: np.ndarray) -> bool:
    for array in (q, v, a):
        array.flags.writeable = False  # a returned motion's samples are read-only
    return bool(
        compiled("limits").within_limits(
            q, v, a, POSITIONS, POSITION_SLACK, VELOCITY, ACCELERATION, RATE_SLACK
        )
    )


def at_limits() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Three samples: each quantity at its widened limit, with either sign."""
    q = np.zeros((3, JOINTS))
    q[0] = POSITIONS[:, 1] + POSITION_SLACK
    q[1] = POSITIONS[:, 0] - POSITION_SLACK
    v = np.zeros((3, JOINTS))
    v[1] = VELOCITY * RATE_SLACK
    v[2] = -VELOCITY * RATE_SLACK
    a = np.zeros((3, JOINTS))
    a[0] = -ACCELERATION * RATE_SLACK
    a[2] = ACCELERATION * RATE_SLACK
    return q, v, a


def test_samples_at_their_widened_limits_are_within() -> None:
    assert within(*at_limits())


@pytest.mark.parametrize("quantity", [0, 1, 2])
@pytest.mark.parametrize("joint", [0, 13])
def test_the_next_float_beyond_a_limit_is_not(quantity: int, joint: int) -> None:
    arrays = [x.copy() for x in at_limits()]
    row = 0 if quantity != 1 else 1
    value = arrays[quantity][row, joint]
    arrays[quantity][row, joint] = np.nextafter(value, np.inf if value > 0 else -np.inf)
    assert not within(*arrays)


def test_a_nan_is_not_within() -> None:
    q, v, a = (x.copy() for x in at_limits())
    v[2, 5] = np.nan
    assert not within(q, v, a)
