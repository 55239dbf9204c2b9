"""Every script in examples/ runs to completion (exit code 0) and prints what it promises."""

from __future__ import annotations

import importlib.util
import re
import subprocess
import sys
from pathlib import Path

import oracle
import pytest
from twinarm.planner import plan, preset

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
SCRIPTS = sorted(EXAMPLES.glob("*.py"))
TIMEOUT_S = 120.0
"""Longest a script may run (s)."""
TABLE = 0.01
"""Model units: Table II is printed to 2 decimals."""
ROW = re.compile(r"^\s+(P_\w,\w) arm ([12]): \(([^)]*)\) \| \(([^)]*)\)$")


def run(script: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, str(script)],
        capture_output=True,
        text=True,
        timeout=TIMEOUT_S,
        cwd=EXAMPLES.parent,
        check=False,
    )


def test_there_are_examples() -> None:
    assert EXAMPLES / "paper_scenario.py" in SCRIPTS


@pytest.mark.parametrize("script", SCRIPTS, ids=[s.name for s in SCRIPTS])
def test_example_exits_cleanly(script: Path) -> None:
    result = run(script)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip()


def paper_scenario_output() -> tuple[str, list[str]]:
    """Run the paper example; its stdout and lines."""
    result = run(EXAMPLES / "paper_scenario.py")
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
    a plan that the oracle accepts: limits, hands, and all link pairs at and between samples."""
    spec = importlib.util.spec_from_file_location("paper_scenario", EXAMPLES / "paper_scenario.py")
    assert spec and spec.loader
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    model = preset("paper")
    start, goal = example.start_and_goal(model.arms)
    trajectory = plan(model, start, goal).trajectory
    assert (
        oracle.check_trajectory(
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
