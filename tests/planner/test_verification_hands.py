"""verification.check_hands: the model's own hand-forearm limit, agreeing with the checker."""

from __future__ import annotations

import math

import numpy as np
import pytest
from twinarm.evaluation import checker
from twinarm.planner import PlanningError, RobotModel, preset
from twinarm.planner._errors import OUT_OF_LIMITS
from twinarm.planner._verification import arm_points, check_hands

LIMIT = 1.2
"""rad (68.75 deg): a hand-forearm limit other than the paper's, set on the right arm only."""


def _limited_iiwa() -> RobotModel:
    document = preset("dual-iiwa14").to_document()
    document["arms"][1]["min_hand_forearm_angle"] = LIMIT
    return RobotModel.from_document(document)


def _postures(q6_left: np.ndarray, q6_right: np.ndarray) -> np.ndarray:
    """Shape (N, 14): arms upright, joint 6 of each arm as given (rad)."""
    q = np.zeros((len(q6_left), 14))
    q[:, 5], q[:, 12] = q6_left, q6_right
    return q


def test_only_the_arm_with_a_limit_is_checked_and_the_checker_agrees() -> None:
    """Joint 6 turns the hand from the forearm direction by |q6| on the iiwa, so the hand-forearm
    angle is pi - |q6|: below 1.2 rad beyond |q6| = pi - 1.2 = 1.94 rad (within +-120 deg)."""
    model = _limited_iiwa()
    document = model.to_document()
    q6 = np.linspace(-2.09, 2.09, 301)
    angles = checker.hand_forearm_angle(document["arms"][1], _postures(q6, q6)[:, 7:])
    time = np.arange(len(q6)) * 0.01
    for k in range(len(q6)):
        q = _postures(q6[k : k + 1], q6[k : k + 1])
        expected = angles[k] >= LIMIT
        try:
            check_hands(model, time[k : k + 1], arm_points(model, q))
            accepted = True
        except PlanningError:
            accepted = False
        if abs(angles[k] - LIMIT) > 1e-9:
            assert accepted == expected, q6[k]
    # The left arm sets no limit: its hand folded to 0.05 rad is accepted.
    check_hands(model, np.zeros(1), arm_points(model, _postures(np.array([2.09]), np.zeros(1))))


def test_the_error_names_the_arm_the_angle_and_the_limit() -> None:
    model = _limited_iiwa()
    q = _postures(np.zeros(3), np.array([0.0, 1.0, 2.0]))
    with pytest.raises(PlanningError) as caught:
        check_hands(model, np.array([0.0, 0.5, 1.0]), arm_points(model, q))
    angle = math.degrees(math.pi - 2.0)
    assert caught.value.code == OUT_OF_LIMITS
    assert caught.value.message == (
        f"arm 'right': hand-forearm angle {angle:.3f} deg at t = 1.000 s is below "
        f"{math.degrees(LIMIT):.6g} deg"
    )
    assert caught.value.detail["arm"] == "right"
    assert caught.value.detail["limit"] == pytest.approx(math.degrees(LIMIT))
    assert caught.value.detail["angle"] == pytest.approx(angle)


def test_the_paper_limit_is_the_old_right_angle_rule() -> None:
    """pi/2 is dot(forearm, hand) >= 0: q6 = 90 deg is on the limit and passes, 90.001 does
    not (the paper's joint 6 allows +-100 deg)."""
    model = preset("paper")
    on_limit = _postures(np.array([math.pi / 2]), np.zeros(1))
    check_hands(model, np.zeros(1), arm_points(model, on_limit))
    beyond = _postures(np.array([math.radians(90.001)]), np.zeros(1))
    with pytest.raises(PlanningError) as caught:
        check_hands(model, np.zeros(1), arm_points(model, beyond))
    assert caught.value.message == (
        "arm 'first': hand-forearm angle 89.999 deg at t = 0.000 s is below 90 deg"
    )
