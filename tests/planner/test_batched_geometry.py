"""The batched geometry of the verification: both arms' points in one chain and the 16 link
pairs' distances in one pass, checked against the per-arm and per-pair forms they replace and
against the independent checker."""

from __future__ import annotations

import numpy as np
import pytest
from twinarm.evaluation.checker import link_distance as checker_link_distance
from twinarm.evaluation.checker import segment_distance as checker_segment_distance
from twinarm.planner import RobotModel, preset
from twinarm.planner._distance import segment_distance
from twinarm.planner._kinematics import pair_points, points
from twinarm.planner._layout import ARMS
from twinarm.planner._verification import link_distances, pair_distances

SAMPLES = 2000
"""Random configurations per preset."""
DISTANCE_TOLERANCE = 1e-9
"""Model units: planner link distances vs the independent checker's."""


def configurations(model: RobotModel, count: int, seed: int) -> np.ndarray:
    """Shape (count, 14), rad: uniform within the limits, with some joints exactly 0 (signed
    zeros in the DH products are where a reordering would first show)."""
    limits = model.position_limits
    q = np.random.default_rng(seed).uniform(limits[:, 0], limits[:, 1], (count, 14))
    q[::3, 3] = 0.0
    q[::7] = 0.0
    return q


def per_pair(p: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The 16 pairs by the generic segment distance, broadcast as (N, 4, 4)."""
    a0, a1 = p[:, 0, :-1][:, :, None], p[:, 0, 1:][:, :, None]
    b0, b1 = p[:, 1, :-1][:, None, :], p[:, 1, 1:][:, None, :]
    return segment_distance(a0, a1, b0, b1)


@pytest.mark.parametrize("name", ["paper", "dual-iiwa14"])
def test_pair_points_are_the_per_arm_points(name: str) -> None:
    model = preset(name)
    q = configurations(model, SAMPLES, seed=3)
    batched = pair_points(model, q)
    assert batched.shape == (SAMPLES, 2, 5, 3)
    for arm, own in enumerate(ARMS):  # one compiled chain: the same bits
        assert np.array_equal(batched[:, arm], points(model.arms[arm], q[:, own]))


def test_pair_points_do_not_depend_on_the_batch() -> None:
    """A configuration's points are the same alone as among others (the endpoint checks rely on
    it: a verified motion's first and last samples stand for the start and the goal)."""
    model = preset("default")
    q = configurations(model, 50, seed=5)
    together = pair_points(model, q)
    for k in (0, 17, 49):
        assert np.array_equal(pair_points(model, q[k : k + 1])[0], together[k])


@pytest.mark.parametrize("name", ["paper", "dual-iiwa14"])
def test_link_distances_are_the_generic_segment_distances_bit_for_bit(name: str) -> None:
    """The paper preset's column is a point (base at the shoulder), so it runs the general
    branch; the iiwa's links all have length, so it runs the branch without point cases."""
    model = preset(name)
    p = pair_points(model, configurations(model, SAMPLES, seed=11))
    for ours, generic in zip(link_distances(p), per_pair(p), strict=True):
        assert ours.shape == (SAMPLES, 4, 4)
        assert np.array_equal(ours, generic)


def test_random_segments_with_parallel_and_point_links_bit_for_bit() -> None:
    rng = np.random.default_rng(2)
    p = rng.standard_normal((3000, 2, 5, 3))
    p[::5, 0, 3] = p[::5, 0, 2] + (p[::5, 1, 2] - p[::5, 1, 1])  # forearm parallel to upper arm
    p[::7, 1, 2] = p[::7, 1, 1]  # a point link (general branch for the whole batch)
    for ours, generic in zip(link_distances(p), per_pair(p), strict=True):
        assert np.array_equal(ours, generic)
    proper = p[1::7]  # no point link in this batch: the branch without point cases
    for ours, generic in zip(link_distances(proper), per_pair(proper), strict=True):
        assert np.array_equal(ours, generic)


@pytest.mark.parametrize("name", ["paper", "dual-iiwa14"])
def test_pair_distances_against_the_checker(name: str) -> None:
    model = preset(name)
    document = model.to_document()
    q = configurations(model, 300, seed=23)
    distances, _, _ = pair_distances(pair_points(model, q))
    assert distances.shape == (16, 300)
    least, pair = checker_link_distance(document, q)
    np.testing.assert_allclose(distances.min(axis=0), least, atol=DISTANCE_TOLERANCE, rtol=0)
    ours = distances.argmin(axis=0)
    theirs = 4 * pair[:, 0] + pair[:, 1]
    near_tie = np.sort(distances, axis=0)[1] - distances.min(axis=0) < DISTANCE_TOLERANCE
    assert np.all((ours == theirs) | near_tie)


def test_closest_points_parameters_against_the_checker() -> None:
    model = preset("default")
    p = pair_points(model, configurations(model, 200, seed=29))
    distances, s, t = pair_distances(p)
    for k in range(16):
        i, j = divmod(k, 4)
        d, _, _ = checker_segment_distance(p[:, 0, i], p[:, 0, i + 1], p[:, 1, j], p[:, 1, j + 1])
        np.testing.assert_allclose(distances[k], d, atol=DISTANCE_TOLERANCE, rtol=0)
        pa = p[:, 0, i] + s[k][:, None] * (p[:, 0, i + 1] - p[:, 0, i])
        pb = p[:, 1, j] + t[k][:, None] * (p[:, 1, j + 1] - p[:, 1, j])
        np.testing.assert_allclose(np.linalg.norm(pa - pb, axis=1), d, atol=1e-9, rtol=0)
        assert np.all((s[k] >= 0) & (s[k] <= 1) & (t[k] >= 0) & (t[k] <= 1))
