"""Tool-frame poses of a valid configuration of the default model, by the checker's own
kinematics: the poses that ik queries and pose goals of the tests ask for."""

from __future__ import annotations

import numpy as np
from twinarm.evaluation import _forward_kinematics as checker_fk
from twinarm.planner import preset

DRAWN = np.array([0.4, 0.6, 0.2, -1.3, 0.3, 0.9, 0.5, -0.4, 0.6, -0.2, -1.3, -0.3, 0.9, -0.5])
"""A valid configuration of the default model; its flange poses are the queries' poses."""


def quaternion(R: np.ndarray) -> list[float]:
    """[x, y, z, w] of a rotation matrix whose trace is above -1 (true of DRAWN's flanges)."""
    w = 0.5 * np.sqrt(1.0 + np.trace(R))
    return [
        (R[2, 1] - R[1, 2]) / (4 * w),
        (R[0, 2] - R[2, 0]) / (4 * w),
        (R[1, 0] - R[0, 1]) / (4 * w),
        w,
    ]


def poses() -> list[tuple[list[float], list[float]]]:
    """Per arm, (position, quaternion) of DRAWN's flange by the checker's kinematics."""
    document = preset().to_document()
    out = []
    for i, arm in enumerate(document["arms"]):
        flange = checker_fk.frames(arm, DRAWN[7 * i : 7 * i + 7])[0, 7]
        out.append((flange[:3, 3].tolist(), [float(v) for v in quaternion(flange[:3, :3])]))
    return out
