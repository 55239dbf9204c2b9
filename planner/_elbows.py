"""Stage 2 of the paper (eq. 13-19): each elbow on the point of its circle farthest from the other.

For a wrist point the elbow lies on a circle about the shoulder-wrist axis (centre ``p_c``,
eq. 15; radius ``R``, eq. 19). With ``o = p_c2 - p_c1`` (eq. 16), the first elbow goes to
``p_c1 - R_1 * unit(o perpendicular to axis 1)`` and the second to ``p_c2 + R_2 * unit(o
perpendicular to axis 2)`` (the reading of the garbled eq. 17-18 that reproduces Table II).
Where ``o`` is parallel to an arm's axis every point of its circle is equally far from the
other centre; the elbow then goes away from the other shoulder, and if that is parallel too,
along the arm's arm-angle reference direction.

The coincident-centres case (not in the paper; the counterpart of its eq. 10-12 for wrists).
When the arms cross, as in the paper's own goal, the two centres come close together, ``o``
shrinks and its direction, which eq. 17-18 follow, swings by up to 180 deg over a short stretch
of the motion (at the paper's goal ``|o|`` is 3.9 against radii of 31, and the elbows it gives
mirror each other so that the upper arms intersect). For coincident centres the farthest pair
of circle points is along the common normal ``n = a1 x a2`` of the two axes, one elbow on each
side. So where the part of ``o`` perpendicular to an arm's axis is shorter than
:data:`COINCIDENT_CENTRES` times that arm's radius, its direction turns, with a C2 fade, from
eq. 17-18's towards ``n`` (first arm) or ``-n`` (second arm), times ``over``: the side taken
once for the motion (:func:`over_side`), as eq. 23's side is for the hands. Elsewhere the
direction is eq. 17-18's, bit for bit; ``over = 0`` gives eq. 17-18 everywhere (Table II).
"""

from __future__ import annotations

import numpy as np

from ._geometry import (
    ZERO_LENGTH,
    dot,
    norm,
    perpendicular_part,
    rotate,
    signed_angle,
    smoothstep,
    unit,
)
from ._inverse_kinematics import elbow_circle
from ._model import ArmModel

Circle = tuple[np.ndarray, np.ndarray, np.ndarray]
"""centre (N, 3), radius (N,), unit shoulder-wrist axis (N, 3) of an elbow circle."""
COINCIDENT_CENTRES = 1.0
"""Share of an elbow circle's radius: where the other centre lies closer than this to the own
axis (perpendicular part of ``o``), that is inside the cylinder the own elbow circle sweeps
along its axis, the elbow's direction fades towards the common normal of the two axes (fully
there at 0, fully eq. 17-18's from this share up). Chosen on the seeded crossing suites of
``bench/planner_bench.py`` (0.25, 0.5, 0.75, 1, 1.25, 2 and the common normal alone were
tried; 1 planned the most on both presets, the common normal alone none on dual-iiwa14). At
Table II's midpoint the share is 0.64, so there the planner's elbows lean from P_e,m towards
the common normal; ``over = 0`` gives the paper's rows."""
PARALLEL_AXES = 1e-6
"""Norm (unitless) of the common normal ``a1 x a2`` projected off an axis below which the axes
are taken as parallel and the coincident-centres case does not apply."""


def elbow_circles(arms: tuple[ArmModel, ArmModel], wrists: np.ndarray) -> tuple[Circle, Circle]:
    """The elbow circle of each arm for wrists of shape (N, 2, 3); raises ``UNREACHABLE``."""
    return elbow_circle(arms[0], wrists[:, 0]), elbow_circle(arms[1], wrists[:, 1])


def strategy_directions(
    arms: tuple[ArmModel, ArmModel], circles: tuple[Circle, Circle], over: float = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """Unit directions (N, 3) from each circle's centre to the strategy's elbow.

    ``over`` is +1 (first elbow to ``+a1 x a2``), -1 (the reverse), or 0 for the paper's eq.
    17-18 alone, without the coincident-centres case (see the module docstring).
    """
    (c1, r1, a1), (c2, r2, a2) = circles
    o = c2 - c1
    shoulders = arms[1].shoulder - arms[0].shoulder
    paper = (-_away(o, a1, shoulders, arms[0]), _away(o, a2, shoulders, arms[1]))
    if over == 0.0:
        return paper
    normal = np.cross(a1, a2)
    return (
        _towards_normal(paper[0], o, r1, a1, over * normal),
        _towards_normal(paper[1], o, r2, a2, -over * normal),
    )


def over_side(arms: tuple[ArmModel, ArmModel], circles: tuple[Circle, Circle]) -> float:
    """+1 if eq. 17-18 put the first elbow on the ``+a1 x a2`` side of the second (or level with
    it), else -1; for circles of one instant (N = 1)."""
    d1, d2 = strategy_directions(arms, circles)
    normal = np.cross(circles[0][2], circles[1][2])
    return -1.0 if float(dot(d1 - d2, normal)[0]) < 0.0 else 1.0


def strategy_elbows(
    arms: tuple[ArmModel, ArmModel], wrists: np.ndarray, over: float = 0.0
) -> np.ndarray:
    """The strategy's elbows.

    Args:
        wrists: shape (N, 2, 3), world frame.
        over: the side of the coincident-centres case, see :func:`strategy_directions`.

    Returns:
        shape (N, 2, 3): the elbow of each arm.
    """
    circles = elbow_circles(arms, wrists)
    directions = strategy_directions(arms, circles, over)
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


def _towards_normal(
    paper: np.ndarray, o: np.ndarray, radius: np.ndarray, axis: np.ndarray, normal: np.ndarray
) -> np.ndarray:
    """Eq. 17-18's unit direction ``paper`` (N, 3), turned about ``axis`` towards the part of
    ``normal`` perpendicular to it by the coincident-centres fade (1 - smoothstep of
    ``|o perpendicular| / (COINCIDENT_CENTRES * radius)``); unchanged where the fade is 0 or the
    axes are parallel. Continuous except where eq. 17-18's direction passes through the
    opposite of the normal inside the fade: the turn then changes sides, a jump of the elbow
    (the timed motion is still checked sample by sample against the limits and the links)."""
    target = perpendicular_part(normal, axis)
    offset = norm(perpendicular_part(o, axis))
    share = smoothstep(offset / (COINCIDENT_CENTRES * np.maximum(radius, ZERO_LENGTH)))
    applies = (share < 1.0) & (norm(target) > PARALLEL_AXES)
    if not np.any(applies):
        return paper
    target = unit(target)
    turned = rotate(target, axis, share * signed_angle(target, paper, axis))
    return np.where(applies[:, None], turned, paper)


def _reference(arm: ArmModel, axis: np.ndarray) -> np.ndarray:
    """The arm-angle reference direction (perpendicular to axis), for the last fallback."""
    up = perpendicular_part(np.broadcast_to(arm.base_rotation[:, 2], axis.shape), axis)
    side = perpendicular_part(np.broadcast_to(arm.base_rotation[:, 0], axis.shape), axis)
    return np.where(norm(up)[:, None] > ZERO_LENGTH, up, side)


__all__ = [
    "COINCIDENT_CENTRES",
    "PARALLEL_AXES",
    "Circle",
    "elbow_circles",
    "over_side",
    "strategy_directions",
    "strategy_elbows",
]
