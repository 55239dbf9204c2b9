"""Stage 2 (paper eq. 13-19): each elbow on the point of its circle farthest from the other.

What the rule claims, and what is tested: elbow i is the point of circle i farthest from the
*other circle's centre* (for a point p and a circle (c, R, axis), |c + R u - p| is largest for
u = -unit((p - c) perpendicular to the axis)). The paper's words ("the most distant points of
the circles") suggest the farthest *pair*; the rule does not maximise that in general, so the
pair distance is only bounded. With e_1, e_2 the strategy's elbows and D_max the farthest pair
distance: D_max <= max over circle 1 of |p - c_2| + R_2 = |e_1 - c_2| + R_2, and
|e_1 - e_2| >= |e_1 - c_2| - R_2, so |e_1 - e_2| >= D_max - 2 R_2 (likewise - 2 R_1), and
|e_1 - e_2| <= D_max trivially. The tests also show that the pair scan does find clearly
farther pairs on some draws.

The coincident-centres case (``over`` = +-1): for coincident centres the farthest pair is the
common normal a1 x a2 of the axes (|R_2 u_2 - R_1 u_1| is largest for u_1 = -u_2, which both
circles' planes contain only along that line); where the other centre is far enough from the
axis the directions are eq. 17-18's, bit for bit.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from twinarm.evaluation import checker
from twinarm.planner import preset
from twinarm.planner._elbows import (
    COINCIDENT_CENTRES,
    elbow_circles,
    over_side,
    strategy_directions,
    strategy_elbows,
)

POINT_TOLERANCE = 1e-9
"""Model units: distances to shoulder and wrist (paper lengths ~100)."""
SCAN_ANGLES = 3600
"""Angles per circle in the brute-force scans (0.1 deg)."""
SCAN_TOLERANCE = 1e-3
"""Model units: how far a 0.1 deg scan of a radius <= 80 circle may fall short of the true
maximum (80 * (1 - cos(0.05 deg)) ~ 3e-5, with room)."""
PAIR_SCAN_ANGLES = 720
"""Angles per circle in the pair scan (0.5 deg; the pair scan is quadratic)."""
PAIR_SCAN_TOLERANCE = 5e-3
"""Model units: shortfall of a 0.5 deg pair scan (2 * 80 * (1 - cos(0.25 deg)) ~ 1.5e-3)."""
MODEL = preset("paper")
ARMS = MODEL.arms


def random_wrists(rng: np.random.Generator) -> np.ndarray:
    """Shape (1, 2, 3): a wrist of each arm well inside its reachable shell [5, 155]."""
    out = []
    for arm in ARMS:
        direction = rng.normal(size=3)
        out.append(arm.shoulder + rng.uniform(20.0, 150.0) * direction / np.linalg.norm(direction))
    return np.array(out)[None]


def circle_points(
    centre: np.ndarray, radius: float, axis: np.ndarray, count: int = SCAN_ANGLES
) -> np.ndarray:
    """Shape (count, 3): points of the circle, built from the test's own basis."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(axis[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = np.cross(axis, helper)
    u /= np.linalg.norm(u)
    v = np.cross(axis, u)
    angles = np.linspace(0.0, 2 * math.pi, count, endpoint=False)[:, None]
    return centre + radius * (np.cos(angles) * u + np.sin(angles) * v)


def own_circle(arm_index: int, wrist: np.ndarray) -> tuple[np.ndarray, float, np.ndarray]:
    """Centre (eq. 15), radius (eq. 19) and unit axis, computed here from the paper's formulas."""
    shoulder = ARMS[arm_index].shoulder
    s, f = 80.0, 75.0
    d = float(np.linalg.norm(wrist - shoulder))
    centre = shoulder + (wrist - shoulder) * (d**2 + s**2 - f**2) / (2 * d**2)
    cos_alpha = (d**2 + s**2 - f**2) / (2 * d * s)
    return centre, s * math.sqrt(1 - cos_alpha**2), (wrist - shoulder) / d


def test_elbows_lie_on_their_circles_and_face_away_from_the_other_centre() -> None:
    rng = np.random.default_rng(11)
    for _ in range(100):
        wrists = random_wrists(rng)
        elbows = strategy_elbows(ARMS, wrists)[0]
        circles = [own_circle(i, wrists[0, i]) for i in range(2)]
        for i in range(2):
            e, w = elbows[i], wrists[0, i]
            assert np.linalg.norm(e - ARMS[i].shoulder) == pytest.approx(80.0, abs=POINT_TOLERANCE)
            assert np.linalg.norm(w - e) == pytest.approx(75.0, abs=POINT_TOLERANCE)
            other_centre = circles[1 - i][0]
            scan = circle_points(*circles[i])
            best = float(np.linalg.norm(scan - other_centre, axis=1).max())
            ours = float(np.linalg.norm(e - other_centre))
            assert ours >= best - POINT_TOLERANCE
            assert ours <= best + SCAN_TOLERANCE


