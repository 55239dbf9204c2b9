"""The path's own repairs: joint-limit and clearance offsets of the elbow and the hand,
checked with the independent checker on the path itself (before any time law)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from old_world import version_1_document
from twinarm.evaluation import checker
from twinarm.evaluation.scenarios import crossing_scenarios, random_scenarios, uniform_scenarios
from twinarm.planner import PlanOptions, plan, preset
from twinarm.planner._clearance_repair import keep_clear, toward_strategy
from twinarm.planner._elbows import strategy_elbows
from twinarm.planner._limit_repair import respect_limits
from twinarm.planner._model import RobotModel
from twinarm.planner._offsets import LimitCorrection
from twinarm.planner._path import ArmPath, arm_path
from twinarm.planner._wrists import plan_wrists


def _axis_model() -> RobotModel:
    """dual-iiwa14 with a safety distance of 0.14 m: here the distance between link axes that
    the paper's method steers by (the wrist bodies' radii plus the gap, as the planner asks of
    it), and that the scenarios keep between the arms' axes."""
    document = preset("dual-iiwa14").to_document()
    document["safety_distance"] = 0.14
    return RobotModel.from_document(document)


def _version_1_model() -> RobotModel:
    """The version 1 dual-iiwa14 document (links of radius 0.06 m, 0.14 m between axes): its
    plans keep the 0.14 m between the arms' axes that these scenarios were drawn for."""
    document = preset("dual-iiwa14").to_document()
    document["safety_distance"] = 0.14
    for key in ("world", "allowed_contacts"):
        del document[key]
    for arm in document["arms"]:
        del arm["links"]
        arm["link_radius"] = 0.06
    return RobotModel.from_document(document)


MODEL = _axis_model()
PLANNED = _version_1_model()
DRAWN_FOR = version_1_document("dual-iiwa14")
"""PLANNED's version 1 document, which the seeded scenarios below were picked from: the
families draw for it what they drew before the collision world (for MODEL, a version 2
document, they now draw in the new world)."""
DOCUMENT = MODEL.to_document()
SAFETY = MODEL.safety_distance
PUSH_MARGIN = 1.05
"""The wrist push the planner's first attempt uses (times the safety distance)."""
DENSE = np.linspace(0.0, 1.0, 1001)
"""Conditional times at which the path is examined."""
ENDPOINT = 1e-9
"""rad: the path's ends against start and goal."""


def first_attempt(start: np.ndarray, goal: np.ndarray) -> ArmPath:
    """The first attempt's path, before any repair."""
    ends = [
        checker.arm_points(
            DOCUMENT["arms"][i], np.stack([start[7 * i : 7 * i + 7], goal[7 * i : 7 * i + 7]])
        )
        for i in range(2)
    ]
    wrists = plan_wrists(
        np.stack([ends[0][0, 3], ends[1][0, 3]]),
        np.stack([ends[0][1, 3], ends[1][1, 3]]),
        SAFETY,
        MODEL.arms[1].shoulder - MODEL.arms[0].shoulder,
        SAFETY * PUSH_MARGIN,
    )
    return arm_path(MODEL, start, goal, wrists)


def path_of(index: int) -> tuple[ArmPath, np.ndarray, np.ndarray]:
    """The first attempt's path of seeded random scenario ``index``, limits already repaired."""
    scenario = random_scenarios(DRAWN_FOR, 12, 0)[index]
    path = respect_limits(first_attempt(scenario.start, scenario.goal), MODEL.position_limits)
    return path, scenario.start, scenario.goal


def least_distance(path: ArmPath) -> float:
    """The checker's least inter-arm link distance along the path, model units."""
    return float(checker.link_distance(DOCUMENT, path.evaluate(DENSE)[0])[0].min())


def test_keep_clear_turns_a_hand_or_elbow_until_the_links_keep_their_distance() -> None:
    path, start, goal = path_of(0)
    assert path.arm_angle_adjusted == (False, False)
    assert least_distance(path) < SAFETY  # the strategy alone brings the links too close
    repaired = keep_clear(path, SAFETY, MODEL.position_limits)
    assert path.arm_angle_adjusted == (False, False)  # a repair makes a new path
    assert least_distance(path) < SAFETY
    path = repaired
    assert any(path.arm_angle_adjusted)
    assert least_distance(path) >= SAFETY
    q = path.evaluate(np.array([0.0, 1.0]))[0]
    np.testing.assert_allclose(q[0], start, atol=ENDPOINT)
    np.testing.assert_allclose(q[1], goal, atol=ENDPOINT)


