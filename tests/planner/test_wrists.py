"""Stage 1 (paper eq. 1-12): closest approach of two straight wrist lines and the push."""

from __future__ import annotations

import math

import numpy as np
import pytest
from twinarm.planner import PlanningError
from twinarm.planner._errors import NO_COLLISION_FREE_PATH
from twinarm.planner._wrists import (
    MAX_PUSH_DEPTH,
    moving_points_closest_approach,
    plan_wrists,
    push,
)

DISTANCE_TOLERANCE = 1e-9
"""Model units: closed-form distances vs hand-derived ones."""
SCAN_SAMPLES = 100_001
"""Dense samples of u in [0, 1] for the brute-force closest approach."""
SCAN_TOLERANCE = 1e-6
"""Model units: the closed form may only beat the dense scan, and by at most this much more than
the scan's resolution error (the lines below are ~100 long, the scan step 1e-5)."""
SHOULDER_LINE = np.array([100.0, 0.0, 0.0])
"""The paper's first shoulder to second shoulder."""
PAPER_START = np.array([[0.0, 80.0, -10.0], [100.0, 80.0, -10.0]])
"""Table I start wrists, with the erratum of design section 1 for the second."""
PAPER_GOAL = np.array([[100.0, 100.0, 10.0], [0.0, 100.0, 10.0]])


def scanned_minimum(
    a1: np.ndarray, b1: np.ndarray, a2: np.ndarray, b2: np.ndarray
) -> tuple[float, float]:
    u = np.linspace(0.0, 1.0, SCAN_SAMPLES)[:, None]
    d = np.linalg.norm((a2 + u * (b2 - a2)) - (a1 + u * (b1 - a1)), axis=1)
    k = int(d.argmin())
    return float(u[k, 0]), float(d[k])


def dense_separation(times: np.ndarray, points: np.ndarray, per_segment: int = 2001) -> float:
    """Least wrist distance along the polygon, sampled densely on every segment."""
    least = math.inf
    for k in range(len(times) - 1):
        u = np.linspace(0.0, 1.0, per_segment)[:, None]
        w1 = points[k, 0] + u * (points[k + 1, 0] - points[k, 0])
        w2 = points[k, 1] + u * (points[k + 1, 1] - points[k, 1])
        least = min(least, float(np.linalg.norm(w2 - w1, axis=1).min()))
    return least


def test_closest_approach_matches_a_dense_scan() -> None:
    rng = np.random.default_rng(2024)
    for _ in range(200):
        a1, b1, a2, b2 = rng.uniform(-100, 100, size=(4, 3))
        u, distance = moving_points_closest_approach(a1, b1, a2, b2)
        _, d_scan = scanned_minimum(a1, b1, a2, b2)
        assert 0.0 <= u <= 1.0
        assert distance <= d_scan + DISTANCE_TOLERANCE
        assert distance >= d_scan - SCAN_TOLERANCE
        # The distance reported is the distance at the instant reported.
        gap = (a2 + u * (b2 - a2)) - (a1 + u * (b1 - a1))
        assert float(np.linalg.norm(gap)) == pytest.approx(distance, abs=DISTANCE_TOLERANCE)


def test_closest_approach_of_the_paper_lines_is_a_meeting_at_one_half() -> None:
    """Relative position (100, 0, 0) + t (-200, 0, 0): they meet at t = 1/2."""
    u, distance = moving_points_closest_approach(
        PAPER_START[0], PAPER_GOAL[0], PAPER_START[1], PAPER_GOAL[1]
    )
    assert u == pytest.approx(0.5, abs=1e-15)
    assert distance == pytest.approx(0.0, abs=DISTANCE_TOLERANCE)


def test_closest_approach_clamps_to_the_segment() -> None:
    """Receding points: the minimum over [0, 1] is at u = 0."""
    u, distance = moving_points_closest_approach(
        np.zeros(3), np.array([-10.0, 0, 0]), np.array([5.0, 0, 0]), np.array([15.0, 0, 0])
    )
    assert (u, distance) == (0.0, pytest.approx(5.0))


