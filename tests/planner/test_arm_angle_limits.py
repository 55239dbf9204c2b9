"""Feasible arm-angle intervals against an independent check: for random wrist-hand poses the
arm angle is sampled on a fine grid, each sample is solved by the IK, its configuration is put
through the checker's forward kinematics (the pose must be reproduced) and its joints are
checked against the limits; the closed-form intervals must agree everywhere except within
BOUNDARY_TOLERANCE of one of their own boundaries."""

from __future__ import annotations

from itertools import pairwise

import numpy as np
import pytest
from twinarm.evaluation import checker
from twinarm.planner import preset
from twinarm.planner._arm_angle_limits import arm_angle_joints, feasible_arm_angles
from twinarm.planner._inverse_kinematics import arm_angle, branches_of, solve_arm_angle

MODELS = {name: preset(name) for name in ("paper", "dual-iiwa14")}
GRID = np.linspace(-np.pi, np.pi, 7201)
"""Arm angles (rad) of the independent check: 0.05 deg apart."""
BOUNDARY_TOLERANCE = 2.0 * (GRID[1] - GRID[0])
"""rad: a grid sample this close to a computed interval boundary may fall on either side."""
JOINT_TOLERANCE = 1e-9
"""rad: the closed-form joints against the IK's, and against the configuration itself."""
POSE_TOLERANCE = 1e-9
"""Model units: the checker's wrist and hand of an IK solution against the pose."""
POSES = 12
"""Random poses per arm and preset."""
SHRINK = 0.9
"""Share of each joint's range the limits of the check keep (about its middle), so that the
feasible set is a proper union of intervals and not the whole circle."""
HINGE_SHRINK = 0.5
"""The same share for the hinges (joints 2 and 6), which otherwise seldom bind."""


def wrapped(angle: np.ndarray) -> np.ndarray:
    """Angles mapped to (-pi, pi]."""
    return np.angle(np.exp(1j * angle))


def poses(name: str, arm_index: int) -> list[np.ndarray]:
    """Random in-limit configurations (7,) rad of one arm, seeded."""
    limits = MODELS[name].arms[arm_index].position_limits
    rng = np.random.default_rng(1000 * arm_index + len(name))
    return [rng.uniform(limits[:, 0], limits[:, 1]) for _ in range(POSES)]


def cases() -> list[tuple[str, int, int]]:
    return [(name, arm, k) for name in sorted(MODELS) for arm in (0, 1) for k in range(POSES)]


def check_limits(name: str, arm_index: int) -> np.ndarray:
    """Shape (7, 2) rad: SHRINK of each joint range about its middle (HINGE_SHRINK for the
    hinges, joints 2 and 6)."""
    limits = MODELS[name].arms[arm_index].position_limits
    middle = limits.mean(axis=1)
    shrink = np.full(7, SHRINK)
    shrink[[1, 5]] = HINGE_SHRINK
    half = (limits[:, 1] - limits[:, 0]) / 2.0 * shrink
    return np.stack([middle - half, middle + half], axis=1)


@pytest.mark.parametrize(("name", "arm_index", "k"), cases())
def test_intervals_agree_with_ik_on_a_fine_grid(name: str, arm_index: int, k: int) -> None:
    model = MODELS[name]
    arm = model.arms[arm_index]
    document_arm = model.to_document()["arms"][arm_index]
    q = poses(name, arm_index)[k]
    p = checker.arm_points(document_arm, q[None])[0]
    wrist, hand = p[3], (p[4] - p[3]) / np.linalg.norm(p[4] - p[3])
    branches = branches_of(arm, q)
    limits = check_limits(name, arm_index)
    limits[[3, 6]] = arm.position_limits[[3, 6]]  # joints that no arm angle moves
    joints = arm_angle_joints(arm, wrist[None], hand[None], q[6:7], branches)
    feasible = feasible_arm_angles(joints, limits)

    n = len(GRID)
    solved = solve_arm_angle(
        arm,
        np.repeat(wrist[None], n, 0),
        GRID,
        np.repeat(hand[None], n, 0),
        np.full(n, q[6]),
        branches,
        q,
    )
    reached = checker.arm_points(document_arm, solved)
    np.testing.assert_allclose(reached[:, 3], np.repeat(wrist[None], n, 0), atol=POSE_TOLERANCE)
    directions = reached[:, 4] - reached[:, 3]
    directions /= np.linalg.norm(directions, axis=1)[:, None]
    np.testing.assert_allclose(directions, np.repeat(hand[None], n, 0), atol=POSE_TOLERANCE)
    closed_form = joints.joints(GRID[None])[0]
    assert np.abs(wrapped(closed_form - solved)).max() < JOINT_TOLERANCE

    inside = np.all((solved >= limits[:, 0]) & (solved <= limits[:, 1]), axis=1)
    computed = feasible.contains(GRID[None])[0]
    edges = feasible.edges[0][feasible.edges[0] < np.pi]
    near_edge = np.min(np.abs(GRID[:, None] - edges[None, :]), axis=1) <= BOUNDARY_TOLERANCE
    disagree = (inside != computed) & ~near_edge
    assert not disagree.any(), GRID[disagree]
    assert inside.any() or not computed.any()


