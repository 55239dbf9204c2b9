"""Make the README's figures: ``python docs/make_figures.py`` (needs the ``plot`` extra).

- ``docs/plan_default.png``: the first crossing scenario (seed 0) of the default preset that
  the planner plans, as a service reply, drawn by ``twinarm render``'s code.
- ``docs/paper_scenario.png``: the paper's scenario (``examples/05_paper_scenario.py``: Table I's
  wrists and hands, the planner's goal elbows) as a service reply of the paper preset.
- ``docs/plan_obstacle.png``: ``examples/06_gripper_and_obstacle.py``'s plan: a gripper on each
  arm, the left hand swinging out past a post on the table.
"""

from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np
from twinarm.evaluation import render
from twinarm.evaluation.scenarios import crossing_scenarios
from twinarm.planner import RobotModel, preset
from twinarm.schemas._codec import JSON
from twinarm.service.handler import Handler

DOCS = Path(__file__).resolve().parent


def reply_of(
    model: RobotModel, start: np.ndarray, goal: np.ndarray, **fields: Any
) -> dict[str, Any] | None:
    """The service's JSON reply to a plan request (with ``fields`` such as ``obstacles``), or
    ``None`` if it is an error."""
    request = json.dumps({"start": list(start), "goal": list(goal), **fields}).encode()
    outcome = Handler(model).plan(request, JSON)
    return json.loads(outcome.payload) if outcome.ok else None


def example(name: str) -> ModuleType:
    """An example of ``examples/`` imported as a module (its ``main`` not run)."""
    path = DOCS.parent / "examples" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(name, path)
    assert spec and spec.loader
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def paper_start_goal() -> tuple[np.ndarray, np.ndarray]:
    """The example's start and goal."""
    return example("05_paper_scenario").start_and_goal(preset("paper").arms)


def obstacle_figure() -> bool:
    """``docs/plan_obstacle.png``; False if the plan is refused."""
    gripper = example("06_gripper_and_obstacle")
    document = gripper.gripper_document()
    scene = {"obstacles": [gripper.POST.to_document()]}
    reply = reply_of(RobotModel.from_document(document), gripper.START, gripper.GOAL, **scene)
    if reply is None:
        return False
    report = reply["report"]
    render.draw(
        document,
        reply,
        DOCS / "plan_obstacle.png",
        title=f"a gripper on each arm, the left hand around a post: {report['method']}, "
        f"{report['duration']:.2f} s, least gap {report['clearance']['gap']:.3f} m",
        scene=scene,
    )
    return True


def main() -> int:
    model = preset("default")
    for scenario in crossing_scenarios(model, 20, 0):
        reply = reply_of(model, scenario.start, scenario.goal)
        if reply is not None:
            render.draw(
                model.to_document(),
                reply,
                DOCS / "plan_default.png",
                title=f"twinarm plan of {scenario.name}: {reply['report']['duration']:.2f}"
                f" s, least gap {reply['report']['clearance']['gap']:.3f}"
                " m",
            )
            print(f"docs/plan_default.png: {scenario.name}")
            break
    paper = preset("paper")
    reply = reply_of(paper, *paper_start_goal())
    if reply is None:
        print("docs/paper_scenario.png: plan() refuses the paper's scenario", file=sys.stderr)
        return 1
    report = reply["report"]
    render.draw(
        paper.to_document(),
        reply,
        DOCS / "paper_scenario.png",
        title=f"the paper's scenario, twinarm plan: {report['duration']:.2f} s, least "
        f"gap {report['clearance']['gap']:.2f}",
    )
    print("docs/paper_scenario.png: twinarm plan")
    if not obstacle_figure():
        print("docs/plan_obstacle.png: plan() refuses the example's scenario", file=sys.stderr)
        return 1
    print("docs/plan_obstacle.png: twinarm plan")
    return 0


if __name__ == "__main__":
    sys.exit(main())
