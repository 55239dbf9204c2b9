"""Joint-space polylines: through every waypoint, C2 where corners are blended, the blend
within its stated bound of the sharp polyline, and sharp corners as rest points."""

from __future__ import annotations

import numpy as np
import pytest
from twinarm.planner._polyline import BLEND_SHARE, Polyline

VELOCITY = np.linspace(1.0, 2.0, 14)
RNG = np.random.default_rng(7)
WAYPOINTS = np.cumsum(RNG.uniform(-0.5, 0.5, size=(5, 14)), axis=0)


def parameters(line: Polyline) -> np.ndarray:
    """The conditional time of each waypoint: its share of the length in the time metric."""
    steps = np.diff(line.waypoints, axis=0) / VELOCITY
    length = np.concatenate([[0.0], np.cumsum(np.linalg.norm(steps, axis=1))])
    return length / length[-1]


@pytest.mark.parametrize("share", [BLEND_SHARE, 0.0])
def test_the_path_passes_every_waypoint(share: float) -> None:
    line = Polyline.through(WAYPOINTS, VELOCITY, share)
    np.testing.assert_allclose(line(parameters(line)), WAYPOINTS, atol=1e-12)


def second_difference(line: Polyline, t: float, h: float) -> np.ndarray:
    q = line(t + h * np.arange(-1.0, 2.0))
    return (q[2] - 2.0 * q[1] + q[0]) / h**2


def test_a_blended_path_is_c2_across_the_ends_of_each_blend() -> None:
    """Slope: the same on both sides of each end of a blend; curvature: it grows from zero
    there (about 4 % of its value halfway into the blend, at 0.2 % of its half-length)."""
    line = Polyline.through(WAYPOINTS, VELOCITY)
    t = parameters(line)
    spans = np.diff(t)
    for c in range(1, len(t) - 1):
        radius = BLEND_SHARE * min(spans[c - 1], spans[c])
        h = 1e-3 * radius
        middle = np.abs(second_difference(line, t[c] - radius / 2, h)).max()
        for edge, inward in ((t[c] - radius, 1.0), (t[c] + radius, -1.0)):
            q = line(edge + h * np.array([-2.0, -1.0, 1.0, 2.0]))
            before, after = (q[1] - q[0]) / h, (q[3] - q[2]) / h
            np.testing.assert_allclose(before, after, atol=1e-3 * np.abs(before).max())
            inside = np.abs(second_difference(line, edge + inward * 2 * h, h)).max()
            outside = np.abs(second_difference(line, edge - inward * 2 * h, h)).max()
            assert outside < 1e-6 * middle
            assert inside < 0.1 * middle


def test_the_blend_stays_within_its_bound_of_the_sharp_polyline() -> None:
    blended = Polyline.through(WAYPOINTS, VELOCITY)
    sharp = Polyline.through(WAYPOINTS, VELOCITY, 0.0)
    t = np.linspace(0.0, 1.0, 4001)
    deviation = np.abs(blended(t) - sharp(t)) / VELOCITY  # the time metric
    steps = np.diff(WAYPOINTS, axis=0) / VELOCITY
    lengths = np.linalg.norm(steps, axis=1)
    directions = steps / lengths[:, None]
    bound = max(
        BLEND_SHARE
        * min(lengths[c - 1], lengths[c])
        * np.abs(directions[c] - directions[c - 1]).max()
        / 8.0
        for c in range(1, len(lengths))
    )
    assert 0.0 < deviation.max() <= bound * (1 + 1e-9)


def test_sharp_corners_are_breakpoints_and_blended_ones_are_not() -> None:
    sharp = Polyline.through(WAYPOINTS, VELOCITY, 0.0)
    np.testing.assert_allclose(sharp.breakpoints, parameters(sharp))
    assert sharp.resolution == 1
    blended = Polyline.through(WAYPOINTS, VELOCITY)
    assert blended.breakpoints.tolist() == [0.0, 1.0]
    assert blended.resolution == 1 + blended.corners == 4


def test_repeated_waypoints_are_dropped() -> None:
    doubled = np.repeat(WAYPOINTS, 2, axis=0)
    line = Polyline.through(doubled, VELOCITY)
    np.testing.assert_array_equal(line.waypoints, WAYPOINTS)
