"""Every example in examples/ runs and does what its docstring promises, one test or more each.

The examples are numbered, one feature each: a first plan through a running service, a log
replayed as pytest cases, a secured service, a model of one's own robot, the paper's scenario,
a gripper on each arm and a plan around an obstacle, a model to URDF and back.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import json
import os
import re
import subprocess
import sys
from pathlib import Path
from types import ModuleType

import pytest
from twinarm.cli._replay import load_cases
from twinarm.evaluation import checker
from twinarm.log.reader import read_log, write_log
from twinarm.planner import PlanOptions, RobotModel, load_model, plan, preset

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"
FIRST_PLAN = EXAMPLES / "01_first_plan.py"
REPLAY_AS_TESTS = EXAMPLES / "02_replay_as_tests.py"
SECURED_SERVICE = EXAMPLES / "03_secured_service" / "serve_with_a_password.py"
OWN_ROBOT = EXAMPLES / "04_own_robot_model.py"
PAPER = EXAMPLES / "05_paper_scenario.py"
GRIPPER = EXAMPLES / "06_gripper_and_obstacle.py"
URDF_ROUND_TRIP = EXAMPLES / "07_urdf_round_trip.py"
HANDS_TO_POSES = EXAMPLES / "08_hands_to_poses.py"
TESTED = (
    FIRST_PLAN,
    REPLAY_AS_TESTS,
    SECURED_SERVICE.parent,
    OWN_ROBOT,
    PAPER,
    GRIPPER,
    URDF_ROUND_TRIP,
    HANDS_TO_POSES,
)
"""Every example, in its order; each has its tests below."""
GOLDEN = ROOT / "tests" / "cli" / "golden" / "golden.mcap"
TIMEOUT_S = 120.0
"""Longest a script may run (s)."""
TABLE = 0.01
"""Model units: Table II is printed to 2 decimals."""
ROW = re.compile(r"^\s+(P_\w,\w) arm ([12]): \(([^)]*)\) \| \(([^)]*)\)$")
CLEARANCE_BETWEEN_SAMPLES = 1e-3
"""m: how far the checker's and the planner's least gaps may differ (each bounds the instants
between samples of 10 ms its own way)."""
NUMBERED = re.compile(r"^\d\d_[a-z0-9_]+(\.py)?$")
"""An example's name: two digits, an underscore, what it shows."""


def run(script: Path, *args: str, **env: str) -> subprocess.CompletedProcess[str]:
    """Run ``script`` with ``args`` from the repository's root, ``env`` added to the
    environment; its exit status and output."""
    return subprocess.run(
        [sys.executable, str(script), *args],
        capture_output=True,
        text=True,
        timeout=TIMEOUT_S,
        cwd=ROOT,
        env={**os.environ, **env},
        check=False,
    )


def load(script: Path) -> ModuleType:
    """``script`` imported as a module (its ``main`` not run)."""
    spec = importlib.util.spec_from_file_location(script.stem, script)
    assert spec and spec.loader
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_examples_are_numbered_in_order_and_each_is_tested() -> None:
    found = sorted(
        p for p in EXAMPLES.iterdir() if p.name != "__pycache__" and not p.name.startswith(".")
    )
    assert [p.name for p in found] == [p.name for p in TESTED]
    assert all(NUMBERED.match(p.name) for p in found)
    assert [int(p.name[:2]) for p in found] == list(range(1, len(found) + 1))


def test_the_first_plan_is_the_services_plan(service_process, endpoint: str) -> None:
    service_process("--listen", endpoint, "--no-log")
    result = run(FIRST_PLAN, endpoint)
    assert result.returncode == 0, result.stdout + result.stderr
    example = load(FIRST_PLAN)
    local = plan(preset(), example.START, example.GOAL, PlanOptions(velocity_scale=0.5))
    samples = len(local.trajectory.time_from_start)
    lines = result.stdout.splitlines()
    assert lines[0] == f"{samples} samples over {local.report.duration:.3f} s"
    assert lines[1] == f"positions ({samples}, 14) rad, method {local.report.method}"
    assert f"least gap {local.report.clearance.gap:.3f} m" in lines[2]


@pytest.mark.parametrize("given", ["localhost:7447", "tcp/"])
def test_the_first_plan_names_a_malformed_endpoint_without_a_traceback(given: str) -> None:
    result = run(FIRST_PLAN, "-e", given)
    assert (result.returncode, result.stderr) == (2, "")
    assert result.stdout == (
        f"invalid endpoint {given!r}: an endpoint is <protocol>/<host>:<port>, e.g. "
        "tcp/127.0.0.1:7447\n"
    )


def test_the_first_plan_without_a_service_says_to_start_one(endpoint: str) -> None:
    result = run(FIRST_PLAN, "-e", endpoint)  # nothing listens there
    assert result.returncode == 3
    assert f"nothing listens at {endpoint}" in result.stdout
    assert result.stdout.endswith("(start the service first: twinarm serve)\n")