@pytest.mark.parametrize("index", [2, 5, 8])
def test_respect_limits_keeps_every_joint_inside_its_range(index: int) -> None:
    path, _, _ = path_of(index)
    assert any(path.arm_angle_adjusted)
    q = path.evaluate(DENSE)[0]
    limits = np.vstack([arm["position_limits"] for arm in DOCUMENT["arms"]])
    assert np.all(q >= limits[:, 0]) and np.all(q <= limits[:, 1])


def test_a_path_within_limits_and_clear_is_left_as_the_strategy_made_it() -> None:
    """Scenario 2 is clear; only its second arm's limits needed the repair (its wrist joint
    winds past its limit; joint 4's brush with its margin is left to the verification)."""
    path, _, _ = path_of(2)
    assert path.arm_angle_adjusted == (False, True)
    before = path.evaluate(DENSE)[0]
    path = keep_clear(path, SAFETY, MODEL.position_limits)
    assert path.arm_angle_adjusted == (False, True)
    np.testing.assert_array_equal(path.evaluate(DENSE)[0], before)


@pytest.mark.parametrize(("index", "adjusted"), [(0, (False, True)), (5, (True, False))])
def test_the_report_says_which_arm_left_the_strategy(
    index: int, adjusted: tuple[bool, bool]
) -> None:
    """Scenario 0 needs the clearance repair on the second arm, 5 the limit repair on the first
    (see the tests above); the paper strategy's plan must say so, and pass the checker."""
    scenario = random_scenarios(DRAWN_FOR, 12, 0)[index]
    result = plan(PLANNED, scenario.start, scenario.goal, PlanOptions(strategy="paper_strategy"))
    assert result.report.method == "paper_strategy"
    assert result.report.arm_angle_adjusted == adjusted
    t = result.trajectory
    assert (
        checker.check_trajectory(
            DRAWN_FOR,  # PLANNED's document: the world the plan was asked for
            scenario.start,
            scenario.goal,
            t.time_from_start,
            t.positions,
            t.velocities,
            t.accelerations,
        )
        == []
    )


def test_the_coincident_centres_case_is_used_exactly_when_stage_one_pushes() -> None:
    """Where both fades are zero (the first intermediate point, or t = 1/2 without a push) the
    path's elbows are stage 2's: eq. 17-18 alone without a push, with the coincident-centres
    case on a side of +-1 with one."""
    scenarios = random_scenarios(DRAWN_FOR, 12, 0) + crossing_scenarios(DRAWN_FOR, 6, 0)
    seen = set()
    for scenario in scenarios:
        path = first_attempt(scenario.start, scenario.goal)
        pushed = path.wrists.pushes > 0
        assert (path.over in (1.0, -1.0)) if pushed else (path.over == 0.0)
        seen.add(pushed)
        t = np.array([path.wrists.times[1] if pushed else 0.5])
        _, elbows, _ = path.geometry(t)
        expected = strategy_elbows(MODEL.arms, path.wrists.at(t), path.over)
        np.testing.assert_allclose(elbows, expected, atol=ENDPOINT)
    assert seen == {True, False}


def _paper_axis_model() -> RobotModel:
    """The paper preset with its r_t = 10 as the safety distance: the distance between wrist
    axes its method steers by, and that its crossing scenarios bring the wrists within."""
    document = preset("paper").to_document()
    document["safety_distance"] = 10.0
    return RobotModel.from_document(document)


PAPER = _paper_axis_model()
PAPER_DOCUMENT = PAPER.to_document()
WRIST_TOLERANCE = 1e-7
"""Model units: the wrist kept by an arm's joint-limit correction."""
ROLL_TOLERANCE = 1e-9
"""rad and model units: what a hand-azimuth correction changes besides joint 5."""


