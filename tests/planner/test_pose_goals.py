"""Goals as hand poses: the closed-form IK solutions and the chosen goal, checked with the
checker's own forward kinematics (``twinarm.evaluation._forward_kinematics``), never the
planner's."""

from __future__ import annotations

import math

import numpy as np
import pytest
from twinarm.evaluation import _forward_kinematics as checker_fk
from twinarm.planner import PlanningError, RobotModel, plan, preset
from twinarm.planner._errors import (
    ALL_SOLUTIONS_IN_COLLISION,
    INVALID_INPUT,
    NO_SOLUTION_WITHIN_LIMITS,
    UNREACHABLE,
)
from twinarm.planner._pose_goals import ik_query

POSE_TOLERANCE = 1e-9
"""Model units and rad: the issue's bound on a chosen goal's pose error."""
MODELS = {name: preset(name) for name in ("dual-iiwa14", "paper")}
DRAWN = {
    "dual-iiwa14": np.array(
        [0.4, 0.6, 0.2, -1.3, 0.3, 0.9, 0.5, -0.4, 0.6, -0.2, -1.3, -0.3, 0.9, -0.5]
    ),
    "paper": np.array([0.3, 0.5, 0.1, -1.0, 0.2, 0.6, 0.3, -0.3, 0.5, -0.1, -1.0, -0.2, 0.6, -0.3]),
}
"""A valid goal configuration per model, whose tool poses are the pose goals."""


def rpy(values: list[float]) -> np.ndarray:
    return checker_fk.rpy_matrix(values)


def tool_poses(document: dict, q: np.ndarray) -> list[np.ndarray]:
    """Per arm, the tool frame (4, 4) at q (14,) by the checker's FK and the document's
    ``tool_frame``."""
    out = []
    for i, arm in enumerate(document["arms"]):
        flange = checker_fk.frames(arm, q[7 * i : 7 * i + 7])[0, 7]
        offset = np.eye(4)
        if "tool_frame" in arm:
            offset[:3, :3] = rpy(arm["tool_frame"]["rpy"])
            offset[:3, 3] = arm["tool_frame"]["xyz"]
        out.append(flange @ offset)
    return out