def test_a_log_replays_as_one_passing_test_per_query() -> None:
    result = run(REPLAY_AS_TESTS, TWINARM_LOGS=str(GOLDEN))
    assert result.returncode == 0, result.stdout
    cases, _ = load_cases(GOLDEN)
    assert f" {len(cases)} passed" in result.stdout.splitlines()[-1]


def changed_reply_copy(target: Path) -> Path:
    """The golden log written to ``target`` with its first JSON plan reply's id changed."""
    contents = read_log(GOLDEN)
    for index, (channel, message) in enumerate(contents.messages):
        if channel.topic == "plan/reply" and channel.message_encoding == "json":
            reply = json.loads(bytes(message.data))
            data = json.dumps({**reply, "id": "changed"}).encode()
            contents.messages[index] = (channel, dataclasses.replace(message, data=data))
            break
    write_log(contents, target)
    return target


def test_a_log_whose_reply_changed_fails_that_case(tmp_path: Path) -> None:
    result = run(REPLAY_AS_TESTS, TWINARM_LOGS=str(changed_reply_copy(tmp_path / "changed.mcap")))
    assert result.returncode == 1
    cases, _ = load_cases(GOLDEN)
    assert f"1 failed, {len(cases) - 1} passed" in result.stdout.splitlines()[-1]
    assert "$.id: logged 'changed', replayed 'json'" in result.stdout


@pytest.mark.network
def test_the_secured_service_serves_the_password_and_refuses_a_wrong_one() -> None:
    result = run(SECURED_SERVICE)
    assert result.returncode == 0, result.stdout + result.stderr
    lines = result.stdout.splitlines()
    assert lines[0].startswith("twinarm serve --zenoh-config usrpwd-service.json5 --listen ")
    assert lines[1:] == [
        "operator with the password: model 'dual-iiwa14'",
        "operator with a wrong password: refused (UNAVAILABLE)",
    ]


def test_an_own_robot_model_is_written_loaded_and_planned_within_the_contract(
    tmp_path: Path,
) -> None:
    path = tmp_path / "my_robot.json"
    result = run(OWN_ROBOT, str(path))
    assert result.returncode == 0, result.stderr
    document = json.loads(path.read_text())
    model = load_model(path)
    assert model.to_document() == document
    assert document["name"] == "my-humanoid" != preset().name
    example = load(OWN_ROBOT)
    planned = plan(model, example.START, example.GOAL)
    assert checker.plan_violations(document, example.START, example.GOAL, planned) == []
    report = planned.report
    assert result.stdout.splitlines()[1] == (
        f"plan: {report.method}, {report.duration:.3f} s, "
        f"{len(planned.trajectory.time_from_start)} samples"
    )
    assert f"least gap {report.clearance.gap:.3f} m" in result.stdout
    # The checker measures the model as written: its least gap over the motion is the
    # reported one (both count the instants between samples, each in its own way).
    trajectory = planned.trajectory
    checked = checker.trajectory_clearances(
        document, trajectory.time_from_start, trajectory.positions
    )
    least = min(clearance.gap for clearance in checked)
    assert abs(least - report.clearance.gap) <= CLEARANCE_BETWEEN_SAMPLES


def paper_scenario_output() -> tuple[str, list[str]]:
    """Run the paper example; its stdout and lines."""
    result = run(PAPER)
    assert result.returncode == 0, result.stderr
    return result.stdout, result.stdout.splitlines()


def test_paper_scenario_prints_table_two_and_refuses_the_out_of_limit_goal() -> None:
    stdout, lines = paper_scenario_output()
    assert lines[0] == "Table II (reproduced | paper):"
    rows = [m.groups() for m in map(ROW.match, lines) if m]
    assert sorted((r[0], r[1]) for r in rows) == sorted(
        (name, arm) for name in ("P_e,e", "P_e,m", "P_h,m", "P_w,m") for arm in "12"
    )
    for name, _, ours, paper in rows:
        a = [float(x) for x in ours.split(",")]
        b = [float(x) for x in paper.split(",")]
        columns = 2 if name == "P_e,e" else 3  # P_e,e z is inconsistent in the paper
        assert all(abs(x - y) <= TABLE for x, y in zip(a[:columns], b[:columns], strict=True))
    # The paper's goal elbows leave the paper preset's joint 2 range (158 > 150 deg).
    assert (
        "goal with the paper's elbows leaves the preset's limits: first joint 2 = 157.9" in stdout
    )
    plans = [line for line in lines if line.startswith("plan(): ")]
    assert len(plans) == 3
    assert plans[0].startswith("plan(): FAILED OUT_OF_LIMITS: goal[1] (first_joint_2) = 2.75")


def test_paper_scenario_plans_the_goal_with_the_planners_elbows() -> None:
    _, lines = paper_scenario_output()
    plans = [line for line in lines if line.startswith("plan(): ")]
    assert plans[1].startswith("plan(): OK duration "), plans[1]
    assert "strategy paper_strategy: method paper_strategy" in plans[1]
    assert any("intermediate t=0.500" in line for line in lines)
    assert plans[2].startswith("plan(): OK duration "), plans[2]
    assert "strategy auto: method " in plans[2]


