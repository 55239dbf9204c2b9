"""The checker's distance functions against brute force (dense point sampling) and hand-made
cases. The brute force here is written separately: points spread densely over the segments and
the shapes' surfaces, with the sampling's worst-case error stated and allowed for."""

from __future__ import annotations

import math

import numpy as np
import pytest
from twinarm.evaluation import _world_geometry as geo
from twinarm.evaluation._forward_kinematics import rpy_matrix

EXACT = 1e-12
"""Model units: agreement expected up to rounding."""


def segment_points(p0: np.ndarray, p1: np.ndarray, n: int) -> np.ndarray:
    """Shape (n, 3): n evenly spaced points of a segment, ends included."""
    s = np.linspace(0.0, 1.0, n)[:, None]
    return p0 + s * (p1 - p0)


def box_surface_points(center, rotation, half, n: int) -> tuple[np.ndarray, float]:
    """Points on a box's six faces (an n x n grid on each) and the grid's covering radius: every
    surface point is within that distance of a grid point."""
    u = np.linspace(-1.0, 1.0, n)
    a, b = np.meshgrid(u, u, indexing="ij")
    a, b = a.ravel(), b.ravel()
    faces = []
    for axis in range(3):
        others = [k for k in range(3) if k != axis]
        for sign in (-1.0, 1.0):
            local = np.empty((a.size, 3))
            local[:, axis] = sign
            local[:, others[0]], local[:, others[1]] = a, b
            faces.append(local * half)
    local = np.concatenate(faces)
    step = 2.0 * np.max(half) / (n - 1)
    return center + local @ rotation.T, step / math.sqrt(2.0)


def least_distance(a: np.ndarray, b: np.ndarray, chunk: int = 256) -> float:
    """The least distance between two point sets (K, 3) and (M, 3), in chunks."""
    return min(
        float(np.linalg.norm(a[k : k + chunk, None] - b[None], axis=-1).min())
        for k in range(0, len(a), chunk)
    )


def inside_box(x: np.ndarray, center, rotation, half) -> np.ndarray:
    """Shape (..., ): whether points are inside the (closed) box."""
    local = (x - center) @ rotation
    return np.all(np.abs(local) <= half, axis=-1)


def brute_signed_to_box(x: np.ndarray, center, rotation, half, n: int = 81):
    """Signed distance of points (K, 3) to a box by dense surface sampling, and its error bound."""
    surface, cover = box_surface_points(center, rotation, half, n)
    d = np.array([least_distance(point[None], surface) for point in x])
    return np.where(inside_box(x, center, rotation, half), -d, d), cover


def random_box(rng: np.random.Generator, spread: float = 1.0):
    center = rng.uniform(-spread, spread, 3)
    rotation = rpy_matrix(rng.uniform(-math.pi, math.pi, 3))
    half = rng.uniform(0.1, 0.6, 3)
    return center, rotation, half


# --- golden-section search ----------------------------------------------------------------------


def test_golden_minimum_finds_interior_and_end_minima() -> None:
    targets = np.array([0.0, 0.3, 0.77, 1.0, 1.4, -0.2])
    value, s = geo.golden_minimum(lambda s: np.abs(s - targets), targets.shape)
    clipped = np.clip(targets, 0.0, 1.0)
    np.testing.assert_allclose(s, clipped, atol=1e-12)
    np.testing.assert_allclose(value, np.abs(clipped - targets), atol=1e-12)
    assert geo.GOLDEN_WIDTH < 1e-13


# --- points and segments ------------------------------------------------------------------------


def test_point_segment_distance_known_values() -> None:
    a, b = np.array([0.0, 0.0, 0.0]), np.array([2.0, 0.0, 0.0])
    points = np.array([[1.0, 1.0, 0.0], [-3.0, 4.0, 0.0], [2.0, 0.0, 0.0], [5.0, 0.0, 4.0]])
    d, u = geo.point_segment_distance(points, a, b)
    np.testing.assert_allclose(d, [1.0, 5.0, 0.0, 5.0], atol=EXACT)
    np.testing.assert_allclose(u, [0.5, 0.0, 1.0, 1.0], atol=EXACT)
    # A segment of zero length is a point.
    d, u = geo.point_segment_distance(points[1], a, a)
    assert d == pytest.approx(5.0) and u == 0.0


