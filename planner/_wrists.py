"""Stage 1 of the paper (eq. 1-12): straight wrist lines, pushed apart at their closest approach.

Both wrists move on straight lines over a shared conditional time ``t`` in [0, 1]. On a segment,
the squared wrist distance is a quadratic in ``t`` (eq. 3), so its minimum is found in closed
form (eq. 4). Where it is below the push distance, both wrists are pushed apart at that instant
from their midpoint (eq. 8-9), to half the push distance each; where they coincide, along
``n = v_1 x v_2`` (eq. 10-12); where they coincide and move in parallel, along the shoulder
line's component perpendicular to the motion. The check then recurses on both sub-segments.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._errors import NO_COLLISION_FREE_PATH, PlanningError
from ._geometry import any_perpendicular, norm, perpendicular_part, smoothstep, unit

MAX_PUSH_DEPTH = 6
"""Deepest recursion of the push: at most 2**6 - 1 = 63 pushes per plan."""
COINCIDENT_DISTANCE = 1e-9
"""Wrist distance (model units, relative to the push distance) below which eq. 10-12 apply."""
DISTANCE_TOLERANCE = 1e-9
"""Relative slack on the push distance, so that a pushed point is not pushed again."""
INTERIOR = 1e-9
"""Closest approaches closer than this to a segment end (in t) are the end itself."""


@dataclass(frozen=True)
class WristPath:
    """The wrists' polygonal paths over the conditional time.

    Attributes:
        times: shape (K,), increasing from 0 to 1: the terminal and intermediate points.
        points: shape (K, 2, 3): wrist of each arm at each time, world frame.
        pushes: the number of pushes made.
        blend_share: 0 for sharp corners at the intermediate points (the motion stops there);
            else each corner is blended (C2) within this share of the shorter adjacent segment
            (in t) of it, as :mod:`._polyline` blends joint-space corners, and the wrists pass
            the intermediate points without stopping.
    """

    times: np.ndarray
    points: np.ndarray
    pushes: int
    blend_share: float = 0.0

    @property
    def breakpoints(self) -> np.ndarray:
        """Conditional times (B,) at which the motion is at rest."""
        return self.times if self.blend_share <= 0.0 else self.times[[0, -1]]

    def at(self, t: np.ndarray) -> np.ndarray:
        """Wrist points (N, 2, 3) at conditional times t (N,): linear between the intermediate
        points, blended around them where ``blend_share`` is positive."""
        times = self.times
        k = np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 2)
        t0, t1 = times[k], times[k + 1]
        u = ((t - t0) / (t1 - t0))[:, None, None]
        linear = self.points[k] * (1.0 - u) + self.points[k + 1] * u
        if self.blend_share <= 0.0 or len(times) < 3:
            return linear
        spans = np.diff(times)
        rates = np.diff(self.points, axis=0) / spans[:, None, None]  # (K - 1, 2, 3)
        radii = self.blend_share * np.minimum(spans[:-1], spans[1:])  # (K - 2,)
        corner = np.abs(t[:, None] - times[None, 1:-1]).argmin(axis=1)
        offset = t - times[corner + 1]
        radius = radii[corner]
        inside = np.abs(offset) < radius
        mix = smoothstep((offset + radius) / (2.0 * radius))[:, None, None]
        blended = self.points[corner + 1] + offset[:, None, None] * (
            (1.0 - mix) * rates[corner] + mix * rates[corner + 1]
        )
        return np.where(inside[:, None, None], blended, linear)


def moving_points_closest_approach(
    a1: np.ndarray, b1: np.ndarray, a2: np.ndarray, b2: np.ndarray
) -> tuple[float, float]:
    """Closest approach of two points moving linearly, a_i -> b_i, over u in [0, 1] (eq. 2-4).

    Returns:
        (u, distance): the instant and the distance at the minimum of ``|p_2(u) - p_1(u)|``.
    """
    start = a2 - a1
    rate = (b2 - b1) - start
    rate2 = float(rate @ rate)
    u = 0.0 if rate2 == 0.0 else min(max(-float(start @ rate) / rate2, 0.0), 1.0)
    return u, float(norm(start + u * rate))


def _into_shells(wrists: np.ndarray, shoulders: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """Wrist points (2, 3) moved radially from their shoulders (2, 3) into [inner, outer]
    distance (radii (2, 2), model units)."""
    arm = wrists - shoulders
    distance = norm(arm)
    clamped = np.clip(distance, radii[:, 0], radii[:, 1])
    scale = np.where(distance > 0.0, clamped / np.where(distance > 0.0, distance, 1.0), 1.0)
    return shoulders + arm * scale[:, None]


def push(
    p1: np.ndarray,
    p2: np.ndarray,
    v1: np.ndarray,
    v2: np.ndarray,
    distance: float,
    shoulder_line: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Push two wrist points apart from their midpoint to ``distance`` (eq. 8-12).

    Args:
        p1, p2: shape (3,), the problem points.
        v1, v2: shape (3,), the wrists' velocities on the segment (for eq. 10).
        distance: the separation to restore, model units (the paper's r_t).
        shoulder_line: shape (3,), from the first shoulder to the second (degenerate case).

    Returns:
        The intermediate points of the first and second wrist.
    """
    centre = (p1 + p2) / 2.0
    gap = p1 - centre
    if norm(gap) > COINCIDENT_DISTANCE * distance:
        direction = unit(gap)
    else:
        n = np.cross(v1, v2)
        if norm(n) > COINCIDENT_DISTANCE * max(float(norm(v1) * norm(v2)), 1.0):
            direction = unit(n)
        else:
            motion = unit(v1 - v2) if norm(v1 - v2) > 0 else unit(v1)
            side = (
                -perpendicular_part(shoulder_line, motion) if norm(motion) > 0 else -shoulder_line
            )
            direction = unit(side) if norm(side) > 0 else any_perpendicular(motion)
    return centre + direction * distance / 2.0, centre - direction * distance / 2.0


