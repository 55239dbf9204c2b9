"""The scenario families' validity and crossing goals for version-1 model documents (the
collision model before the world: link axes at least ``safety_distance`` apart, no self-collision,
no surroundings), kept exactly as they were so that suites of version-1 models (stored suites,
pinned seeds) come out bit for bit as before. Version-2 documents use :mod:`.scenarios`' world.

Both functions take the planner's :class:`~twinarm.planner.RobotModel` of the document.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from twinarm.planner import PlanningError, RobotModel
from twinarm.planner._geometry import norm, unit
from twinarm.planner._inverse_kinematics import arm_angle, branches_of, elbow_at_arm_angle, solve
from twinarm.planner._kinematics import HAND, WRIST
from twinarm.planner._layout import JOINT_COUNT
from twinarm.planner._verification import (
    arm_points,
    hand_direction_cosines,
    least_hand_cosines,
    link_distances,
)


def rejection(
    model: RobotModel,
    q: np.ndarray,
    reach_share: float,
    *,
    axis_distance: float,
    shared_workspace: bool = True,
) -> str | None:
    """Why configurations q (14,), rad, are not valid, or ``None``: limits, hand-forearm limits,
    both wrists within ``reach_share`` of both shoulders' reach (if ``shared_workspace``), the
    16 link axis distances at least ``axis_distance`` (the document's version 1
    ``safety_distance``, model units; the loaded model's ``safety_distance`` is a surface gap)."""
    limits = model.position_limits
    outside = np.flatnonzero((q < limits[:, 0]) | (q > limits[:, 1]))
    if outside.size:
        return "joint outside its limits"
    p = arm_points(model, q[None])[0]
    cosines = hand_direction_cosines(p[None])[0]
    for arm, cosine, least in zip(model.arms, cosines, least_hand_cosines(model), strict=True):
        if cosine < least:
            limit = math.degrees(arm.min_hand_forearm_angle or 0.0)
            return f"arm {arm.name!r}: hand-forearm angle below {limit:.6g} deg"
    for arm in model.arms if shared_workspace else ():
        reach = reach_share * (arm.upper_arm + arm.forearm)
        if np.any(norm(p[:, WRIST] - arm.shoulder) > reach):
            return "wrist outside the shared workspace"
    if float(link_distances(p[None])[0].min()) < axis_distance:
        return "links closer than the safety distance"
    return None


def wrist_closest_approach(model: RobotModel, start: np.ndarray, goal: np.ndarray) -> float:
    """Least wrist distance, model units, while both wrists move on straight lines from their
    start to their goal points over one shared time."""
    p = arm_points(model, np.stack([start, goal]))
    r0 = p[0, 1, WRIST] - p[0, 0, WRIST]
    rate = (p[1, 1, WRIST] - p[1, 0, WRIST]) - r0
    rate2 = float(rate @ rate)
    u = 0.0 if rate2 == 0.0 else min(max(-float(r0 @ rate) / rate2, 0.0), 1.0)
    return float(norm(r0 + u * rate))


def crossing_goal(
    sampler: Any, model: RobotModel, start: np.ndarray, *, axis_distance: float
) -> np.ndarray | None:
    """A valid goal (14,) whose wrists cross the start's (through points less than
    ``axis_distance`` apart, model units), by the planner's closed-form inverse kinematics, or
    ``None`` (the reason recorded on ``sampler``: a :class:`.scenarios._Sampler`)."""
    from .scenarios import CROSSING_GAP_SHARE, CROSSING_INSTANT, MEETING_SCATTER, _in_ball

    template = sampler.draw()
    p = arm_points(model, np.stack([start, template]))
    s = p[0, :, WRIST]
    separation = float(norm(s[1] - s[0]))
    meeting = (s[0] + s[1]) / 2 + _in_ball(sampler.rng, MEETING_SCATTER * separation)
    gap = _in_ball(sampler.rng, CROSSING_GAP_SHARE * axis_distance / 2)
    u = sampler.rng.uniform(*CROSSING_INSTANT)
    targets = (meeting + gap, meeting - gap)
    goal = np.empty(JOINT_COUNT)
    for i, arm in enumerate(model.arms):
        own = slice(7 * i, 7 * i + 7)
        wrist = (s[i] + (targets[i] - s[i]) / u)[None]
        psi = arm_angle(arm, template[None, own])
        hand = unit(p[1, i, HAND] - p[1, i, WRIST])[None]
        try:
            elbow = elbow_at_arm_angle(arm, wrist, psi)
        except PlanningError:
            sampler.reject("crossing goal: wrist out of the arm's reach")
            return None
        goal[own] = solve(
            arm,
            elbow,
            wrist,
            hand,
            template[None, 7 * i + 6],
            branches_of(arm, template[own]),
            template[own],
        )[0]
    # Each joint's value nearest the template (IK returns first joints of pairs in (-pi, pi]).
    goal = template + np.angle(np.exp(1j * (goal - template)))
    reason = sampler.validity.rejection(goal)
    if reason is not None:
        sampler.reject(f"crossing goal: {reason}")
        return None
    return goal


__all__ = [
    "crossing_goal",
    "rejection",
    "wrist_closest_approach",
]