def paper_least_intervention(index: int) -> ArmPath:
    """The least-intervention path of the paper preset's seeded crossing scenario ``index``
    (first push), turned towards the strategy where the arms come close, before the limits."""
    scenario = crossing_scenarios(version_1_document("paper"), 12, 0)[index]
    ends = [
        checker.arm_points(
            PAPER_DOCUMENT["arms"][i],
            np.stack([scenario.start[7 * i : 7 * i + 7], scenario.goal[7 * i : 7 * i + 7]]),
        )
        for i in range(2)
    ]
    safety = PAPER.safety_distance
    wrists = plan_wrists(
        np.stack([ends[0][0, 3], ends[1][0, 3]]),
        np.stack([ends[0][1, 3], ends[1][1, 3]]),
        safety,
        PAPER.arms[1].shoulder - PAPER.arms[0].shoulder,
        safety * PUSH_MARGIN,
    )
    path = arm_path(PAPER, scenario.start, scenario.goal, wrists, least_intervention=True)
    return toward_strategy(path, safety)


def test_the_elbow_and_the_hand_turn_by_a_uniform_correction_of_one_arm() -> None:
    """Crossing scenario 2 of the paper preset: the second arm leaves its limits; the repair
    turns only that arm (by its closed-form corrections, no trial offsets), whose joints are
    then within their limits with its wrist where it was (here the hand's turn alone does
    it), and the first arm does not move (its
    own brush with a limit between reference samples is left to the verification)."""
    path = paper_least_intervention(2)
    limits = np.vstack([arm["position_limits"] for arm in PAPER_DOCUMENT["arms"]])
    q_before = path.evaluate(DENSE)[0]
    assert np.any((q_before[:, 7:] < limits[7:, 0]) | (q_before[:, 7:] > limits[7:, 1]))
    repaired = respect_limits(path, PAPER.position_limits, PAPER.safety_distance)
    assert repaired.offsets.limits[0] is None and repaired.offsets.limits[1] is not None
    assert repaired.offsets.arm_angle == (0.0, 0.0) and repaired.offsets.hand == (0.0, 0.0)
    q = repaired.evaluate(DENSE)[0]
    assert np.all(q[:, 7:] >= limits[7:, 0]) and np.all(q[:, 7:] <= limits[7:, 1])
    np.testing.assert_array_equal(q[:, :7], q_before[:, :7])
    before = checker.arm_points(PAPER_DOCUMENT["arms"][1], q_before[:, 7:])
    after = checker.arm_points(PAPER_DOCUMENT["arms"][1], q[:, 7:])
    np.testing.assert_allclose(after[:, 3], before[:, 3], atol=WRIST_TOLERANCE)
    assert np.abs(after[:, 2:] - before[:, 2:]).max() > 1.0  # the elbow or the hand moved
    np.testing.assert_allclose(q[[0, -1]], q_before[[0, -1]], atol=ENDPOINT)