@pytest.mark.parametrize(("name", "arm_index", "k"), cases()[::4])
def test_the_poses_own_arm_angle_reproduces_its_joints(name: str, arm_index: int, k: int) -> None:
    arm = MODELS[name].arms[arm_index]
    document_arm = MODELS[name].to_document()["arms"][arm_index]
    q = poses(name, arm_index)[k]
    p = checker.arm_points(document_arm, q[None])[0]
    hand = (p[4] - p[3]) / np.linalg.norm(p[4] - p[3])
    joints = arm_angle_joints(arm, p[3][None], hand[None], q[6:7], branches_of(arm, q))
    psi = arm_angle(arm, q[None])
    assert np.abs(wrapped(joints.joints(psi[None])[0, 0] - q)).max() < JOINT_TOLERANCE
    feasible = feasible_arm_angles(joints, arm.position_limits)
    assert feasible.contains(psi[None])[0, 0]  # the pose itself is within its limits


def test_intervals_are_disjoint_sorted_and_hold_their_nearest_points() -> None:
    name, arm_index = "dual-iiwa14", 0
    arm = MODELS[name].arms[arm_index]
    document_arm = MODELS[name].to_document()["arms"][arm_index]
    limits = check_limits(name, arm_index)
    limits[[3, 6]] = arm.position_limits[[3, 6]]
    found_split = False
    for q in poses(name, arm_index):
        p = checker.arm_points(document_arm, q[None])[0]
        hand = (p[4] - p[3]) / np.linalg.norm(p[4] - p[3])
        joints = arm_angle_joints(arm, p[3][None], hand[None], q[6:7], branches_of(arm, q))
        feasible = feasible_arm_angles(joints, limits)
        intervals = feasible.intervals(0)
        found_split |= len(intervals) > 1
        for (lo, hi), (next_lo, _) in pairwise(intervals):
            assert lo < hi < next_lo
        for psi in np.linspace(-3.0, 3.0, 13):
            nearest = feasible.nearest(0, float(psi))
            if nearest is None:
                assert not intervals
                continue
            on_circle = float(wrapped(np.array(nearest)))
            assert feasible.contains(np.array([[nearest]]))[0, 0] or any(
                abs(on_circle - bound) < 1e-12 for interval in intervals for bound in interval
            )
            gap = abs(float(wrapped(np.array(nearest - psi))))
            grid = np.linspace(-np.pi, np.pi, 3601)
            grid_inside = feasible.contains(grid[None])[0]
            assert gap <= np.abs(wrapped(grid[grid_inside] - psi)).min() + 1e-12
            inside = feasible.interval_of(0, float(psi))
            if inside is not None:
                assert inside[0] <= psi <= inside[1]
                assert nearest == pytest.approx(psi)
    assert found_split  # the check limits do split some feasible sets


def test_one_branch_per_pose_gives_each_branchs_joints_and_cells() -> None:
    """All 8 branches of one pose in one batch (branch signs per pose) give the same joints and
    feasible cells as one call per branch (the pose goals' use)."""
    arm = preset("dual-iiwa14").arms[0]
    wrist, hand = np.array([[0.5, 0.3, 0.5]]), np.array([[0.0, 0.0, -1.0]])
    branches = [(a, b, c) for a in (1, -1) for b in (1, -1) for c in (1, -1)]
    signs = np.array(branches).T
    batch = arm_angle_joints(
        arm, np.tile(wrist, (8, 1)), np.tile(hand, (8, 1)), np.zeros(8), tuple(signs)
    )
    psi = np.linspace(-3.0, 3.0, 7)
    joints = batch.joints(np.tile(psi, (8, 1)))
    cells = feasible_arm_angles(batch, arm.position_limits)
    for k, branch in enumerate(branches):
        alone = arm_angle_joints(arm, wrist, hand, np.zeros(1), branch)
        assert np.array_equal(joints[k], alone.joints(psi[None])[0])
        assert np.array_equal(batch.sample(k).joints(psi[None]), alone.joints(psi[None]))
        one = feasible_arm_angles(alone, arm.position_limits)
        assert cells.intervals(k) == one.intervals(0)
