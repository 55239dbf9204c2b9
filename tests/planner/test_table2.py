"""Table II of the paper, reproduced by the three stages (with the erratum of design section 1).

Inputs are Table I (second start wrist (100, 80, -10), the erratum). Stage 1 runs with the
paper's r_t = 10 as push distance and a threshold a hair below it, 10 (1 - 1e-5): with threshold
== push distance the recursion never ends (the sub-segments into a push dip to 9.95, see
test_wrists.py). The expected numbers are the paper's, typed in from Table II (2 decimals).

Not consistent in the paper: the z components of P_e,e. The printed second goal elbow
(25.88, 29.96, 6.11) is 80.18 from its shoulder (100, 0, 0), not s = 80, and the printed pair's
z differ (0.14 vs 6.11) although the goal is mirror-symmetric about x = 50; only x and y are
checked (the strategy's z is the same for both arms, as the symmetry demands).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from twinarm.evaluation import checker
from twinarm.planner import preset
from twinarm.planner._elbows import strategy_elbows
from twinarm.planner._hands import side_of, strategy_hand
from twinarm.planner._wrists import WristPath, plan_wrists

TABLE = 0.01
"""Model units: Table II is printed to 2 decimals (so |error| <= 0.005, allowed 0.01)."""
MODEL = preset("paper")
ARMS = MODEL.arms
HAND_LENGTH = 20.0
"""Table I: h_i."""
R_T = 10.0
"""Table I: r_t."""

# Table I (erratum: second start wrist z = -10).
START_WRISTS = np.array([[0.0, 80.0, -10.0], [100.0, 80.0, -10.0]])
GOAL_WRISTS = np.array([[100.0, 100.0, 10.0], [0.0, 100.0, 10.0]])
START_ELBOWS = np.array([[-66.06, 44.77, -5.60], [166.06, 44.77, -5.60]])
START_HANDS = np.array([[0.0, 82.48, 9.85], [100.0, 77.52, 29.85]])
GOAL_HANDS = np.array([[100.0, 101.99, -9.90], [0.0, 98.01, 29.90]])
# Table II.
P_E_M = np.array([[-24.02, 75.76, 9.11], [122.87, 76.27, -7.73]])
P_W_M = np.array([[50.00, 86.46, 3.54], [50.00, 93.54, -3.54]])
P_H_M = np.array([[51.28, 87.99, 23.44], [49.23, 95.13, -23.46]])
P_E_E = np.array([[74.12, 29.96, 0.14], [25.88, 29.96, 6.11]])


def stage_one() -> WristPath:
    return plan_wrists(
        START_WRISTS, GOAL_WRISTS, R_T * (1 - 1e-5), ARMS[1].shoulder - ARMS[0].shoulder, R_T
    )


def at_push() -> tuple[np.ndarray, np.ndarray]:
    """Wrists and strategy elbows (each (1, 2, 3)) at the first push, t = 0.5."""
    path = stage_one()
    k = int(np.flatnonzero(path.times == 0.5)[0])
    wrists = path.points[k : k + 1]
    return wrists, strategy_elbows(ARMS, wrists)


def test_first_push_is_at_one_half_and_gives_p_w_m() -> None:
    """The lines meet at t = 0.5 (test_wrists.py), so the first push is there, along
    v1 x v2 (eq. 10-12)."""
    path = stage_one()
    assert 0.5 in path.times.tolist()
    wrists, _ = at_push()
    np.testing.assert_allclose(wrists[0], P_W_M, atol=TABLE)


def test_p_e_m() -> None:
    _, elbows = at_push()
    np.testing.assert_allclose(elbows[0], P_E_M, atol=TABLE)


def test_p_h_m() -> None:
    wrists, elbows = at_push()
    for i in range(2):
        j = 1 - i
        other = (ARMS[j].shoulder, elbows[:, j], wrists[:, j])
        side = float(side_of(wrists[:, i], *other)[0])
        hand = strategy_hand(elbows[:, i], wrists[:, i], *other, side)
        np.testing.assert_allclose(wrists[0, i] + HAND_LENGTH * hand[0], P_H_M[i], atol=TABLE)


def test_p_e_e_x_and_y() -> None:
    elbows = strategy_elbows(ARMS, GOAL_WRISTS[None])[0]
    np.testing.assert_allclose(elbows[:, :2], P_E_E[:, :2], atol=TABLE)


def test_p_e_e_z_is_not_consistent_in_the_paper() -> None:
    """The documented inconsistency: the printed second goal elbow is not s = 80 from its
    shoulder, and the strategy (mirror-symmetric) gives both arms the same z."""
    assert np.linalg.norm(P_E_E[1] - [100.0, 0.0, 0.0]) == pytest.approx(80.18, abs=TABLE)
    elbows = strategy_elbows(ARMS, GOAL_WRISTS[None])[0]
    assert elbows[0, 2] == pytest.approx(elbows[1, 2], abs=1e-9)
    for i in range(2):
        assert np.linalg.norm(elbows[i] - ARMS[i].shoulder) == pytest.approx(80.0, abs=1e-9)


def test_start_elbows_of_table_one_are_the_strategys() -> None:
    """Table I's start elbows are already where stage 2 puts them (no transfer needed)."""
    elbows = strategy_elbows(ARMS, START_WRISTS[None])[0]
    np.testing.assert_allclose(elbows, START_ELBOWS, atol=TABLE)


def test_table_one_hands_are_the_strategys_with_the_push_sides() -> None:
    """Table I's start and goal hands are stage 3's hands with eq. 23's sides taken at the push
    (and kept), except the start hand of the second arm, whose z is printed as +29.85: with the
    erratum wrist that hand would be 39.9 from its wrist, not h = 20; -29.85 is 20 away and is
    the strategy's value. (Eq. 23 at the goal itself would flip the second hand.)"""
    wrists, elbows = at_push()
    sides = [
        float(side_of(wrists[:, i], ARMS[1 - i].shoulder, elbows[:, 1 - i], wrists[:, 1 - i])[0])
        for i in range(2)
    ]
    assert math.dist(START_HANDS[1], START_WRISTS[1]) == pytest.approx(39.93, abs=TABLE)
    corrected_start = START_HANDS.copy()
    corrected_start[1, 2] = -29.85
    for points, hands in ((START_WRISTS, corrected_start), (GOAL_WRISTS, GOAL_HANDS)):
        w = points[None]
        e = strategy_elbows(ARMS, w)
        for i in range(2):
            j = 1 - i
            h = strategy_hand(e[:, i], w[:, i], ARMS[j].shoulder, e[:, j], w[:, j], sides[i])
            np.testing.assert_allclose(w[0, i] + HAND_LENGTH * h[0], hands[i], atol=TABLE)


def test_the_strategys_goal_elbows_make_the_upper_arms_intersect() -> None:
    """A finding, not a reproduction: at the goal the wrists (100, 100, 10) and (0, 100, 10)
    mirror each other about x = 50, so do the strategy's elbows (x and y of P_e,e, same z), and
    the two upper arms (shoulder to elbow) cross at x = 50: the goal the strategy implies is a
    collision, whatever the link radius."""
    elbows = strategy_elbows(ARMS, GOAL_WRISTS[None])[0]
    shoulders = np.array([[0.0, 0.0, 0.0], [100.0, 0.0, 0.0]])
    distance, _, _ = checker.segment_distance(shoulders[0], elbows[0], shoulders[1], elbows[1])
    assert float(distance) < 1e-9