@pytest.mark.parametrize("seed", range(5))
def test_point_segment_distance_matches_dense_sampling(seed: int) -> None:
    rng = np.random.default_rng(seed)
    a, b, x = rng.normal(size=(3, 3))
    n = 20001
    dense = np.linalg.norm(segment_points(a, b, n) - x, axis=1).min()
    d, _ = geo.point_segment_distance(x, a, b)
    assert d <= dense + EXACT
    assert d >= dense - np.linalg.norm(b - a) / (2 * (n - 1))


@pytest.mark.parametrize(
    ("p0", "p1", "q0", "q1", "distance"),
    [
        # Perpendicular skew segments crossing one above the other at height 1.
        ([-1, 0, 0], [1, 0, 0], [0, -1, 1], [0, 1, 1], 1.0),
        # Parallel and overlapping, 2 apart.
        ([0, 0, 0], [4, 0, 0], [1, 2, 0], [3, 2, 0], 2.0),
        # Collinear, a gap of 1 between the ends.
        ([0, 0, 0], [1, 0, 0], [2, 0, 0], [5, 0, 0], 1.0),
        # End to end in space: (1, 0, 0) to (1, 3, 4) is 5.
        ([0, 0, 0], [1, 0, 0], [1, 3, 4], [1, 6, 8], 5.0),
        # Crossing: distance 0.
        ([-1, -1, 0], [1, 1, 0], [-1, 1, 0], [1, -1, 0], 0.0),
        # Both degenerate (points).
        ([1, 2, 3], [1, 2, 3], [4, 6, 3], [4, 6, 3], 5.0),
    ],
)
def test_segment_segment_distance_known_values(p0, p1, q0, q1, distance) -> None:
    d, s, t = geo.segment_segment_distance(*(np.array(v, dtype=float) for v in (p0, p1, q0, q1)))
    assert float(d) == pytest.approx(distance, abs=1e-9)
    found = np.array(p0) + s * (np.subtract(p1, p0)) - np.array(q0) - t * np.subtract(q1, q0)
    assert np.linalg.norm(found) == pytest.approx(float(d), abs=1e-12)


@pytest.mark.parametrize("seed", range(4))
def test_segment_segment_distance_matches_dense_sampling(seed: int) -> None:
    rng = np.random.default_rng(100 + seed)
    pairs = rng.normal(size=(20, 4, 3))
    pairs[:5, 3] = pairs[:5, 2]  # some degenerate second segments
    pairs[5:10, 1] = pairs[5:10, 0] + 2.0 * (pairs[5:10, 3] - pairs[5:10, 2])  # parallel
    d, _, _ = geo.segment_segment_distance(pairs[:, 0], pairs[:, 1], pairs[:, 2], pairs[:, 3])
    n = 801
    for k, (p0, p1, q0, q1) in enumerate(pairs):
        a, b = segment_points(p0, p1, n), segment_points(q0, q1, n)
        dense = np.linalg.norm(a[:, None] - b[None], axis=-1).min()
        bound = (np.linalg.norm(p1 - p0) + np.linalg.norm(q1 - q0)) / (2 * (n - 1))
        assert dense - bound - 1e-12 <= d[k] <= dense + 1e-12


def test_segment_segment_distance_agrees_with_the_closed_form() -> None:
    # Two independent methods of the checker: golden-section search and the exact candidates.
    from twinarm.evaluation.checker import segment_distance

    rng = np.random.default_rng(5)
    p = rng.normal(size=(500, 4, 3))
    golden, _, _ = geo.segment_segment_distance(p[:, 0], p[:, 1], p[:, 2], p[:, 3])
    closed, _, _ = segment_distance(p[:, 0], p[:, 1], p[:, 2], p[:, 3])
    np.testing.assert_allclose(golden, closed, atol=1e-12, rtol=0)


# --- boxes --------------------------------------------------------------------------------------