def rodrigues(v: np.ndarray, axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Vectors v (N, 3) turned about unit axes (N, 3) by angles (N,) rad, right-handed."""
    c, s = np.cos(angle)[:, None], np.sin(angle)[:, None]
    along = np.sum(axis * v, axis=1)[:, None]
    return v * c + np.cross(axis, v) * s + axis * along * (1.0 - c)


def test_a_hand_azimuth_correction_turns_joint_5_one_for_one_and_nothing_else() -> None:
    """The premise of the exact hand correction: turning the hand about the forearm by d(t)
    adds d(t) to joint 5 and leaves every other joint; checked through the checker's forward
    kinematics (elbow and wrist unchanged, the hand direction turned about the forearm)."""
    path = paper_least_intervention(2)
    grid = np.linspace(0.0, 1.0, 257)
    turn = 0.7 * np.sin(np.pi * grid) ** 3
    offsets = replace(path.offsets, limits=(None, LimitCorrection(np.zeros_like(grid), turn)))
    q_before = path.evaluate(DENSE)[0]
    q = path.with_offsets(offsets).evaluate(DENSE)[0]
    expected = np.interp(DENSE, grid, turn)
    np.testing.assert_allclose(q[:, 11] - q_before[:, 11], expected, atol=ROLL_TOLERANCE)
    others = [k for k in range(14) if k != 11]
    np.testing.assert_allclose(q[:, others], q_before[:, others], atol=ROLL_TOLERANCE)
    before = checker.arm_points(PAPER_DOCUMENT["arms"][1], q_before[:, 7:])
    after = checker.arm_points(PAPER_DOCUMENT["arms"][1], q[:, 7:])
    np.testing.assert_allclose(after[:, :4], before[:, :4], atol=ROLL_TOLERANCE)
    forearm = before[:, 3] - before[:, 2]
    forearm /= np.linalg.norm(forearm, axis=1)[:, None]
    turned = rodrigues(before[:, 4] - before[:, 3], forearm, expected)
    np.testing.assert_allclose(after[:, 4] - after[:, 3], turned, atol=ROLL_TOLERANCE)


def test_a_hand_carried_with_the_elbow_keeps_joints_4_to_7() -> None:
    """The premise of the carried correction: turning the elbow about the shoulder-wrist axis
    by psi(t) with the hand turned likewise moves joints 1 to 3 only; checked through the
    checker's forward kinematics (wrist kept, elbow and hand direction turned about the axis)."""
    path = paper_least_intervention(2)
    grid = np.linspace(0.0, 1.0, 257)
    turn = 0.5 * np.sin(np.pi * grid) ** 3
    offsets = replace(path.offsets, limits=(None, LimitCorrection(turn, carried=True)))
    q_before = path.evaluate(DENSE)[0]
    q = path.with_offsets(offsets).evaluate(DENSE)[0]
    np.testing.assert_allclose(q[:, 10:], q_before[:, 10:], atol=ROLL_TOLERANCE)
    np.testing.assert_array_equal(q[:, :7], q_before[:, :7])
    assert np.abs(q[:, 7:10] - q_before[:, 7:10]).max() > 0.1
    arm = PAPER_DOCUMENT["arms"][1]
    before = checker.arm_points(arm, q_before[:, 7:])
    after = checker.arm_points(arm, q[:, 7:])
    np.testing.assert_allclose(after[:, 3], before[:, 3], atol=ROLL_TOLERANCE)
    axis = before[:, 3] - before[:, 0]
    axis /= np.linalg.norm(axis, axis=1)[:, None]
    expected = np.interp(DENSE, grid, turn)
    for k in (2, 4):
        turned = rodrigues(before[:, k] - before[:, 0], axis, expected)
        np.testing.assert_allclose(after[:, k] - after[:, 0], turned, atol=ROLL_TOLERANCE)


def test_a_wrist_joint_wound_past_its_limit_is_undone_without_trial_steps() -> None:
    """Random scenario 5 (seed 0): the hand's own motion winds the first arm's joint 5 past
    its limit, which no elbow turn with the hand kept undoes; the exact correction turns the
    hand about the forearm too and the arm ends within its limits, clear of the other."""
    scenario = random_scenarios(DRAWN_FOR, 12, 0)[5]
    path = first_attempt(scenario.start, scenario.goal)
    limits = np.vstack([arm["position_limits"] for arm in DOCUMENT["arms"]])
    q_before = path.evaluate(DENSE)[0]
    assert np.any((q_before[:, 4] < limits[4, 0]) | (q_before[:, 4] > limits[4, 1]))
    repaired = respect_limits(path, MODEL.position_limits, SAFETY)
    assert repaired.offsets.arm_angle == (0.0, 0.0) and repaired.offsets.hand == (0.0, 0.0)
    correction = repaired.offsets.limits[0]
    assert correction is not None and correction.hand is not None
    assert np.abs(correction.hand).max() > 0.1
    q = repaired.evaluate(DENSE)[0]
    assert np.all(q >= limits[:, 0]) and np.all(q <= limits[:, 1])
    assert least_distance(repaired) > SAFETY
    np.testing.assert_allclose(q[[0, -1]], q_before[[0, -1]], atol=ENDPOINT)


def test_a_margin_brush_at_the_ends_alone_does_not_break_the_repair() -> None:
    """Uniform scenario 28 (seed 0) enters a joint's clearance margin only where its start or
    goal already lies in it: the repair has no span to turn over and must still plan."""
    scenario = uniform_scenarios(MODEL, 29, 0)[28]
    result = plan(PLANNED, scenario.start, scenario.goal)
    assert checker.plan_violations(DOCUMENT, scenario.start, scenario.goal, result) == []
