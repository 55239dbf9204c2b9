"""``twinarm ik`` and ``twinarm plan --goal-pose`` against a real loopback service."""

from __future__ import annotations

import json

import numpy as np
import pytest
from twinarm.cli.main import main
from twinarm.clients._client import pose_documents
from twinarm.evaluation._pose_goals import goal_poses
from twinarm.planner import preset

DRAWN = np.array([0.4, 0.6, 0.2, -1.3, 0.3, 0.9, 0.5, -0.4, 0.6, -0.2, -1.3, -0.3, 0.9, -0.5])
"""A valid configuration of the default model whose flange poses are asked for."""


def pose_arguments(flag: str) -> list[str]:
    """``flag X Y Z QX QY QZ QW`` once per arm, DRAWN's flange poses (the checker's FK)."""
    out = []
    for pose in goal_poses(preset().to_document(), DRAWN):
        out += [flag, *(repr(v) for v in [*pose["position"], *pose["orientation"]])]
    return out


def run(capsys, *argv: str) -> tuple[int, str, str]:
    status = main(list(argv))
    out, err = capsys.readouterr()
    return status, out, err


@pytest.mark.network
def test_ik_and_plan_to_poses_from_the_command_line(capsys, start_service, endpoint) -> None:
    start_service()
    status, out, _ = run(capsys, "ik", "-e", endpoint, *pose_arguments("--pose"))
    assert status == 0 and out.startswith("arm 'left': ") and "arm 'right': " in out
    status, out, _ = run(capsys, "ik", "-e", endpoint, *pose_arguments("--pose"), "--json")
    reply = json.loads(out)
    assert status == 0 and [arm["arm"] for arm in reply["arms"]] == ["left", "right"]
    start = ["0"] * 14
    status, out, _ = run(
        capsys, "plan", "-e", endpoint, "--start", *start, *pose_arguments("--goal-pose")
    )
    assert status == 0 and "goal pose 0: arm angle " in out and "goal pose 1: " in out
    status, _, err = run(
        capsys, "ik", "-e", endpoint, *pose_arguments("--pose")[:8], "--pose", *["0"] * 7
    )
    assert status == 1 and "INVALID_INPUT" in err and "poses[1].orientation" in err


def test_one_pose_is_a_usage_error(capsys) -> None:
    status, _, err = run(capsys, "ik", *pose_arguments("--pose")[:8])
    assert status == 2 and "once per arm" in err
    status, _, err = run(capsys, "plan", "--start", *["0"] * 14, *pose_arguments("--goal-pose")[:8])
    assert status == 2 and "once per arm" in err


def test_poses_are_accepted_as_arrays_pairs_or_mappings() -> None:
    position, quaternion = [0.5, 0.1, 0.4], [0.0, 1.0, 0.0, 0.0]
    expected = {"position": position, "orientation": quaternion}
    given = [
        [*position, *quaternion],
        (position, quaternion),
        {"position": position, "orientation": quaternion},
        np.array([*position, *quaternion]),
    ]
    assert pose_documents(given, "goal_poses") == [expected] * 4
    pinned = pose_documents([{**expected, "arm_angle": 0.5}], "goal_poses")
    assert pinned == [{**expected, "arm_angle": 0.5}]
    with pytest.raises(TypeError, match=r"goal_poses\[0\]: expected 7 numbers"):
        pose_documents([[1.0, 2.0, 3.0]], "goal_poses")
