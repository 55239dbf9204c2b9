"""Make the README's figures: ``python docs/make_figures.py`` (needs the ``eval`` extra).

- ``docs/plan_default.png``: the first crossing scenario (seed 0) of the default preset that
  the planner plans, as a service reply, drawn by ``twinarm render``'s code.
- ``docs/paper_scenario.png``: the paper's scenario (``examples/paper_scenario.py``, goal elbows
  turned into the limits) planned by ``plan()``; when ``plan()`` refuses it, the naive
  straight-line motion of the same start and goal is drawn instead and the title says so.
"""

from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path

import numpy as np
from twinarm.evaluation import baseline, render
from twinarm.planner import PlanningError, plan, preset
from twinarm.planner.scenarios import crossing_scenarios
from twinarm.schemas.codec import JSON
from twinarm.service.handler import Handler

DOCS = Path(__file__).resolve().parent


def reply_of(model, start: np.ndarray, goal: np.ndarray) -> dict | None:  # type: ignore[no-untyped-def]
    """The service's JSON reply to a plan request, or ``None`` if it is an error."""
    request = json.dumps({"start": start.tolist(), "goal": goal.tolist()}).encode()
    outcome = Handler(model).plan(request, JSON)
    return json.loads(outcome.payload) if outcome.ok else None


def paper_start_goal() -> tuple[np.ndarray, np.ndarray]:
    """The example's start and in-limit goal."""
    path = DOCS.parent / "examples" / "paper_scenario.py"
    spec = importlib.util.spec_from_file_location("paper_scenario", path)
    assert spec and spec.loader
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    arms = preset("paper").arms
    ours = example.table_two(arms)
    start_elbows = example.strategy_elbows(arms, example.START_WRISTS[None])[0]
    start = np.concatenate([example.joints(arms[i], start_elbows[i], example.START_WRISTS[i],
                                           example.START_HANDS[i]) for i in range(2)])
    goal = np.concatenate([example.joints(arms[i], ours["P_e,e"][i], example.GOAL_WRISTS[i],
                                          example.GOAL_HANDS[i]) for i in range(2)])
    turned = [example.nearest_in_limits(arms[i], example.GOAL_WRISTS[i], example.GOAL_HANDS[i],
                                        goal[7 * i : 7 * i + 7])[1] for i in range(2)]
    return start, np.concatenate(turned)


def main() -> int:
    model = preset("default")
    for scenario in crossing_scenarios(model, 20, 0):
        reply = reply_of(model, scenario.start, scenario.goal)
        if reply is not None:
            render.draw(model.to_document(), reply, DOCS / "plan_default.png",
                        title=f"twinarm plan of {scenario.name}: {reply['report']['duration']:.2f}"
                              f" s, least clearance {reply['report']['clearance']['distance']:.3f}"
                              " m")
            print(f"docs/plan_default.png: {scenario.name}")
            break
    paper = preset("paper")
    start, goal = paper_start_goal()
    try:
        plan(paper, start, goal)
    except PlanningError as error:
        motion = baseline.straight_line(start, goal, paper.velocity_limits,
                                        paper.acceleration_limits)
        reply = {"trajectory": {"time_from_start": motion.time_from_start.tolist(),
                                "positions": motion.positions.tolist()}, "report": {}}
        title = (f"paper scenario, NAIVE straight line (plan() refuses it today: {error.code})")
        print(f"docs/paper_scenario.png: naive motion; plan() says {error.code}: {error.message}")
    else:
        reply = reply_of(paper, start, goal)
        title = "paper scenario, twinarm plan"
        print("docs/paper_scenario.png: twinarm plan")
    render.draw(paper.to_document(), reply, DOCS / "paper_scenario.png", title=title)
    return 0


if __name__ == "__main__":
    sys.exit(main())
