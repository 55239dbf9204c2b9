"""Stage 3 of the paper (eq. 20-26): each hand turned away from the other arm's plane.

The hand of each arm points along the normal of the *other* arm's shoulder-elbow-wrist plane,
the normal chosen on the side of the own wrist (eq. 21-23), projected onto the plane
perpendicular to the own forearm (eq. 24-25). Eq. 23 picks the side at each instant, so the
hand would flip by 180 deg whenever the wrist crosses the other arm's plane; the side is
therefore chosen once, at the instant that matters (the wrists' closest approach), and kept.
The hand is then at 90 deg to the forearm, the
least the paper allows. Where the projection vanishes (normal along the forearm) or the other
arm's plane is undefined (stretched arm), the hand points away from the other arm's wrist,
perpendicular to the forearm.
"""

from __future__ import annotations

import numpy as np

from ._geometry import ZERO_LENGTH, any_perpendicular, dot, norm, perpendicular_part, unit


def plane_normal(elbow: np.ndarray, wrist: np.ndarray, shoulder: np.ndarray) -> np.ndarray:
    """Normal (N, 3), not normalised, of an arm's shoulder-elbow-wrist plane (eq. 20-21)."""
    return np.cross(elbow - shoulder, wrist - shoulder)


def side_of(
    wrist: np.ndarray, other_shoulder: np.ndarray, other_elbow: np.ndarray, other_wrist: np.ndarray
) -> np.ndarray:
    """Eq. 23: +1 where ``wrist`` (N, 3) is on the positive side of the other arm's plane."""
    normal = plane_normal(other_elbow, other_wrist, other_shoulder)
    return np.where(dot(normal, wrist - other_shoulder) >= 0.0, 1.0, -1.0)


def strategy_hand(
    elbow: np.ndarray,
    wrist: np.ndarray,
    other_shoulder: np.ndarray,
    other_elbow: np.ndarray,
    other_wrist: np.ndarray,
    side: float,
) -> np.ndarray:
    """Hand direction of one arm.

    Args:
        elbow, wrist: shape (N, 3), the own arm.
        other_shoulder: shape (3,); other_elbow, other_wrist: shape (N, 3), the other arm.
        side: +1 or -1, the side of the other arm's plane to point to (see :func:`side_of`).

    Returns:
        shape (N, 3): unit hand directions, perpendicular to the own forearm.
    """
    normal = side * plane_normal(other_elbow, other_wrist, other_shoulder)
    fallback = wrist - other_wrist
    normal = np.where((norm(normal) > ZERO_LENGTH)[:, None], normal, fallback)
    forearm = unit(wrist - elbow)
    direction = perpendicular_part(normal, forearm)
    degenerate = norm(direction) <= ZERO_LENGTH * np.maximum(norm(normal), 1.0)
    if np.any(degenerate):
        spare = np.array([any_perpendicular(f) for f in forearm[degenerate]])
        direction[degenerate] = spare
    return unit(direction)


__all__ = [
    "plane_normal",
    "side_of",
    "strategy_hand",
]
