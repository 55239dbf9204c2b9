"""A gripper on each arm, and a plan around an obstacle that the request names.

Run ``python examples/06_gripper_and_obstacle.py``. It writes a model document: the dual-iiwa14
preset with a gripper fixed to each flange (a palm box and two finger capsules, in the flange
frame), starts ``twinarm serve --model gripper.json`` on a free loopback port, and asks it for
two plans through the SDK:

1. the left hand swings out to the side past a post standing on the table in its way (a box the
   straight joint line would hit): the service returns a motion around it and reports the least
   surface gap of each kind (arm-arm, world, self) with the two bodies;
2. the same request with a pillar around the right arm's base column: refused, because the
   start is already in collision (code ``IN_COLLISION``, naming both bodies and their gap).

The palm sits 0.126 m from the wrist centre, where the forearm capsule's end sphere (radius
0.114 m) reaches: at every configuration they are 12 mm apart, closer than the 20 mm gap, by
the gripper's design. Such a pair goes in the model's ``allowed_contacts``.
"""

from __future__ import annotations

import json
import signal
import socket
import subprocess
import sys
import tempfile
from pathlib import Path

from twinarm.clients import Box, PlannerClient, PlannerError, Sphere
from twinarm.planner import example_gripper, preset

GRIPPER = example_gripper()
"""The presets' example gripper, in the flange frame (m): a palm 8 x 18 x 10 cm and two
fingers 6 cm long."""
START = [0.0, 0.4, 0.0, -1.6, 0.0, 1.0, 0.0] * 2
"""Both arms bent forward (rad): the left arm's 7 joints, then the right arm's."""
GOAL = [0.9, 0.6, 0.0, -1.4, 0.0, 0.9, 0.0, -0.9, 0.6, 0.0, -1.4, 0.0, 0.9, 0.0]
"""Both arms swung out to their sides (rad)."""
POST = Box("post", center=[0.6, 0.6, 0.25], half_sizes=[0.05, 0.05, 0.25])
"""A post 0.5 m tall on the table, in the left hand's way (world frame, m)."""
PILLAR = Sphere("pillar", center=[0.0, -0.35, 0.2], radius=0.1)
"""A ball around the right arm's base column: every configuration collides with it."""
READY_MARK = " serving model "
"""Part of the line ``twinarm serve`` prints on stderr when it is up."""


def gripper_document() -> dict:
    """The dual-iiwa14 preset's document with the gripper on each arm."""
    document = preset("dual-iiwa14").to_document()
    document["name"] = "dual-iiwa14-gripper"
    for arm in document["arms"]:
        arm["tool"] = [dict(shape) for shape in GRIPPER]
        document["allowed_contacts"].append([f"{arm['name']}.forearm", f"{arm['name']}.tool.palm"])
    return document


def free_endpoint() -> str:
    """A loopback TCP endpoint whose port was free a moment ago."""
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return f"tcp/127.0.0.1:{probe.getsockname()[1]}"


def show(client: PlannerClient) -> int:
    """The two plans, printed."""
    result = client.plan(START, GOAL, obstacles=[POST])
    print(
        f"around the post: {result.report.method}, {result.duration:.3f} s, "
        f"{len(result.time_from_start)} samples"
    )
    for kind, clearance in result.clearances.items():
        first, second = clearance.bodies
        when = f"at {clearance.time:.2f} s"
        print(f"  least {kind} gap {clearance.gap:.3f} m: {first} / {second} {when}")
    print(f"  safety distance {result.report.safety_distance} m")
    try:
        client.plan(START, GOAL, obstacles=[POST, PILLAR])
    except PlannerError as error:
        print(f"with the pillar: refused: {error.code}: {error.message}")
    else:
        print("with the pillar: planned (it should not be)")
        return 1
    return 0


def main() -> int:
    folder = Path(tempfile.mkdtemp(prefix="twinarm-gripper-"))
    model = folder / "gripper.json"
    model.write_text(json.dumps(gripper_document(), indent=2))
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
        print(f"twinarm serve --model gripper.json: {ready.split(READY_MARK, 1)[1].strip()}")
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
