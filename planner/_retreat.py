"""A hand's retreat along its own axis: the joint chain that draws the hand straight back.

A goal with the hand inside a narrow place (a shelf's compartment, a box's opening) can only be
left the way the hand came in: back along the hand's axis. Random joint-space steps from such a
configuration nearly all collide, so a search tree rooted there barely grows. The retreat gives
the tree that way out: configurations whose wrist and hand end (frames 6 and 7) both move back
along the wrist-to-hand-end direction, :data:`RETREAT_STEPS` steps up to :data:`RETREAT_SHARE`
of the hand's length, each step one damped least-squares correction of the arm's joints from a
finite-difference Jacobian of the two points (six equations, seven joints; the arm angle is left
to the least-squares solution). The chain is a proposal, not a promise: the search keeps only its
valid prefix.
"""

from __future__ import annotations

import numpy as np

from ._kinematics import HAND, WRIST
from ._layout import ARMS, JOINTS_PER_ARM
from ._model import RobotModel
from ._verification import arm_points

RETREAT_SHARE = 1.5
"""How far the hand retreats, as a multiple of its length (wrist to hand end)."""
RETREAT_STEPS = 6
"""Configurations of a retreat chain (one damped least-squares correction each)."""
JACOBIAN_STEP = 1e-6
"""Finite-difference step of the Jacobian, rad."""
DAMPING = 1e-2
"""Damping of the least-squares correction, as a share of the hand's length (model units): it
bounds the joint step near a singularity."""


def retreat(model: RobotModel, q: np.ndarray, arms: tuple[int, ...]) -> np.ndarray:
    """The retreat chain of the hands of ``arms`` from configuration ``q``.

    Args:
        model: the robot.
        q: shape (14,), rad.
        arms: the arms whose hands retreat (the others keep their joints).

    Returns:
        Shape (RETREAT_STEPS, 14), rad, within the position limits: the configurations after
        each step, in order away from ``q``.
    """
    q = np.asarray(q, dtype=float)
    limits = model.position_limits
    p = arm_points(model, q[None])[0]
    chain = np.repeat(q[None], RETREAT_STEPS, axis=0)
    for m in arms:
        wrist, hand = p[m, WRIST], p[m, HAND]
        length = float(np.linalg.norm(hand - wrist))
        if length == 0.0:
            continue
        back = -(hand - wrist) / length * (RETREAT_SHARE * length / RETREAT_STEPS)
        columns = ARMS[m]
        current = q.copy()
        target = np.concatenate([wrist, hand])
        for k in range(RETREAT_STEPS):
            target = target + np.tile(back, 2)
            current[columns] = _corrected(model, current, m, target, DAMPING * length)
            current[columns] = np.clip(current[columns], limits[columns, 0], limits[columns, 1])
            chain[k, columns] = current[columns]
    return chain


def _corrected(
    model: RobotModel, q: np.ndarray, arm: int, target: np.ndarray, damping: float
) -> np.ndarray:
    """Arm ``arm``'s joints (7,) rad after one damped least-squares step that moves its wrist
    and hand end (stacked, (6,), model units) towards ``target``."""
    columns = ARMS[arm]
    probes = np.repeat(q[None], JOINTS_PER_ARM + 1, axis=0)
    probes[1:, columns] += JACOBIAN_STEP * np.eye(JOINTS_PER_ARM)
    p = arm_points(model, probes)[:, arm, [WRIST, HAND]].reshape(JOINTS_PER_ARM + 1, 6)
    jacobian = ((p[1:] - p[0]) / JACOBIAN_STEP).T  # (6, 7)
    error = target - p[0]
    normal = jacobian @ jacobian.T + damping**2 * np.eye(6)
    return q[columns] + jacobian.T @ np.linalg.solve(normal, error)


__all__ = ["retreat"]
