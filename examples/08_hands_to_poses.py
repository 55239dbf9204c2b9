"""Both hands to poses above a box on the table: goals given as hand poses, not joints.

Run ``python examples/08_hands_to_poses.py``. It writes a model document: the dual-iiwa14
preset with a gripper on each flange and a ``tool_frame`` between its fingertips (the frame a
pose goal places), starts ``twinarm serve --model hands.json`` on a free loopback port, and
through the SDK:

1. asks ``<ns>/ik`` for the closed-form IK solutions of the two poses: per arm, how many there
   are within the limits, how many are clear, and the quickest one from the start;
2. plans from the start to the two poses with a box standing on the table between the arms
   (``plan(start, goal_poses=...)``): the service chooses the goal configuration (the arm angle
   and the branch of each arm) and reports it, with the pose error of each hand.

The poses put each tool frame 5 cm above the box's top, one over each half of it, pointing
straight down (the tool's z axis along -z of the world: the quaternion [x, y, z, w] = [0, 1, 0,
0] turns the tool half a turn about the world's y axis).
"""

from __future__ import annotations

import json
import signal
import socket
import subprocess
import sys
import tempfile
from pathlib import Path

from twinarm.clients import Box, PlannerClient, PlannerError
from twinarm.planner import example_gripper, preset

GRIPPER = example_gripper()
"""The gripper of example 06 (the presets' example), in the flange frame (m)."""
TOOL_FRAME = {"xyz": [0.0, 0.0, 0.16], "rpy": [0.0, 0.0, 0.0]}
"""The tool frame between the fingertips, in the flange frame (m, rad)."""
BOX = Box("box", center=[0.6, 0.0, 0.15], half_sizes=[0.1, 0.25, 0.15])
"""A box 30 cm tall, 50 cm wide, on the table in front of and between the arms (world, m)."""
DOWN = [0.0, 1.0, 0.0, 0.0]
"""The tool pointing straight down: [x, y, z, w], half a turn about the world's y axis."""
POSES = [([0.6, 0.17, 0.35], DOWN), ([0.6, -0.17, 0.35], DOWN)]
"""(position, orientation) of each tool frame: 5 cm above the box's top, one per half (m)."""
START = [0.0, 0.4, 0.0, -1.6, 0.0, 1.0, 0.0] * 2
"""Both arms bent forward (rad): the left arm's 7 joints, then the right arm's."""
READY_MARK = " serving model "
"""Part of the line ``twinarm serve`` prints on stderr when it is up."""


def hands_document() -> dict:
    """The dual-iiwa14 preset's document with a gripper and its tool frame on each arm."""
    document = preset("dual-iiwa14").to_document()
    document["name"] = "dual-iiwa14-hands"
    for arm in document["arms"]:
        arm["tool"] = [dict(shape) for shape in GRIPPER]
        arm["tool_frame"] = dict(TOOL_FRAME)
        document["allowed_contacts"].append([f"{arm['name']}.forearm", f"{arm['name']}.tool.palm"])
    return document


def free_endpoint() -> str:
    """A loopback TCP endpoint whose port was free a moment ago."""
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return f"tcp/127.0.0.1:{probe.getsockname()[1]}"


def show(client: PlannerClient) -> int:
    """The IK solutions and the plan, printed."""
    solutions = client.ik(POSES, START)
    for arm in solutions.arms:
        clear = sum(solution.clear for solution in arm.solutions)
        quickest = next(solution for solution in arm.solutions if solution.clear)
        print(
            f"ik {arm.arm}: {len(arm.solutions)} solutions within limits, {clear} clear; "
            f"quickest clear: arm angle {quickest.arm_angle:+.3f} rad, branch "
            f"{quickest.branch}, {quickest.duration:.3f} s from the start"
        )
    result = client.plan(START, goal_poses=POSES, obstacles=[BOX])
    print(
        f"to the poses above the box: {result.report.method}, {result.duration:.3f} s, "
        f"{len(result.time_from_start)} samples, least gap {result.gap:.3f} m"
    )
    assert result.report.goal_poses is not None
    for arm, choice in zip(("left", "right"), result.report.goal_poses, strict=True):
        print(
            f"  {arm}: arm angle {choice.arm_angle:+.3f} rad, branch {choice.branch}, pose "
            f"error {choice.position_error:.1e} m / {choice.angle_error:.1e} rad, "
            f"{choice.solutions} solutions considered"
        )
    return 0


def main() -> int:
    folder = Path(tempfile.mkdtemp(prefix="twinarm-hands-"))
    model = folder / "hands.json"
    model.write_text(json.dumps(hands_document(), indent=2))
    endpoint = free_endpoint()
    command = ["serve", "--model", str(model), "--listen", endpoint, "--no-log"]
    service = subprocess.Popen(
        [sys.executable, "-m", "twinarm.cli.main", *command], stderr=subprocess.PIPE, text=True
    )
    try:
        assert service.stderr is not None
        ready = service.stderr.readline()
        if READY_MARK not in ready:
            print(f"the service did not start: {ready.strip()}")
            return 1
        print(f"twinarm serve --model hands.json: {ready.split(READY_MARK, 1)[1].strip()}")
        with PlannerClient(connect=[endpoint], timeout=30) as client:
            return show(client)
    except PlannerError as error:
        print(f"refused: {error.code}: {error.message}")
        return 1
    finally:
        service.send_signal(signal.SIGINT)
        service.communicate(timeout=10)
        model.unlink()
        folder.rmdir()


if __name__ == "__main__":
    raise SystemExit(main())