def test_equal_velocities_keep_the_start_distance() -> None:
    u, distance = moving_points_closest_approach(
        np.zeros(3), np.ones(3), np.array([3.0, 4.0, 0.0]), np.array([4.0, 5.0, 1.0])
    )
    assert (u, distance) == (0.0, pytest.approx(5.0))


def test_no_push_when_the_wrists_stay_apart() -> None:
    start = np.array([[0.0, 80.0, 0.0], [100.0, 80.0, 0.0]])
    goal = np.array([[30.0, 100.0, 0.0], [70.0, 100.0, 0.0]])  # never closer than 40
    path = plan_wrists(start, goal, 10.0, SHOULDER_LINE)
    assert path.pushes == 0
    np.testing.assert_array_equal(path.times, [0.0, 1.0])
    np.testing.assert_array_equal(path.points, np.stack([start, goal]))


def test_push_from_the_midpoint_restores_the_distance() -> None:
    """Eq. 8-9: each point moves along its offset from the midpoint to r_t / 2 from it."""
    p1, p2 = np.array([10.0, 0.0, 0.0]), np.array([13.0, 4.0, 0.0])  # 5 apart
    m1, m2 = push(p1, p2, np.zeros(3), np.zeros(3), 10.0, SHOULDER_LINE)
    centre = np.array([11.5, 2.0, 0.0])
    np.testing.assert_allclose(m1, centre + 5.0 * np.array([-0.6, -0.8, 0.0]), atol=1e-12)
    np.testing.assert_allclose(m2, centre + 5.0 * np.array([0.6, 0.8, 0.0]), atol=1e-12)


def test_coincident_wrists_are_pushed_along_v1_cross_v2() -> None:
    """Eq. 10-12: p_w1,m = p_wpc + n / |n| r_t / 2, p_w2,m = p_wpc - n / |n| r_t / 2."""
    p = np.array([50.0, 90.0, 0.0])
    v1, v2 = np.array([100.0, 20.0, 20.0]), np.array([-100.0, 20.0, 20.0])
    n = np.array([0.0, -4000.0, 4000.0])  # v1 x v2 by hand
    m1, m2 = push(p, p.copy(), v1, v2, 10.0, SHOULDER_LINE)
    np.testing.assert_allclose(m1, p + 5.0 * n / np.linalg.norm(n), atol=1e-12)
    np.testing.assert_allclose(m2, p - 5.0 * n / np.linalg.norm(n), atol=1e-12)


def test_parallel_coincident_wrists_are_pushed_off_the_shoulder_line() -> None:
    """Degenerate eq. 10 (v1 x v2 = 0): each wrist goes back towards its own shoulder's side,
    along the shoulder line's part perpendicular to the relative motion."""
    p = np.array([50.0, 60.0, 0.0])
    for v1, v2 in (
        (np.array([0.0, 1.0, 0.0]), np.array([0.0, -1.0, 0.0])),  # head on
        (np.array([0.0, 3.0, 4.0]), np.array([0.0, 3.0, 4.0])),  # together
        (np.zeros(3), np.zeros(3)),
    ):  # at rest
        m1, m2 = push(p, p.copy(), v1, v2, 10.0, SHOULDER_LINE)
        np.testing.assert_allclose(m1, p - np.array([5.0, 0.0, 0.0]), atol=1e-12)
        np.testing.assert_allclose(m2, p + np.array([5.0, 0.0, 0.0]), atol=1e-12)


def test_parallel_coincident_along_the_shoulder_line_still_separates() -> None:
    p = np.array([50.0, 0.0, 0.0])
    m1, m2 = push(p, p.copy(), np.array([1.0, 0, 0]), np.array([-1.0, 0, 0]), 10.0, SHOULDER_LINE)
    assert float(np.linalg.norm(m2 - m1)) == pytest.approx(10.0, abs=DISTANCE_TOLERANCE)
    assert abs(float((m2 - m1) @ [1.0, 0.0, 0.0])) < DISTANCE_TOLERANCE  # across the motion