def test_pair_distance_is_bounded_by_the_farthest_pair_and_not_always_it() -> None:
    """Random wrists: D_max - 2 min(R) <= |e_1 - e_2| <= D_max (module docstring), and on some
    draws the farthest pair is clearly farther (> 1 model unit): the rule is not a pair maximum."""
    rng = np.random.default_rng(12)
    gaps = []
    for _ in range(60):
        wrists = random_wrists(rng)
        elbows = strategy_elbows(ARMS, wrists)[0]
        (c1, r1, a1), (c2, r2, a2) = (own_circle(i, wrists[0, i]) for i in range(2))
        p1 = circle_points(c1, r1, a1, PAIR_SCAN_ANGLES)
        p2 = circle_points(c2, r2, a2, PAIR_SCAN_ANGLES)
        farthest = float(np.linalg.norm(p1[:, None] - p2[None], axis=2).max())
        ours = float(np.linalg.norm(elbows[0] - elbows[1]))
        assert ours <= farthest + PAIR_SCAN_TOLERANCE
        assert ours >= farthest - 2 * min(r1, r2) - POINT_TOLERANCE
        gaps.append(farthest - ours)
    assert max(gaps) > 1.0


def test_o_parallel_to_both_axes_falls_back_to_the_reference_direction() -> None:
    """Wrists on the shoulder line: both axes and o are along x, every circle point is equally
    far from the other centre. The documented fallbacks: the shoulder line (also along x) gives
    nothing, so the arm-angle reference: base z off the axis, else base x. The paper preset's
    bases are Ry(-pi/2) (z = -x, x = +z) and Ry(+pi/2) (z = +x, x = -z); arm 1 negates, so both
    elbows end up below their centres (-z)."""
    wrists = np.array([[[40.0, 0.0, 0.0], [60.0, 0.0, 0.0]]])
    elbows = strategy_elbows(ARMS, wrists)[0]
    for i in range(2):
        centre, radius, _ = own_circle(i, wrists[0, i])
        np.testing.assert_allclose(
            elbows[i], centre + radius * np.array([0.0, 0.0, -1.0]), atol=POINT_TOLERANCE
        )


def test_o_parallel_to_one_axis_goes_away_from_the_other_shoulder() -> None:
    """Synthetic circles: o = c2 - c1 along axis 1 but the shoulder line (x) is not, so arm 1's
    elbow goes along minus the shoulder line's part perpendicular to axis 1."""
    axis1 = np.array([[1.0, 1.0, 0.0]]) / math.sqrt(2)
    c1 = np.array([[10.0, 10.0, 0.0]])
    c2 = c1 + 30.0 * axis1
    axis2 = np.array([[0.0, 0.0, 1.0]])
    circles = ((c1, np.array([20.0]), axis1), (c2, np.array([20.0]), axis2))
    d1, d2 = strategy_directions(ARMS, circles)
    x = np.array([1.0, 0.0, 0.0])
    expected = -(x - (x @ axis1[0]) * axis1[0])
    np.testing.assert_allclose(d1[0], expected / np.linalg.norm(expected), atol=POINT_TOLERANCE)
    o_perp = (c2 - c1)[0] - ((c2 - c1)[0] @ axis2[0]) * axis2[0]
    np.testing.assert_allclose(d2[0], o_perp / np.linalg.norm(o_perp), atol=POINT_TOLERANCE)


def test_circles_are_vectorised_over_samples() -> None:
    rng = np.random.default_rng(3)
    wrists = np.concatenate([random_wrists(rng) for _ in range(5)])
    together = strategy_elbows(ARMS, wrists)
    one_by_one = np.concatenate([strategy_elbows(ARMS, w[None]) for w in wrists])
    np.testing.assert_allclose(together, one_by_one, atol=1e-12)
    circles = elbow_circles(ARMS, wrists)
    assert circles[0][0].shape == (5, 3) and circles[1][1].shape == (5,)


UPPER_ARM, FOREARM = 80.0, 75.0
"""Table I: s and f."""


def wrists_with_coincident_centres(centre: np.ndarray) -> np.ndarray:
    """Shape (1, 2, 3): the wrists whose elbow circles (eq. 15) are both centred on ``centre``:
    along the shoulder-to-centre direction at the distance D solving (D^2 + s^2 - f^2) / (2 D)
    = |centre - shoulder|."""
    out = []
    for arm in ARMS:
        offset = centre - arm.shoulder
        c = float(np.linalg.norm(offset))
        d = c + math.sqrt(c * c - (UPPER_ARM**2 - FOREARM**2))
        out.append(arm.shoulder + d * offset / c)
    return np.array(out)[None]


