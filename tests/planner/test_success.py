"""Success on seeded suites, pinned: every request of each family of both presets plans, by
the pinned candidates, and every plan passes the oracle.

The suites use seed 3 (the planner's constants were chosen on seed 0). They are deterministic:
every candidate is a function of the request, and the fallback's search, seeded from the
request, never reaches its budget here (MAX_BUDGET_S; the slowest plan takes about 5 s), so a
changed count is a changed planner, not a slow machine.
"""

from __future__ import annotations

from collections import Counter

import pytest
from twinarm.evaluation import checker as oracle
from twinarm.evaluation.scenarios import crossing_scenarios, random_scenarios, uniform_scenarios
from twinarm.planner import PlanOptions, plan, preset
from twinarm.planner.result import MAX_BUDGET_S

SUITE_SIZE = 20
SEED = 3
FAMILIES = {
    "random": random_scenarios,
    "crossing": crossing_scenarios,
    "uniform": uniform_scenarios,
}
EXPECTED = {
    ("dual-iiwa14", "random"): {"direct": 16, "paper": 3, "coordinated": 1},
    ("dual-iiwa14", "crossing"): {"paper": 15, "fallback": 5},
    ("dual-iiwa14", "uniform"): {"direct": 14, "fallback": 3, "coordinated": 2, "paper": 1},
    ("paper", "random"): {"direct": 20},
    ("paper", "crossing"): {"paper": 7, "coordinated": 5, "fallback": 5, "direct": 3},
    ("paper", "uniform"): {"direct": 18, "coordinated": 2},
}
"""Plans per candidate on each suite of SUITE_SIZE requests (all of them plan)."""


@pytest.mark.slow
@pytest.mark.parametrize(("name", "family"), sorted(EXPECTED))
def test_every_request_of_the_seeded_suite_plans(name: str, family: str) -> None:
    model = preset(name)
    document = model.to_document()
    methods: Counter[str] = Counter()
    for scenario in FAMILIES[family](model, SUITE_SIZE, SEED):
        result = plan(model, scenario.start, scenario.goal, PlanOptions(budget=MAX_BUDGET_S))
        violations = oracle.plan_violations(document, scenario.start, scenario.goal, result)
        assert violations == [], scenario.name
        methods[result.report.method] += 1
    assert dict(methods) == EXPECTED[name, family]