def quaternion(R: np.ndarray) -> list[float]:
    """[x, y, z, w] of a rotation matrix (Shepperd's method, the largest-component branch)."""
    w2 = [
        1 + R[0, 0] + R[1, 1] + R[2, 2],
        1 + R[0, 0] - R[1, 1] - R[2, 2],
        1 - R[0, 0] + R[1, 1] - R[2, 2],
        1 - R[0, 0] - R[1, 1] + R[2, 2],
    ]
    k = int(np.argmax(w2))
    s = 2.0 * math.sqrt(w2[k])
    if k == 0:
        q = [(R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s, s / 4]
    elif k == 1:
        q = [s / 4, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s, (R[2, 1] - R[1, 2]) / s]
    elif k == 2:
        q = [(R[0, 1] + R[1, 0]) / s, s / 4, (R[1, 2] + R[2, 1]) / s, (R[0, 2] - R[2, 0]) / s]
    else:
        q = [(R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, s / 4, (R[1, 0] - R[0, 1]) / s]
    return [float(v) for v in q]


def goals_of(document: dict, q: np.ndarray) -> list[dict]:
    return [
        {"position": T[:3, 3].tolist(), "orientation": quaternion(T[:3, :3])}
        for T in tool_poses(document, q)
    ]


def errors(document: dict, q: np.ndarray, goals: list[dict]) -> tuple[float, float]:
    """Largest position and angle error of both arms' tool frames at q against goals."""
    worst = [0.0, 0.0]
    for T, goal in zip(tool_poses(document, q), goals, strict=True):
        x, y, z, w = goal["orientation"]
        target = np.array(
            [
                [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
            ]
        )
        worst[0] = max(worst[0], float(np.linalg.norm(T[:3, 3] - goal["position"])))
        chord = np.linalg.norm(T[:3, :3] - target) / (2 * math.sqrt(2))
        worst[1] = max(worst[1], 2 * math.asin(min(chord, 1.0)))
    return worst[0], worst[1]


@pytest.mark.parametrize("name", MODELS)
def test_every_ik_solution_reaches_the_pose_by_the_checkers_kinematics(name: str) -> None:
    model = MODELS[name]
    document = model.to_document()
    goals = goals_of(document, DRAWN[name])
    arms = ik_query(model, goals)
    limits = model.position_limits
    for i, (solutions, durations) in enumerate(arms):
        assert len(solutions.q) > 100  # 8 branches over the feasible arm angles
        assert (np.diff(durations) >= 0).all()
        assert len({tuple(b) for b in solutions.branch}) > 1
        for q in solutions.q:
            full = DRAWN[name].copy()
            full[7 * i : 7 * i + 7] = q
            position, angle = errors(document, full, goals)
            assert position <= POSE_TOLERANCE and angle <= POSE_TOLERANCE
        arm_limits = limits[7 * i : 7 * i + 7]
        assert ((solutions.q >= arm_limits[:, 0]) & (solutions.q <= arm_limits[:, 1])).all()


@pytest.mark.parametrize("name", MODELS)
def test_a_pose_goal_plan_ends_at_the_pose(name: str) -> None:
    model = MODELS[name]
    document = model.to_document()
    goals = goals_of(document, DRAWN[name])
    start = np.zeros(14)
    result = plan(model, start, goal_poses=goals)
    end = result.trajectory.positions[-1]
    position, angle = errors(document, end, goals)
    assert position <= POSE_TOLERANCE and angle <= POSE_TOLERANCE
    assert np.array_equal(result.trajectory.positions[0], start)
    report = result.report.goal_poses
    assert report is not None and len(report) == 2
    for choice in report:
        assert choice.position_error <= POSE_TOLERANCE and choice.angle_error <= POSE_TOLERANCE
        assert 0 < choice.checked <= choice.solutions
        assert set(choice.branch) <= {-1, 1}
    assert "goal_poses" in result.report.timing.stages
    again = plan(model, start, goal_poses=goals)
    assert np.array_equal(again.trajectory.positions, result.trajectory.positions)
    to_drawn = plan(model, start, DRAWN[name])
    assert result.report.duration <= to_drawn.report.duration * (1 + 1e-9)


def test_a_tool_frame_is_the_frame_placed() -> None:
    document = preset("dual-iiwa14").to_document()
    for arm in document["arms"]:
        arm["tool_frame"] = {"xyz": [0.0, 0.02, 0.12], "rpy": [0.1, -0.2, 0.3]}
    model = RobotModel.from_document(document)
    assert RobotModel.from_document(model.to_document()).to_document() == model.to_document()
    goals = goals_of(document, DRAWN["dual-iiwa14"])
    result = plan(model, np.zeros(14), goal_poses=goals)
    position, angle = errors(document, result.trajectory.positions[-1], goals)
    assert position <= POSE_TOLERANCE and angle <= POSE_TOLERANCE


def test_a_pinned_arm_angle_is_kept() -> None:
    model = MODELS["dual-iiwa14"]
    goals = goals_of(model.to_document(), DRAWN["dual-iiwa14"])
    goals[0]["arm_angle"] = 0.4
    result = plan(model, np.zeros(14), goal_poses=goals)
    assert result.report.goal_poses[0].arm_angle == pytest.approx(0.4, abs=1e-12)


def test_a_pinned_arm_angle_outside_the_limits_has_no_solution() -> None:
    model = MODELS["dual-iiwa14"]
    goals = goals_of(model.to_document(), DRAWN["dual-iiwa14"])
    goals[1]["arm_angle"] = 2.0
    document = model.to_document()
    document["arms"][1]["position_limits"][2] = [-0.05, 0.05]  # joint 3 all but fixed
    narrow = RobotModel.from_document(document)
    with pytest.raises(PlanningError) as error:
        plan(narrow, np.zeros(14), goal_poses=goals)
    assert error.value.code == NO_SOLUTION_WITHIN_LIMITS
    assert "arm 'right'" in error.value.message and "pinned arm angle 2 rad" in error.value.message


def test_a_pose_out_of_reach_is_unreachable_naming_the_arm_and_how_far() -> None:
    model = MODELS["dual-iiwa14"]
    goals = goals_of(model.to_document(), DRAWN["dual-iiwa14"])
    goals[1]["position"] = [goals[1]["position"][0] + 3.0, *goals[1]["position"][1:]]
    with pytest.raises(PlanningError) as error:
        plan(model, np.zeros(14), goal_poses=goals)
    assert error.value.code == UNREACHABLE
    assert "arm 'right'" in error.value.message and "beyond its reach" in error.value.message
    assert error.value.detail["field"] == "goal_poses[1]"
    assert 2.0 < error.value.detail["beyond"] < 3.0


def test_a_pose_without_a_solution_within_limits_has_its_own_code() -> None:
    document = preset("dual-iiwa14").to_document()
    document["arms"][0]["position_limits"][3] = [-2.0, -1.8]  # the elbow cannot bend 1.3 rad
    model = RobotModel.from_document(document)
    goals = goals_of(document, DRAWN["dual-iiwa14"])
    start = np.zeros(14)
    start[3] = -1.9
    with pytest.raises(PlanningError) as error:
        plan(model, start, goal_poses=goals)
    assert error.value.code == NO_SOLUTION_WITHIN_LIMITS
    assert "arm 'left'" in error.value.message and error.value.detail["field"] == "goal_poses[0]"


def test_every_solution_in_collision_names_the_bodies() -> None:
    model = MODELS["dual-iiwa14"]
    goals = goals_of(model.to_document(), DRAWN["dual-iiwa14"])
    hand = goals[0]["position"]
    box = {"type": "sphere", "name": "ball", "center": hand, "radius": 0.03}
    with pytest.raises(PlanningError) as error:
        plan(model, np.zeros(14), goal_poses=goals, obstacles=[box])
    assert error.value.code == ALL_SOLUTIONS_IN_COLLISION
    assert "arm 'left'" in error.value.message
    assert "obstacle.ball" in error.value.detail["bodies"]
    assert error.value.detail["bodies"][0].startswith("left.")


@pytest.mark.parametrize(
    "change, field",
    [
        (lambda g: g[1].update(orientation=[0.0, 0.0, 0.0, 1.1]), "goal_poses[1].orientation"),
        (
            lambda g: g[0].update(orientation=[0.0, 0.0, float("nan"), 1.0]),
            "goal_poses[0].orientation",
        ),
        (lambda g: g[0].update(position=[0.0, 1.0]), "goal_poses[0].position"),
        (lambda g: g.pop(), "goal_poses"),
        (lambda g: g[0].update(arm_angle=float("inf")), "goal_poses[0].arm_angle"),
    ],
)
def test_bad_pose_goals_are_invalid_input_naming_the_field(change, field) -> None:
    model = MODELS["dual-iiwa14"]
    goals = goals_of(model.to_document(), DRAWN["dual-iiwa14"])
    change(goals)
    with pytest.raises(PlanningError) as error:
        plan(model, np.zeros(14), goal_poses=goals)
    assert error.value.code == INVALID_INPUT
    assert error.value.detail["field"] == field
    assert field in error.value.message


def test_a_pose_goal_with_a_joint_goal_is_refused() -> None:
    model = MODELS["dual-iiwa14"]
    goals = goals_of(model.to_document(), DRAWN["dual-iiwa14"])
    with pytest.raises(PlanningError) as error:
        plan(model, np.zeros(14), DRAWN["dual-iiwa14"], goal_poses=goals)
    assert error.value.code == INVALID_INPUT and error.value.detail["field"] == "goal_poses"


@pytest.mark.parametrize("name", MODELS)
def test_the_ik_query_finds_the_reference_itself_first(name: str) -> None:
    """With the drawn configuration as the reference, its own arm angle is among those tried,
    so the drawn configuration is a solution, and the quickest (no motion)."""
    model = MODELS[name]
    goals = goals_of(model.to_document(), DRAWN[name])
    for i, (solutions, durations) in enumerate(ik_query(model, goals, DRAWN[name])):
        assert np.abs(solutions.q[0] - DRAWN[name][7 * i : 7 * i + 7]).max() < 1e-9
        assert durations[0] < 1e-6
