"""Success on seeded suites, pinned: the outcome of every request of each family of both
presets (the candidate that planned it, or the code that refused it), and every plan passes the
checker and keeps the safety distance on the independent world checker.

The families are drawn in each preset's own collision world (link capsules of the robots' own
radii, the table, the paper's body, self-collision): every start and goal is valid there, as
the evaluation's are.

The suites use seed 3 (the planner's constants were chosen on seed 0). They are deterministic:
every candidate is a function of the request, and the fallback's search, seeded from the
request, never reaches its budget here (MAX_BUDGET_S; the slowest plan takes about 5 s), so a
changed count is a changed planner, not a slow machine.
"""

from __future__ import annotations

from collections import Counter

import pytest
import world_checker
from twinarm.evaluation import checker
from twinarm.evaluation.scenarios import crossing_scenarios, random_scenarios, uniform_scenarios
from twinarm.planner import PlanningError, PlanOptions, plan, preset
from twinarm.planner._result import MAX_BUDGET_S

SUITE_SIZE = 20
SEED = 3
FAMILIES = {
    "random": random_scenarios,
    "crossing": crossing_scenarios,
    "uniform": uniform_scenarios,
}
EXPECTED = {
    ("dual-iiwa14", "random"): {"direct": 14, "paper": 5, "coordinated": 1},
    ("dual-iiwa14", "crossing"): {"paper": 17, "fallback": 3},
    ("dual-iiwa14", "uniform"): {"direct": 14, "fallback": 4, "coordinated": 2},
    ("paper", "random"): {"direct": 20},
    ("paper", "crossing"): {"coordinated": 8, "paper": 6, "fallback": 6},
    ("paper", "uniform"): {"direct": 17, "fallback": 3},
}
"""Outcomes on each suite of SUITE_SIZE requests: plans per candidate, refusals per code."""


@pytest.mark.slow
@pytest.mark.parametrize(("name", "family"), sorted(EXPECTED))
def test_every_request_of_the_seeded_suite_plans(name: str, family: str) -> None:
    model = preset(name)
    document = model.to_document()
    methods: Counter[str] = Counter()
    for scenario in FAMILIES[family](model, SUITE_SIZE, SEED):
        try:
            result = plan(model, scenario.start, scenario.goal, PlanOptions(budget=MAX_BUDGET_S))
        except PlanningError as error:
            methods[error.code] += 1
            continue
        violations = checker.plan_violations(document, scenario.start, scenario.goal, result)
        assert violations == [], scenario.name
        gaps, slack = world_checker.least_gap(document, result.trajectory.positions)
        assert (gaps - slack).min() >= model.safety_distance, scenario.name
        methods[result.report.method] += 1
    assert dict(methods) == EXPECTED[name, family]