def test_point_box_signed_distance_known_values() -> None:
    center, rotation, half = np.zeros(3), np.eye(3), np.array([1.0, 2.0, 3.0])
    points = np.array(
        [
            [0.0, 0.0, 0.0],  # centre: the nearest face is x = 1
            [2.0, 3.0, 4.0],  # beyond the corner (1, 2, 3) by (1, 1, 1)
            [0.0, 0.0, 5.0],  # above the top face by 2
            [0.5, 1.9, 0.0],  # inside, 0.1 below the face y = 2
        ]
    )
    sd = geo.point_box_signed_distance(points, center, rotation, half)
    np.testing.assert_allclose(sd, [-1.0, math.sqrt(3.0), 2.0, -0.1], atol=EXACT)
    # The same box turned by 90 deg about z and moved: y and x swap their half sizes.
    turned = rpy_matrix([0.0, 0.0, math.pi / 2])
    sd = geo.point_box_signed_distance(np.array([3.0, 10.0, 0.0]), [0.0, 10.0, 0.0], turned, half)
    assert float(sd) == pytest.approx(1.0, abs=EXACT)


@pytest.mark.parametrize("seed", range(4))
def test_point_box_signed_distance_matches_dense_sampling(seed: int) -> None:
    rng = np.random.default_rng(200 + seed)
    center, rotation, half = random_box(rng)
    x = center + rng.uniform(-1.2, 1.2, (60, 3))
    dense, cover = brute_signed_to_box(x, center, rotation, half)
    sd = geo.point_box_signed_distance(x, center, rotation, half)
    assert np.all(np.abs(sd - dense) <= cover + 1e-12)


@pytest.mark.parametrize("seed", range(4))
def test_segment_box_signed_distance_matches_dense_sampling(seed: int) -> None:
    rng = np.random.default_rng(300 + seed)
    for _ in range(4):
        center, rotation, half = random_box(rng)
        p0, p1 = center + rng.uniform(-1.5, 1.5, (2, 3))
        n = 201
        points = segment_points(p0, p1, n)
        dense, cover = brute_signed_to_box(points, center, rotation, half, n=41)
        along = np.linalg.norm(p1 - p0) / (2 * (n - 1))  # a signed distance is 1-Lipschitz
        sd, s = geo.segment_box_signed_distance(p0, p1, center, rotation, half)
        assert dense.min() - cover - along - 1e-12 <= sd <= dense.min() + cover + 1e-12
        found = geo.point_box_signed_distance(p0 + s * (p1 - p0), center, rotation, half)
        assert float(found) == pytest.approx(float(sd), abs=1e-12)


def test_segment_box_signed_distance_known_values() -> None:
    center, rotation, half = np.zeros(3), np.eye(3), np.array([1.0, 1.0, 1.0])
    cases = [
        # Straight through the centre: the deepest point is 1 inside.
        ([-3.0, 0.0, 0.0], [3.0, 0.0, 0.0], -1.0),
        # Passing over the top face, 0.5 above it.
        ([-3.0, 0.0, 1.5], [3.0, 0.0, 1.5], 0.5),
        # Passing an edge (x = 1, y = 1) diagonally: closest point (1.5, 1.5, 0), sqrt(0.5).
        ([3.0, 0.0, 0.0], [0.0, 3.0, 0.0], math.sqrt(0.5)),
        # Ending inside, 0.25 from the face x = 1.
        ([3.0, 0.0, 0.0], [0.75, 0.0, 0.0], -0.25),
    ]
    for p0, p1, expected in cases:
        sd, _ = geo.segment_box_signed_distance(np.array(p0), np.array(p1), center, rotation, half)
        assert float(sd) == pytest.approx(expected, abs=1e-12)