def plan_wrists(
    start: np.ndarray,
    goal: np.ndarray,
    threshold: float,
    shoulder_line: np.ndarray,
    push_distance: float | None = None,
    shells: tuple[np.ndarray, np.ndarray] | None = None,
) -> WristPath:
    """Stage 1: the wrists' paths.

    A push restores exactly ``push_distance`` at the corner, but the straight sub-segments into
    that corner dip slightly below it (their closest approach is just before the corner), so
    a push distance equal to the threshold would recurse without end: the paper's example dips
    to 9.99995 for r_t = 10. The product therefore pushes a little beyond the threshold.

    Args:
        start, goal: shape (2, 3), the wrists at t = 0 and t = 1.
        threshold: the least wrist separation to keep, model units (the paper's r_t).
        shoulder_line: shape (3,), first shoulder to second.
        push_distance: the separation a push restores, >= threshold (default: threshold).
        shells: optional ``(shoulders (2, 3), radii (2, 2))``: each arm's shoulder point and the
            least and largest shoulder-wrist distance its joint limits allow. A pushed wrist
            outside its shell is moved radially back onto it (not in the paper: its pushes can
            move a wrist where the elbow joint cannot follow); the recursion then checks the
            sub-segments as usual.

    Raises:
        PlanningError: ``NO_COLLISION_FREE_PATH`` when the recursion reaches
            :data:`MAX_PUSH_DEPTH` without separating the wrists.
    """
    distance = threshold if push_distance is None else max(push_distance, threshold)
    nodes: list[tuple[float, np.ndarray]] = []
    pushes = 0

    def refine(t0: float, w0: np.ndarray, t1: float, w1: np.ndarray, depth: int) -> None:
        """Append the intermediate points strictly inside (t0, t1), in order."""
        nonlocal pushes
        u, gap = moving_points_closest_approach(w0[0], w1[0], w0[1], w1[1])
        if gap >= threshold * (1.0 - DISTANCE_TOLERANCE) or not INTERIOR < u < 1.0 - INTERIOR:
            return
        tc = t0 + u * (t1 - t0)
        if depth >= MAX_PUSH_DEPTH:
            raise PlanningError(
                NO_COLLISION_FREE_PATH,
                f"stage 1: the wrists are {gap:.6g} apart at t = {tc:.6g}, below {threshold:.6g}, "
                f"after {MAX_PUSH_DEPTH} levels of pushing",
                {"stage": "wrists", "t": tc, "distance": gap},
            )
        pc = w0 + u * (w1 - w0)
        velocity = (w1 - w0) / (t1 - t0)
        middle = np.array(push(pc[0], pc[1], velocity[0], velocity[1], distance, shoulder_line))
        if shells is not None:
            middle = _into_shells(middle, *shells)
        pushes += 1
        refine(t0, w0, tc, middle, depth + 1)
        nodes.append((tc, middle))
        refine(tc, middle, t1, w1, depth + 1)

    nodes.append((0.0, start))
    refine(0.0, start, 1.0, goal, 0)
    nodes.append((1.0, goal))
    return WristPath(
        times=np.array([t for t, _ in nodes]), points=np.array([w for _, w in nodes]), pushes=pushes
    )


__all__ = [
    "COINCIDENT_DISTANCE",
    "DISTANCE_TOLERANCE",
    "INTERIOR",
    "MAX_PUSH_DEPTH",
    "WristPath",
    "moving_points_closest_approach",
    "plan_wrists",
    "push",
]
