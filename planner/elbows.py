"""Stage 2 of the paper (eq. 13-19): each elbow on the point of its circle farthest from the other.

For a wrist point the elbow lies on a circle about the shoulder-wrist axis (centre ``p_c``,
eq. 15; radius ``R``, eq. 19). With ``o = p_c2 - p_c1`` (eq. 16), the first elbow goes to
``p_c1 - R_1 * unit(o perpendicular to axis 1)`` and the second to ``p_c2 + R_2 * unit(o
perpendicular to axis 2)`` (the reading of the garbled eq. 17-18 that reproduces Table II).
Where ``o`` is parallel to an arm's axis every point of its circle is equally far from the
other centre; the elbow then goes away from the other shoulder, and if that is parallel too,
along the arm's arm-angle reference direction.
"""

from __future__ import annotations

import numpy as np

from .geometry import ZERO_LENGTH, norm, perpendicular_part, unit
from .inverse_kinematics import elbow_circle
from .model import ArmModel

Circle = tuple[np.ndarray, np.ndarray, np.ndarray]
"""centre (N, 3), radius (N,), unit shoulder-wrist axis (N, 3) of an elbow circle."""


def elbow_circles(arms: tuple[ArmModel, ArmModel], wrists: np.ndarray) -> tuple[Circle, Circle]:
    """The elbow circle of each arm for wrists of shape (N, 2, 3); raises ``UNREACHABLE``."""
    return elbow_circle(arms[0], wrists[:, 0]), elbow_circle(arms[1], wrists[:, 1])


def strategy_directions(
    arms: tuple[ArmModel, ArmModel], circles: tuple[Circle, Circle]
) -> tuple[np.ndarray, np.ndarray]:
    """Unit directions (N, 3) from each circle's centre to the strategy's elbow."""
    (c1, _, a1), (c2, _, a2) = circles
    o = c2 - c1
    shoulders = arms[1].shoulder - arms[0].shoulder
    return -_away(o, a1, shoulders, arms[0]), _away(o, a2, shoulders, arms[1])


def strategy_elbows(arms: tuple[ArmModel, ArmModel], wrists: np.ndarray) -> np.ndarray:
    """The strategy's elbows.

    Args:
        wrists: shape (N, 2, 3), world frame.

    Returns:
        shape (N, 2, 3): the elbow of each arm.
    """
    circles = elbow_circles(arms, wrists)
    directions = strategy_directions(arms, circles)
    return np.stack(
        [c + r[:, None] * u for (c, r, _), u in zip(circles, directions, strict=True)], axis=1
    )


def _away(o: np.ndarray, axis: np.ndarray, shoulders: np.ndarray, arm: ArmModel) -> np.ndarray:
    """Unit part of ``o`` (N, 3) perpendicular to ``axis``; where it vanishes, the part of the
    shoulder line (first shoulder to second) perpendicular to it, then the reference direction.
    The caller negates the result for the first arm."""
    direction = perpendicular_part(o, axis)
    fallback = perpendicular_part(np.broadcast_to(shoulders, axis.shape), axis)
    scale = np.maximum(norm(o), ZERO_LENGTH)[:, None]
    degenerate = norm(direction) <= 1e-9 * scale[:, 0]
    if np.any(degenerate):
        reference = _reference(arm, axis)
        fallback = np.where(norm(fallback)[:, None] > ZERO_LENGTH, fallback, reference)
        direction = np.where(degenerate[:, None], fallback, direction)
    return unit(direction)


def _reference(arm: ArmModel, axis: np.ndarray) -> np.ndarray:
    """The arm-angle reference direction (perpendicular to axis), for the last fallback."""
    up = perpendicular_part(np.broadcast_to(arm.base_rotation[:, 2], axis.shape), axis)
    side = perpendicular_part(np.broadcast_to(arm.base_rotation[:, 0], axis.shape), axis)
    return np.where(norm(up)[:, None] > ZERO_LENGTH, up, side)
