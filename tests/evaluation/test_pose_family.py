"""The pose-goal family: drawn like the random family, planned to poses, checked independently."""

from __future__ import annotations

import numpy as np
from twinarm.evaluation import _pose_goals as pose_goals
from twinarm.evaluation import runner
from twinarm.evaluation.scenarios import FAMILIES, Scenario
from twinarm.planner import preset


def test_pose_scenarios_are_the_random_familys_with_the_goals_poses() -> None:
    model = preset()
    drawn = FAMILIES["random"](model.to_document(), 3, 5)
    poses = FAMILIES["pose"](model, 3, 5)
    assert [s.name for s in poses] == [s.name.replace("-random-", "-pose-") for s in drawn]
    for pose, random in zip(poses, drawn, strict=True):
        assert np.array_equal(pose.goal, random.goal) and len(pose.goal_poses) == 2
        position, angle = pose_goals.pose_errors(model.to_document(), pose.goal, pose.goal_poses)
        assert position <= 1e-12 and angle <= 1e-12
        again = Scenario.from_document(pose.to_document())
        assert again.goal_poses == pose.goal_poses


def test_a_pose_scenario_plans_to_its_poses_and_passes_the_checker() -> None:
    model = preset()
    (scenario,) = FAMILIES["pose"](model, 1, 0)
    outcome = pose_goals.evaluate(model, scenario)
    assert outcome.code is None and outcome.violations == []
    assert outcome.position_error <= 1e-9 and outcome.angle_error <= 1e-9
    figures = pose_goals.summarise([outcome])
    assert figures["success"] == 1.0 and figures["rejections"] == 0
    evaluated = runner.evaluate_scenario(model, model.to_document(), scenario)
    assert evaluated.family == "pose" and evaluated.code is None and evaluated.violations == []


def test_the_quaternion_of_a_rotation_turns_back_into_it() -> None:
    rng = np.random.default_rng(3)
    for _ in range(20):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        R = pose_goals.quaternion_rotation(q)
        back = pose_goals.quaternion_rotation(pose_goals.rotation_quaternion(R))
        assert np.abs(back - R).max() < 1e-12
