"""The evaluation runner against the planner of the collision world (contract version 2).

These tests need ``twinarm.planner._world`` (``shapes_from_documents``) and ``plan(...,
obstacles=..., held=...)``: the runner hands every scenario's obstacle documents to the planner
through them. ``twinarm evaluate`` end to end on tiny suites: the report, the exit status, planted
bugs; and the obstacles arriving at ``plan`` as the planner's shapes.
"""

from __future__ import annotations

import json
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest
from twinarm.cli.main import main
from twinarm.evaluation import baseline, runner, suite
from twinarm.evaluation.scenarios import Scenario
from twinarm.planner import PlanningError, preset

world = pytest.importorskip("twinarm.planner._world")


@pytest.fixture(scope="module")
def tiny_suite(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Two random scenarios of the default preset, stored."""
    path = tmp_path_factory.mktemp("suite") / "suite.json"
    made = suite.generate("default", 4, seed=5)  # 4 random (count // 6 = 0 of the others)
    assert [suite.family(s) for s in made.scenarios[:2]] == ["random", "random"]
    suite.store(suite.Suite(made.model, made.scenarios[:2], "default", 5), path)
    return path


def _evaluate(tmp_path: Path, suite_file: Path, *extra: str) -> tuple[int, dict[str, Any], str]:
    out = tmp_path / "out"
    status = main(
        [
            "evaluate",
            "--suite",
            str(suite_file),
            "--out",
            str(out),
            "--ompl",
            "0",
            "--no-toppra",
            "--quiet",
            *extra,
        ]
    )
    report = json.loads((out / "report.json").read_text())
    return status, report, (out / "report.md").read_text()


def test_real_run_writes_a_consistent_report(tmp_path: Path, tiny_suite: Path) -> None:
    status, report, text = _evaluate(tmp_path, tiny_suite)
    planner = report["planner"]
    assert planner["scenarios"] == 2
    assert planner["success"] + sum(planner["failures"].values()) == 2
    assert status == (1 if report["checker_rejections"] else 0)
    assert report["baseline"]["scenarios"] == 2
    assert report["suite"]["model"] == "dual-iiwa14"
    for outcome in report["outcomes"]:
        assert (outcome["code"] is None) == (outcome["duration"] is not None)
    assert text.startswith("# twinarm evaluation")
    assert text.index("## Checker rejections") < text.index("## Summary")
    assert "twinarm evaluate --suite" in text


def _corrupt_plan(model: Any, start: Any, goal: Any, options: Any = None, **world: Any) -> Any:
    """A plan-like object: the naive motion, its middle sample moved 0.3 rad on joint 3."""
    motion = baseline.straight_line(start, goal, model.velocity_limits, model.acceleration_limits)
    motion.positions[len(motion.positions) // 2, 3] += 0.3
    trajectory = SimpleNamespace(
        time_from_start=motion.time_from_start,
        positions=motion.positions,
        velocities=motion.velocities,
        accelerations=motion.accelerations,
        duration=motion.duration,
    )
    return SimpleNamespace(
        trajectory=trajectory,
        report=SimpleNamespace(
            timing=SimpleNamespace(total=1e-3),
            method="direct",
            tried=[SimpleNamespace(method="direct")],
        ),
    )


def test_a_plan_the_checker_rejects_is_listed_first_and_exits_1(
    tmp_path: Path, tiny_suite: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    calls = []

    def planted(model: Any, start: Any, goal: Any, options: Any = None, **world: Any) -> Any:
        calls.append(1)
        if len(calls) == 1:
            raise PlanningError("UNREACHABLE", "planted failure")
        return _corrupt_plan(model, start, goal, options)

    monkeypatch.setattr(runner, "plan", planted)
    status, report, text = _evaluate(tmp_path, tiny_suite)
    assert status == 1
    assert report["planner"]["failures"] == {"UNREACHABLE": 1}
    [bug] = report["checker_rejections"]
    assert bug["scenario"].endswith("-0001")
    assert any(v.startswith("position/velocity consistency") for v in bug["violations"])
    assert len(bug["start"]) == 14
    first_section = text.split("\n## ")[1]
    assert first_section.startswith("Checker rejections") and bug["scenario"] in first_section


def test_write_suite_then_suite_repeats_the_scenarios(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    seen: list[bytes] = []

    def refuse(model: Any, start: Any, goal: Any, options: Any = None, **world: Any) -> Any:
        seen.append(np.asarray(start).tobytes() + np.asarray(goal).tobytes())
        raise PlanningError("NO_COLLISION_FREE_PATH", "refused")

    monkeypatch.setattr(runner, "plan", refuse)
    stored = tmp_path / "stored.json"
    assert (
        main(
            [
                "evaluate",
                "--count",
                "2",
                "--seed",
                "9",
                "--write-suite",
                str(stored),
                "--out",
                str(tmp_path / "a"),
                "--ompl",
                "0",
                "--quiet",
            ]
        )
        == 0
    )
    first = list(seen)
    seen.clear()
    assert (
        main(
            [
                "evaluate",
                "--suite",
                str(stored),
                "--out",
                str(tmp_path / "b"),
                "--ompl",
                "0",
                "--quiet",
            ]
        )
        == 0
    )
    assert seen == first and len(first) == 2
    report = json.loads((tmp_path / "b" / "report.json").read_text())
    assert report["planner"]["failures"] == {"NO_COLLISION_FREE_PATH": 2}
    assert report["planner"]["success_rate"] == 0.0


def test_the_scenarios_obstacles_reach_the_planner_as_shapes(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    seen: list[dict[str, Any]] = []

    def refuse(model: Any, start: Any, goal: Any, options: Any = None, **kwargs: Any) -> Any:
        seen.append(kwargs)
        raise PlanningError("NO_COLLISION_FREE_PATH", "refused")

    monkeypatch.setattr(runner, "plan", refuse)
    ball = {"type": "sphere", "name": "ball", "center": [0.6, 0.0, 0.2], "radius": 0.05}
    crate = {"type": "box", "name": "crate", "center": [0.6, 0.2, 0.1], "half_sizes": [0.1] * 3}
    model = preset("dual-iiwa14")
    start = np.array(suite.generate("default", 1, seed=2).scenarios[0].start)
    scenario = Scenario("dual-iiwa14-box-s0-0000", start, start, (ball, crate))
    outcome = runner.evaluate_scenario(model, model.to_document(), scenario)
    assert outcome.code == "NO_COLLISION_FREE_PATH" and outcome.family == "box"
    [call] = seen
    assert call["held"] == ((), ())
    shapes = call["obstacles"]
    assert [type(shape).__name__ for shape in shapes] == ["Sphere", "Box"]
    assert [shape.name for shape in shapes] == ["ball", "crate"]
    np.testing.assert_allclose(shapes[0].center, ball["center"])
    assert shapes[0].radius == 0.05
