"""``twinarm evaluate`` end to end on tiny suites: the report, the exit status, planted bugs."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest
from twinarm.cli.main import main
from twinarm.evaluation import baseline, runner, suite
from twinarm.planner import PlanningError


@pytest.fixture(scope="module")
def tiny_suite(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Two random scenarios of the default preset, stored."""
    path = tmp_path_factory.mktemp("suite") / "suite.json"
    made = suite.generate("default", 4, seed=5)  # 2 random, 1 crossing, 1 uniform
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


def _corrupt_plan(model: Any, start: Any, goal: Any, options: Any = None) -> Any:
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

    def planted(model: Any, start: Any, goal: Any, options: Any = None) -> Any:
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

    def refuse(model: Any, start: Any, goal: Any, options: Any = None) -> Any:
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


def test_progress_bar_on_a_stream() -> None:
    import io

    stream = io.StringIO()
    bar = runner.ProgressBar("x", stream)
    for done in range(1, 21):
        bar(done, 20)
    lines = stream.getvalue().splitlines()
    assert len(lines) == 11 and lines[-1].startswith("x [") and "20/20 100.0 %" in lines[-1]


def test_usage_errors_exit_2(tmp_path: Path) -> None:
    assert main(["evaluate", "--count", "0", "--out", str(tmp_path)]) == 2
    assert (
        main(["evaluate", "--suite", str(tmp_path / "missing.json"), "--out", str(tmp_path)]) == 2
    )


def test_cli_imports_no_heavy_package() -> None:
    code = (
        "import sys, twinarm.cli.main as c; c.build_parser(); "
        "heavy = [m for m in ('matplotlib', 'toppra', 'ompl', 'scipy', 'twinarm.planner', "
        "'twinarm.evaluation') if m in sys.modules]; print(heavy); sys.exit(bool(heavy))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stdout + done.stderr


def test_checker_imports_nothing_of_the_planner() -> None:
    code = (
        "import sys, twinarm.evaluation.checker; "
        "bad = [m for m in sys.modules if m.startswith('twinarm.planner')]; print(bad); "
        "sys.exit(bool(bad))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stdout + done.stderr


def test_the_ompl_scenarios_are_spread_over_every_family() -> None:
    from twinarm.cli.evaluate import spread
    from twinarm.evaluation.suite import family_counts

    picked = spread(3000, 50)
    assert len(picked) == 50 and picked[0] == 0 and picked[-1] == 2999
    assert picked == sorted(set(picked))
    counts = family_counts(3000)
    bounds = np.cumsum([counts["random"], counts["crossing"], counts["uniform"]])
    per_family = np.bincount(np.searchsorted(bounds, picked, side="right"), minlength=3)
    assert per_family.min() >= 16
    assert spread(10, 50) == list(range(10))
