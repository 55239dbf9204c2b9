"""Stage 3 (paper eq. 20-26): the hand along the other arm's plane normal, across the forearm.

Note on eq. 25: read literally, ``(n_beta x n_gamma) x n_gamma = -|n_gamma|^2 * (n_beta's part
perpendicular to n_gamma)``, the opposite of the "projection of the normal" the text asks for.
The text and Table II (test_table2.py) fix the sign: the hand points *along* the projection.
"""

from __future__ import annotations

import numpy as np
import pytest
from twinarm.planner._hands import plane_normal, side_of, strategy_hand

DIRECTION_TOLERANCE = 1e-12
"""Unitless: unit length and perpendicularity of hand directions."""


def random_arms(rng: np.random.Generator, n: int) -> tuple[np.ndarray, ...]:
    own_elbow = rng.uniform(-50, 50, size=(n, 3))
    own_wrist = own_elbow + rng.normal(size=(n, 3)) * 40
    other_shoulder = np.array([100.0, 0.0, 0.0])
    other_elbow = other_shoulder + rng.normal(size=(n, 3)) * 40
    other_wrist = other_elbow + rng.normal(size=(n, 3)) * 40
    return own_elbow, own_wrist, other_shoulder, other_elbow, other_wrist


@pytest.mark.parametrize("side", [1.0, -1.0])
def test_hand_is_unit_perpendicular_to_the_forearm_and_on_the_chosen_side(side: float) -> None:
    rng = np.random.default_rng(5)
    elbow, wrist, shoulder, other_elbow, other_wrist = random_arms(rng, 500)
    hand = strategy_hand(elbow, wrist, shoulder, other_elbow, other_wrist, side)
    forearm = (wrist - elbow) / np.linalg.norm(wrist - elbow, axis=1, keepdims=True)
    np.testing.assert_allclose(np.linalg.norm(hand, axis=1), 1.0, atol=DIRECTION_TOLERANCE)
    np.testing.assert_allclose(np.einsum("ij,ij->i", hand, forearm), 0.0, atol=1e-9)
    normal = np.cross(other_elbow - shoulder, other_wrist - shoulder)  # eq. 20-21, by hand
    assert np.all(side * np.einsum("ij,ij->i", hand, normal) >= 0.0)
    # It is the normalised projection (not the literal eq. 25, which is its negative).
    projection = side * normal - np.einsum("ij,ij->i", side * normal, forearm)[:, None] * forearm
    expected = projection / np.linalg.norm(projection, axis=1, keepdims=True)
    np.testing.assert_allclose(hand, expected, atol=1e-9)


def test_side_of_is_equation_23() -> None:
    """d > 0 (wrist on the side the normal (A, B, C) points to) gives +1, else -1."""
    shoulder = np.array([0.0, 0.0, 0.0])
    elbow = np.array([[1.0, 0.0, 0.0]])
    wrist = np.array([[1.0, 1.0, 0.0]])  # plane z = 0, normal (e - s) x (w - s) = +z
    np.testing.assert_array_equal(plane_normal(elbow, wrist, shoulder), [[0.0, 0.0, 1.0]])
    assert side_of(np.array([[5.0, 5.0, 2.0]]), shoulder, elbow, wrist)[0] == 1.0
    assert side_of(np.array([[5.0, 5.0, -2.0]]), shoulder, elbow, wrist)[0] == -1.0


def test_normal_along_the_forearm_still_gives_a_perpendicular_hand() -> None:
    """Degenerate eq. 25: the other arm's normal is along the own forearm."""
    shoulder = np.zeros(3)
    other_elbow, other_wrist = np.array([[1.0, 0.0, 0.0]]), np.array([[1.0, 1.0, 0.0]])
    elbow, wrist = np.array([[50.0, 0.0, 0.0]]), np.array([[50.0, 0.0, 30.0]])  # forearm +z
    hand = strategy_hand(elbow, wrist, shoulder, other_elbow, other_wrist, 1.0)
    assert np.linalg.norm(hand[0]) == pytest.approx(1.0, abs=DIRECTION_TOLERANCE)
    assert hand[0, 2] == pytest.approx(0.0, abs=DIRECTION_TOLERANCE)


def test_stretched_other_arm_points_away_from_the_other_wrist() -> None:
    """Undefined plane (other arm straight): the fallback is away from the other wrist."""
    shoulder = np.zeros(3)
    other_elbow, other_wrist = np.array([[0.0, 80.0, 0.0]]), np.array([[0.0, 155.0, 0.0]])
    elbow, wrist = np.array([[60.0, 155.0, -50.0]]), np.array([[60.0, 155.0, 25.0]])
    hand = strategy_hand(elbow, wrist, shoulder, other_elbow, other_wrist, 1.0)
    np.testing.assert_allclose(hand[0], [1.0, 0.0, 0.0], atol=DIRECTION_TOLERANCE)
