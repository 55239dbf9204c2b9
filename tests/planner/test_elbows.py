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
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from twinarm.planner import preset
from twinarm.planner.elbows import elbow_circles, strategy_directions, strategy_elbows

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


def circle_points(centre: np.ndarray, radius: float, axis: np.ndarray,
                  count: int = SCAN_ANGLES) -> np.ndarray:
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
        np.testing.assert_allclose(elbows[i], centre + radius * np.array([0.0, 0.0, -1.0]),
                                   atol=POINT_TOLERANCE)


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