def test_sub_segments_into_a_push_dip_below_it() -> None:
    """Why push_distance must exceed the threshold (plan_wrists docstring). Into the paper's
    corner the relative position runs (100, 0, 0) -> e = (0, 5 sqrt 2, -5 sqrt 2), |e| = 10; its
    least norm is sqrt(100 - (e . d)^2 / |d|^2) with d = e - (100, 0, 0): e . d = 100,
    |d|^2 = 10100, so 9.950372 at u = 10000 / 10100 (not 9.99995 as the docstring says)."""
    e = np.array([0.0, 5.0 * math.sqrt(2), -5.0 * math.sqrt(2)])
    middle = np.array([[50.0, 90.0, 0.0] + e / -2, [50.0, 90.0, 0.0] + e / 2])
    u, distance = moving_points_closest_approach(
        PAPER_START[0], middle[0], PAPER_START[1], middle[1]
    )
    assert u == pytest.approx(10000 / 10100, abs=1e-12)
    assert distance == pytest.approx(math.sqrt(100 - 100**2 / 10100), abs=DISTANCE_TOLERANCE)


def test_threshold_equal_to_push_distance_hits_the_recursion_bound() -> None:
    with pytest.raises(PlanningError) as caught:
        plan_wrists(PAPER_START, PAPER_GOAL, 10.0, SHOULDER_LINE, 10.0)
    assert caught.value.code == NO_COLLISION_FREE_PATH
    assert caught.value.message.startswith("stage 1: the wrists are ")
    assert caught.value.message.endswith(f", below 10, after {MAX_PUSH_DEPTH} levels of pushing")
    assert caught.value.detail["stage"] == "wrists"
    assert caught.value.detail["distance"] < 10.0


@pytest.mark.parametrize(("threshold", "push_distance"), [(10 * (1 - 1e-5), 10.0), (10.0, 10.5)])
def test_returned_polygon_keeps_the_threshold(threshold: float, push_distance: float) -> None:
    path = plan_wrists(PAPER_START, PAPER_GOAL, threshold, SHOULDER_LINE, push_distance)
    assert path.pushes >= 1
    assert np.all(np.diff(path.times) > 0)
    assert (path.times[0], path.times[-1]) == (0.0, 1.0)
    np.testing.assert_array_equal(path.points[0], PAPER_START)
    np.testing.assert_array_equal(path.points[-1], PAPER_GOAL)
    assert 0.5 in path.times.tolist()  # the first push is at the lines' meeting
    assert dense_separation(path.times, path.points) >= threshold * (1 - 1e-9)
    # Each intermediate pair is exactly push_distance apart.
    gaps = np.linalg.norm(path.points[1:-1, 1] - path.points[1:-1, 0], axis=1)
    np.testing.assert_allclose(gaps, push_distance, atol=DISTANCE_TOLERANCE)


def test_a_five_percent_margin_needs_one_push_on_the_paper_scenario() -> None:
    """The planner's first push factor (1.05): the sub-segments dip to about 10.5 * 0.995 > 10."""
    path = plan_wrists(PAPER_START, PAPER_GOAL, 10.0, SHOULDER_LINE, 10.5)
    assert path.pushes == 1
    np.testing.assert_array_equal(path.times, [0.0, 0.5, 1.0])


def test_random_wrist_lines_come_back_separated() -> None:
    """Ends at least the threshold apart (the planner refuses anything else before stage 1)."""
    rng = np.random.default_rng(7)
    tried = 0
    while tried < 50:
        start = rng.uniform(-30, 30, size=(2, 3))
        goal = start[::-1] + rng.normal(scale=2.0, size=(2, 3))  # swap places: they cross
        if min(np.linalg.norm(start[1] - start[0]), np.linalg.norm(goal[1] - goal[0])) < 10.0:
            continue
        tried += 1
        try:
            path = plan_wrists(start, goal, 10.0, SHOULDER_LINE, 10.5)
        except PlanningError as error:
            assert error.code == NO_COLLISION_FREE_PATH
            continue
        assert dense_separation(path.times, path.points) >= 10.0 * (1 - 1e-9)
        assert np.all(np.diff(path.times) > 0)
        assert path.points.shape == (len(path.times), 2, 3)