def test_box_box_signed_distance_known_values() -> None:
    eye = np.eye(3)
    unit = np.ones(3)
    # Face to face, 1 apart along x.
    d = geo.box_box_signed_distance(np.zeros(3), eye, unit, np.array([3.0, 0.5, 0.0]), eye, unit)
    assert float(d) == pytest.approx(1.0, abs=1e-12)
    # Corner to corner: offsets (1, 2, 2) beyond the touching corners, distance 3.
    d = geo.box_box_signed_distance(np.zeros(3), eye, unit, np.array([3.0, 4.0, 4.0]), eye, unit)
    assert float(d) == pytest.approx(3.0, abs=1e-12)
    # Overlapping by 0.3 along x and 1.5 along y: the least translation is 0.3.
    d = geo.box_box_signed_distance(np.zeros(3), eye, unit, np.array([1.7, 0.5, 0.0]), eye, unit)
    assert float(d) == pytest.approx(-0.3, abs=1e-12)
    # A cube turned 45 deg about z, its edge (at x = 3 - sqrt(2)) facing the face x = 1.
    turned = rpy_matrix([0.0, 0.0, math.pi / 4])
    d = geo.box_box_signed_distance(np.zeros(3), eye, unit, np.array([3.0, 0.0, 0.0]), turned, unit)
    assert float(d) == pytest.approx(2.0 - math.sqrt(2.0), abs=1e-12)
    # Pushed in to x = 2: the edge is sqrt(2) - 1 deep, the least translation along x.
    d = geo.box_box_signed_distance(np.zeros(3), eye, unit, np.array([2.0, 0.0, 0.0]), turned, unit)
    assert float(d) == pytest.approx(1.0 - math.sqrt(2.0), abs=1e-12)


@pytest.mark.parametrize("seed", range(3))
def test_box_box_signed_distance_matches_dense_sampling_when_apart(seed: int) -> None:
    rng = np.random.default_rng(400 + seed)
    checked = 0
    while checked < 4:
        a, b = random_box(rng, 1.0), random_box(rng, 1.0)
        d = float(geo.box_box_signed_distance(*a, *b))
        sa, cover_a = box_surface_points(*a, 21)
        sb, cover_b = box_surface_points(*b, 21)
        inside = inside_box(sa, *b).any() or inside_box(sb, *a).any()
        if inside:
            assert d <= 0.0
            continue
        dense = least_distance(sa, sb)
        assert dense - cover_a - cover_b - 1e-12 <= d <= dense + 1e-12
        checked += 1


def test_box_box_signed_distance_is_symmetric_and_vectorised() -> None:
    rng = np.random.default_rng(9)
    boxes = [random_box(rng, 1.5) for _ in range(12)]
    a = [np.stack(parts) for parts in zip(*boxes[:6], strict=True)]
    b = [np.stack(parts) for parts in zip(*boxes[6:], strict=True)]
    ab = geo.box_box_signed_distance(*a, *b)
    ba = geo.box_box_signed_distance(*b, *a)
    np.testing.assert_allclose(ab, ba, atol=1e-12)
    one = [geo.box_box_signed_distance(*boxes[k], *boxes[6 + k]) for k in range(6)]
    np.testing.assert_allclose(ab, one, atol=0)


# --- half-spaces --------------------------------------------------------------------------------


def test_plane_distances_are_signed_and_least_at_a_vertex() -> None:
    point, normal = np.array([0.0, 0.0, 1.0]), np.array([0.0, 0.0, 1.0])
    d = geo.segment_plane_signed_distance(
        np.array([0.0, 0.0, 3.0]), np.array([5.0, 0.0, 0.5]), point, normal
    )
    assert float(d) == pytest.approx(-0.5)
    # A unit cube at height 3, turned 45 deg about x: its lowest edge is sqrt(2) below its centre.
    rotation = rpy_matrix([math.pi / 4, 0.0, 0.0])
    d = geo.box_plane_signed_distance(
        np.array([0.0, 0.0, 3.0]), rotation, np.ones(3), point, normal
    )
    assert float(d) == pytest.approx(2.0 - math.sqrt(2.0), abs=1e-12)


@pytest.mark.parametrize("seed", range(3))
def test_box_plane_signed_distance_matches_dense_sampling(seed: int) -> None:
    rng = np.random.default_rng(500 + seed)
    box = random_box(rng)
    point, normal = rng.normal(size=3), rng.normal(size=3)
    normal /= np.linalg.norm(normal)
    surface, cover = box_surface_points(*box, 41)
    dense = ((surface - point) @ normal).min()
    d = float(geo.box_plane_signed_distance(*box, point, normal))
    assert dense - cover - 1e-12 <= d <= dense + 1e-12