@pytest.mark.parametrize("over", [1.0, -1.0])
def test_coincident_centres_give_the_farthest_pair_on_the_chosen_side(over: float) -> None:
    rng = np.random.default_rng(21)
    for _ in range(20):
        centre = np.array([50.0, 0.0, 0.0]) + rng.uniform([-8, 30, -15], [8, 45, 15])
        wrists = wrists_with_coincident_centres(centre)
        (c1, r1, a1), (c2, r2, a2) = (own_circle(i, wrists[0, i]) for i in range(2))
        np.testing.assert_allclose(c1, c2, atol=POINT_TOLERANCE)
        elbows = strategy_elbows(ARMS, wrists, over)[0]
        p1 = circle_points(c1, r1, a1, PAIR_SCAN_ANGLES)
        p2 = circle_points(c2, r2, a2, PAIR_SCAN_ANGLES)
        farthest = float(np.linalg.norm(p1[:, None] - p2[None], axis=2).max())
        ours = float(np.linalg.norm(elbows[0] - elbows[1]))
        assert farthest - PAIR_SCAN_TOLERANCE <= ours <= farthest + PAIR_SCAN_TOLERANCE
        assert over * float((elbows[0] - elbows[1]) @ np.cross(a1, a2)) > 0.0


def test_far_centres_keep_the_papers_directions_bit_for_bit() -> None:
    rng = np.random.default_rng(22)
    kept = 0
    for _ in range(200):
        wrists = random_wrists(rng)
        circles = elbow_circles(ARMS, wrists)
        o = circles[1][0] - circles[0][0]
        far = all(
            np.linalg.norm(o - (o @ axis[0]) * axis[0]) >= COINCIDENT_CENTRES * radius[0]
            for _, radius, axis in circles
        )
        if not far:
            continue
        kept += 1
        paper = strategy_directions(ARMS, circles)
        for over in (1.0, -1.0):
            ours = strategy_directions(ARMS, circles, over)
            assert all(np.array_equal(a, b) for a, b in zip(ours, paper, strict=True))
    assert kept > 100


def test_over_side_is_the_side_the_papers_elbows_lean_to() -> None:
    """At Table II's first push the paper's elbows are P_e,m: the first (z = 9.11) above the
    second (z = -7.73), and a1 x a2 points up there, so the side is +1."""
    wrists = np.array([[[50.0, 86.46, 3.54], [50.0, 93.54, -3.54]]])
    circles = elbow_circles(ARMS, wrists)
    assert np.cross(circles[0][2], circles[1][2])[0, 2] > 0.0
    assert over_side(ARMS, circles) == 1.0
    mirrored = wrists * np.array([1.0, 1.0, -1.0])
    assert over_side(ARMS, elbow_circles(ARMS, mirrored)) == -1.0


def test_paper_goal_centres_nearly_coincide_and_the_planners_elbows_clear_each_other() -> None:
    """The paper's goal (Table I): |o| is 3.86 against radii of 31.3, eq. 17-18's elbows make the
    upper arms intersect (test_table2.py); with the coincident-centres case one elbow goes over
    and one under, and the upper arms are more than 4 safety distances apart."""
    goal_wrists = np.array([[[100.0, 100.0, 10.0], [0.0, 100.0, 10.0]]])
    (c1, r1, _), (c2, r2, _) = elbow_circles(ARMS, goal_wrists)
    assert float(np.linalg.norm(c2 - c1)) == pytest.approx(3.86, abs=0.005)
    assert float(r1[0]) == pytest.approx(31.3, abs=0.05) == float(r2[0])
    elbows = strategy_elbows(ARMS, goal_wrists, 1.0)[0]
    assert elbows[0, 2] > 20.0 and elbows[1, 2] < -20.0
    shoulders = [arm.shoulder for arm in ARMS]
    distance, _, _ = checker.segment_distance(shoulders[0], elbows[0], shoulders[1], elbows[1])
    assert float(distance) > 4 * MODEL.safety_distance


def test_the_coincident_case_turns_the_elbows_smoothly_along_the_papers_motion() -> None:
    """Along Table I's straight wrist lines (mirror images, pushed apart along z near the middle
    as stage 1 would) eq. 17-18's first elbow turns about its axis by more than 150 deg in the
    last tenth of the motion, as the centres come together; with the coincident-centres case
    by less than 20 deg, and by less in all."""
    t = np.linspace(0.0, 1.0, 2001)[:, None]
    start = np.array([[0.0, 80.0, -10.0], [100.0, 80.0, -10.0]])
    goal = np.array([[100.0, 100.0, 10.0], [0.0, 100.0, 10.0]])
    lift = 5.0 * np.sin(np.pi * t) * np.array([0.0, 0.0, 1.0])
    wrists = start[None] + t[:, :, None] * (goal - start)[None]
    wrists = wrists + np.stack([lift, -lift], axis=1)

    def turns(over: float) -> np.ndarray:
        """Angle (deg) the first elbow's direction turns over each step."""
        circles = elbow_circles(ARMS, wrists)
        d1 = strategy_directions(ARMS, circles, over)[0]
        cosine = np.clip(np.einsum("nk,nk->n", d1[1:], d1[:-1]), -1.0, 1.0)
        return np.degrees(np.arccos(cosine))

    last_tenth = slice(1800, None)
    paper, ours = turns(0.0), turns(1.0)
    assert paper[last_tenth].sum() > 150.0
    assert ours[last_tenth].sum() < 20.0
    assert ours.sum() < paper.sum()
