"""The hands' retreat (planner/_retreat.py), judged by the checker's own kinematics."""

from __future__ import annotations

import numpy as np
from twinarm.evaluation import checker as oracle
from twinarm.planner import preset
from twinarm.planner._retreat import RETREAT_SHARE, RETREAT_STEPS, retreat

ALONG_TOLERANCE = 0.01
"""Share of the retreat distance by which the wrist and the hand end may miss their targets (the
damped least squares converges within a few steps, not exactly)."""


def _points(document: dict, q: np.ndarray, m: int) -> np.ndarray:
    """Wrist and hand end (2, 3) of arm m at q (14,), by the checker's DH frames."""
    return oracle.arm_points(document["arms"][m], q[7 * m : 7 * m + 7])[0, 3:5]


def test_both_points_move_straight_back_along_the_hand_axis() -> None:
    model = preset("default")
    document = model.to_document()
    q = np.array([0.3, 0.6, 0.1, -1.2, 0.2, 0.8, 0.0, -0.3, 0.6, -0.1, -1.2, -0.2, 0.8, 0.0])
    chain = retreat(model, q, (0, 1))
    assert chain.shape == (RETREAT_STEPS, 14)
    for m in range(2):
        before = _points(document, q, m)
        axis = before[1] - before[0]
        length = float(np.linalg.norm(axis))
        wanted = -axis / length * RETREAT_SHARE * length
        after = _points(document, chain[-1], m)
        assert np.abs(after - before - wanted).max() <= ALONG_TOLERANCE * RETREAT_SHARE * length
        steps = [float(np.linalg.norm(_points(document, c, m)[0] - before[0])) for c in chain]
        assert np.all(np.diff(steps) > 0)  # every step further back


def test_only_the_named_arms_retreat_and_the_limits_hold() -> None:
    model = preset("paper")
    q = np.zeros(14)
    chain = retreat(model, q, (1,))
    assert np.array_equal(chain[:, :7], np.zeros((RETREAT_STEPS, 7)))
    limits = model.position_limits
    assert np.all((chain >= limits[:, 0]) & (chain <= limits[:, 1]))
