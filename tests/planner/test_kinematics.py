"""Forward kinematics of the planner against the independent checker (twinarm.evaluation.checker).

The checker composes elementary rotations and translations from the model *document*; the planner
uses the closed-form DH matrix on the parsed model. They must agree on every frame.
"""

from __future__ import annotations

import numpy as np
import pytest
from twinarm.evaluation import checker
from twinarm.planner import RobotModel, preset
from twinarm.planner._kinematics import (
    BASE,
    ELBOW,
    HAND,
    POINT_FRAMES,
    SHOULDER,
    WRIST,
    frames,
    points,
)

FK_TOLERANCE = 1e-9
"""Model units (and unitless for rotation entries): planner FK vs checker FK."""
SAMPLES = 200
"""Random configurations per arm and preset."""


def random_configurations(model: RobotModel, arm: int, count: int, seed: int) -> np.ndarray:
    """Shape (count, 7), rad: uniformly inside the arm's position limits."""
    limits = model.arms[arm].position_limits
    rng = np.random.default_rng(seed)
    return rng.uniform(limits[:, 0], limits[:, 1], size=(count, 7))


@pytest.mark.parametrize("name", ["paper", "dual-iiwa14"])
@pytest.mark.parametrize("arm", [0, 1])
def test_frames_match_the_checker(name: str, arm: int) -> None:
    model = preset(name)
    document = model.to_document()
    q = random_configurations(model, arm, SAMPLES, seed=17 + arm)
    ours = frames(model.arms[arm], q)
    theirs = checker.frames(document["arms"][arm], q)
    assert ours.shape == theirs.shape == (SAMPLES, 8, 4, 4)
    np.testing.assert_allclose(ours, theirs, atol=FK_TOLERANCE, rtol=0)


@pytest.mark.parametrize("name", ["paper", "dual-iiwa14"])
@pytest.mark.parametrize("arm", [0, 1])
def test_points_match_the_checker(name: str, arm: int) -> None:
    model = preset(name)
    q = random_configurations(model, arm, SAMPLES, seed=99 + arm)
    ours = points(model.arms[arm], q)
    theirs = checker.arm_points(model.to_document()["arms"][arm], q)
    np.testing.assert_allclose(ours, theirs, atol=FK_TOLERANCE, rtol=0)
    assert POINT_FRAMES == checker.POINT_FRAMES


@pytest.mark.parametrize("name", ["paper", "dual-iiwa14"])
def test_link_lengths_and_fixed_shoulder(name: str) -> None:
    """Whatever the joints, |shoulder-elbow| = d_3, |elbow-wrist| = d_5, |wrist-hand| = d_7 and
    the shoulder stays at base + d_1 * base z (the S-R-S structure), read from the document."""
    model = preset(name)
    for arm_index, arm_doc in enumerate(model.to_document()["arms"]):
        d = [row[2] for row in arm_doc["dh"]]
        q = random_configurations(model, arm_index, SAMPLES, seed=5 + arm_index)
        p = points(model.arms[arm_index], q)
        base_z = checker.rpy_matrix(arm_doc["base"]["rpy"])[:, 2]
        shoulder = np.asarray(arm_doc["base"]["xyz"]) + d[0] * base_z
        base = np.broadcast_to(arm_doc["base"]["xyz"], (SAMPLES, 3))
        np.testing.assert_allclose(p[:, BASE], base, atol=FK_TOLERANCE)
        np.testing.assert_allclose(
            p[:, SHOULDER], np.broadcast_to(shoulder, (SAMPLES, 3)), atol=FK_TOLERANCE
        )
        for (a, b), length in (
            ((SHOULDER, ELBOW), d[2]),
            ((ELBOW, WRIST), d[4]),
            ((WRIST, HAND), d[6]),
        ):
            np.testing.assert_allclose(
                np.linalg.norm(p[:, b] - p[:, a], axis=1), length, atol=FK_TOLERANCE
            )


def test_paper_shoulders_are_table_one() -> None:
    """Table I: p_s,1 = (0, 0, 0), p_s,2 = (100, 0, 0)."""
    model = preset("paper")
    np.testing.assert_allclose(model.arms[0].shoulder, [0.0, 0.0, 0.0], atol=FK_TOLERANCE)
    np.testing.assert_allclose(model.arms[1].shoulder, [100.0, 0.0, 0.0], atol=FK_TOLERANCE)


def test_single_configuration_is_accepted_as_one_row() -> None:
    model = preset("paper")
    q = np.zeros(7)
    np.testing.assert_allclose(frames(model.arms[0], q)[0], frames(model.arms[0], q[None])[0])
