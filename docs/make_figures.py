"""Make the README's figures: ``python docs/make_figures.py`` (needs the ``plot`` extra).

- ``docs/plan_default.png``: the first crossing scenario (seed 0) of the default preset that
  the planner plans, as a service reply, drawn by ``twinarm render``'s code.
- ``docs/paper_scenario.png``: the paper's scenario (``examples/05_paper_scenario.py``: Table I's
  wrists and hands, the planner's goal elbows) as a service reply of the paper preset.
"""

from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path

import numpy as np
from twinarm.evaluation import render
from twinarm.evaluation.scenarios import crossing_scenarios
from twinarm.planner import preset
from twinarm.schemas.codec import JSON
from twinarm.service.handler import Handler

DOCS = Path(__file__).resolve().parent


def reply_of(model, start: np.ndarray, goal: np.ndarray) -> dict | None:  # type: ignore[no-untyped-def]
    """The service's JSON reply to a plan request, or ``None`` if it is an error."""
    request = json.dumps({"start": start.tolist(), "goal": goal.tolist()}).encode()
    outcome = Handler(model).plan(request, JSON)
    return json.loads(outcome.payload) if outcome.ok else None


def paper_start_goal() -> tuple[np.ndarray, np.ndarray]:
    """The example's start and goal."""
    path = DOCS.parent / "examples" / "05_paper_scenario.py"
    spec = importlib.util.spec_from_file_location("paper_scenario", path)
    assert spec and spec.loader
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    return example.start_and_goal(preset("paper").arms)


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
                f" s, least clearance {reply['report']['clearance']['distance']:.3f}"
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
        f"clearance {report['clearance']['distance']:.2f} (safety 10)",
    )
    print("docs/paper_scenario.png: twinarm plan")
    return 0


if __name__ == "__main__":
    sys.exit(main())
