"""Numerical inverse kinematics for the scenario generators (numpy only, nothing of the planner).

:func:`reach` moves one arm from a template configuration to put its wrist (frame-6 origin) and,
optionally, its hand end (frame-7 origin) at given world points, by damped least squares
(Levenberg-Marquardt) on the checker's own forward kinematics with a finite-difference Jacobian,
keeping every joint within its limits. Starting from the template, the solution stays near it
(same elbow side, similar arm angle). It is deterministic: the same inputs give the same bits.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from ._forward_kinematics import JOINTS_PER_ARM, frames

WRIST_FRAME, HAND_FRAME = 6, 7
ITERATIONS = 60
"""Most Levenberg-Marquardt steps."""
REACH_TOLERANCE = 1e-9
"""Dimensionless: the targets count as reached within this share of the arm's chain length."""
DAMPING = 1e-4
"""Dimensionless: the initial damping, as a share of the squared chain length."""
JACOBIAN_STEP = 1e-7
"""rad: the finite-difference step of the Jacobian."""


def _points(arm_doc: Mapping[str, Any], q: np.ndarray, with_hand: bool) -> np.ndarray:
    """Shape (N, 3 or 6): the wrist (and hand end) of configurations q (N, 7)."""
    chain = frames(arm_doc, q)
    wrist = chain[:, WRIST_FRAME, :3, 3]
    return np.concatenate([wrist, chain[:, HAND_FRAME, :3, 3]], 1) if with_hand else wrist


def reach(
    arm_doc: Mapping[str, Any],
    template: np.ndarray,
    wrist: np.ndarray,
    hand_end: np.ndarray | None = None,
) -> np.ndarray | None:
    """Joint positions (7,) rad near ``template`` (7,) with the wrist at ``wrist`` (3,) and the
    hand end at ``hand_end`` (3,) if given (world frame, model units), within the joint limits;
    ``None`` if the iteration does not get there (out of reach, or stuck at a limit)."""
    limits = np.asarray(arm_doc["position_limits"], dtype=float)
    dh = np.asarray(arm_doc["dh"], dtype=float)
    scale = float(np.sum(np.abs(dh[:, 0]) + np.abs(dh[:, 2])))
    shoulder = frames(arm_doc, np.zeros((1, JOINTS_PER_ARM)))[0, 2, :3, 3]
    if np.linalg.norm(np.asarray(wrist) - shoulder) > abs(dh[2, 2]) + abs(dh[4, 2]):
        return None  # beyond the stretched arm (an S-R-S chain: d_3 + d_5)
    with_hand = hand_end is not None
    target = np.concatenate([wrist, hand_end]) if with_hand else np.asarray(wrist, dtype=float)
    q = np.clip(np.asarray(template, dtype=float), limits[:, 0], limits[:, 1])
    damping = DAMPING * scale**2
    residual = _points(arm_doc, q[None], with_hand)[0] - target
    for _ in range(ITERATIONS):
        if np.linalg.norm(residual) <= REACH_TOLERANCE * scale:
            return q
        probes = q + np.vstack([np.zeros(JOINTS_PER_ARM), JACOBIAN_STEP * np.eye(JOINTS_PER_ARM)])
        values = _points(arm_doc, probes, with_hand)
        jacobian = ((values[1:] - values[0]) / JACOBIAN_STEP).T
        normal = jacobian.T @ jacobian + damping * np.eye(JOINTS_PER_ARM)
        step = np.linalg.solve(normal, -jacobian.T @ residual)
        candidate = np.clip(q + step, limits[:, 0], limits[:, 1])
        new_residual = _points(arm_doc, candidate[None], with_hand)[0] - target
        if np.linalg.norm(new_residual) < np.linalg.norm(residual):
            q, residual = candidate, new_residual
            damping = max(damping / 3.0, 1e-12 * scale**2)
        else:
            damping *= 4.0
    return q if np.linalg.norm(residual) <= REACH_TOLERANCE * scale else None


__all__ = [
    "DAMPING",
    "ITERATIONS",
    "JACOBIAN_STEP",
    "REACH_TOLERANCE",
    "reach",
]