def test_paper_scenario_plan_passes_the_independent_checker() -> None:
    """The example's start and goal (Table I's wrists and hands, the planner's goal elbows) give
    a plan that the checker accepts: limits, hands, and all link pairs at and between samples."""
    spec = importlib.util.spec_from_file_location("paper_scenario", PAPER)
    assert spec and spec.loader
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    model = preset("paper")
    start, goal = example.start_and_goal(model.arms)
    trajectory = plan(model, start, goal).trajectory
    assert (
        checker.check_trajectory(
            model.to_document(),
            start,
            goal,
            trajectory.time_from_start,
            trajectory.positions,
            trajectory.velocities,
            trajectory.accelerations,
        )
        == []
    )


def test_the_urdf_round_trip_writes_the_export_and_the_import_and_their_differences(
    tmp_path: Path,
) -> None:
    from twinarm.planner._urdf_export import export_urdf
    from twinarm.planner._urdf_import import ArmSpec, import_urdf

    result = run(URDF_ROUND_TRIP, str(tmp_path))
    assert result.returncode == 0, result.stderr
    document = preset("dual-iiwa14").to_document()
    text = (tmp_path / "dual-iiwa14.urdf").read_text()
    assert text == export_urdf(document)
    arms = [ArmSpec(n, f"{n}_link_0", f"{n}_link_7") for n in ("left", "right")]
    assert (
        json.loads((tmp_path / "dual-iiwa14.json").read_text()) == import_urdf(text, arms).document
    )
    lines = result.stdout.splitlines()
    assert lines[0] == "wrote dual-iiwa14.urdf and dual-iiwa14.json"
    assert lines[1].startswith("warning: URDF holds no acceleration limits")
    rows = float(lines[2].removeprefix("largest DH row difference: "))
    flanges = float(lines[3].split(": ")[1])
    assert 0 <= rows <= 1e-12 and 0 <= flanges <= 1e-12
    assert lines[4] == "capsules: column, upper_arm, forearm, hand"


@pytest.mark.network
def test_the_gripper_plans_around_the_post_and_the_pillar_is_refused() -> None:
    """The example's plan is the planner's for its model and obstacle, and the independent
    checker accepts it with the gripper and the post; the pillar is refused at the start."""
    from twinarm.planner._world import shapes_from_documents

    result = run(GRIPPER)
    assert result.returncode == 0, result.stdout + result.stderr
    example = load(GRIPPER)
    document = example.gripper_document()
    post = example.POST.to_document()
    model = RobotModel.from_document(document)
    obstacles = shapes_from_documents([post], "obstacles", allow_planes=True)
    planned = plan(model, example.START, example.GOAL, obstacles=obstacles)
    lines = result.stdout.splitlines()
    assert lines[0].startswith("twinarm serve --model gripper.json: 'dual-iiwa14-gripper'")
    assert lines[1] == (
        f"around the post: {planned.report.method}, {planned.report.duration:.3f} s, "
        f"{len(planned.trajectory.time_from_start)} samples"
    )
    assert planned.report.method != "direct"  # the straight joint line hits the post
    kinds = [line.split()[1] for line in lines[2:] if line.startswith("  least ")]
    assert kinds == ["arm_arm", "world", "self"]
    assert (
        checker.plan_violations(document, example.START, example.GOAL, planned, obstacles=[post])
        == []
    )
    assert lines[-1].startswith(
        "with the pillar: refused: IN_COLLISION: start: right.column against obstacle "
        "'pillar': gap -"
    )


def test_both_hands_reach_their_poses_above_the_box() -> None:
    """The example's plan is the planner's for its model, poses and box; the independent
    checker accepts it and its end puts both tool frames on their poses (the checker's FK)."""
    from twinarm.evaluation._pose_goals import pose_errors

    result = run(HANDS_TO_POSES)
    assert result.returncode == 0, result.stdout + result.stderr
    example = load(HANDS_TO_POSES)
    document = example.hands_document()
    box = example.BOX.to_document()
    model = RobotModel.from_document(document)
    poses = [{"position": p, "orientation": q} for p, q in example.POSES]
    planned = plan(model, example.START, goal_poses=poses, obstacles=[box])
    lines = result.stdout.splitlines()
    assert lines[1].startswith("ik left: ") and lines[2].startswith("ik right: ")
    assert lines[3] == (
        f"to the poses above the box: {planned.report.method}, {planned.report.duration:.3f} s, "
        f"{len(planned.trajectory.time_from_start)} samples, least gap "
        f"{planned.report.clearance.gap:.3f} m"
    )
    end = planned.trajectory.positions[-1]
    position, angle = pose_errors(document, end, poses)
    assert position <= 1e-9 and angle <= 1e-9
    assert checker.plan_violations(document, example.START, end, planned, obstacles=[box]) == []
