"""The first, coarse round of the verification of long motions (knots every few samples, then
sample by sample only where the knots do not certify) finds what checking every sample finds:
the same least distance at the same sample, the same refusals with the same messages, and
plans that the independent checker passes."""

from __future__ import annotations

import numpy as np
import pytest
from twinarm.evaluation import checker as oracle
from twinarm.evaluation.scenarios import crossing_scenarios, uniform_scenarios
from twinarm.planner import PlanningError, RobotModel, plan, preset, verification
from twinarm.planner.line_profile import line_samples
from twinarm.planner.verification import COARSE_SAMPLES, closest_approach

PERIOD = 0.01
"""s: the default sample period."""


def outcome(model: RobotModel, q: np.ndarray) -> tuple:
    """What the check says of samples q: the least distance and where, or the refusal."""
    try:
        approach = closest_approach(model, q, model.safety_distance)
    except PlanningError as error:
        return error.code, error.message
    return approach.distance, approach.index, approach.links


def every_sample(monkeypatch: pytest.MonkeyPatch, model: RobotModel, q: np.ndarray) -> tuple:
    """:func:`outcome` with the coarse round switched off."""
    with monkeypatch.context() as patch:
        patch.setattr(verification, "COARSE_SAMPLES", np.iinfo(np.int64).max)
        return outcome(model, q)


@pytest.mark.parametrize("name", ["paper", "dual-iiwa14"])
def test_long_straight_lines_get_the_same_answer(
    name: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    model = preset(name)
    scenarios = uniform_scenarios(model, 25, 5) + crossing_scenarios(model, 15, 5)
    long_ones = refused = 0
    for scenario in scenarios:
        q = line_samples(
            np.array(scenario.start),
            np.array(scenario.goal),
            model.velocity_limits,
            model.acceleration_limits,
            PERIOD,
        ).positions
        if len(q) < COARSE_SAMPLES:
            continue
        long_ones += 1
        got = outcome(model, q)
        assert got == every_sample(monkeypatch, model, q), scenario.name
        refused += isinstance(got[0], str)
    assert long_ones >= 10 and 0 < refused < long_ones  # both kinds were checked


def test_long_direct_plans_pass_the_checker(monkeypatch: pytest.MonkeyPatch) -> None:
    model = preset("dual-iiwa14")
    document = model.to_document()
    checked = 0
    for scenario in uniform_scenarios(model, 30, 6):
        try:
            result = plan(model, scenario.start, scenario.goal)
        except PlanningError:
            continue
        q = result.trajectory.positions
        if result.report.method != "direct" or len(q) < COARSE_SAMPLES:
            continue
        checked += 1
        assert oracle.plan_violations(document, scenario.start, scenario.goal, result) == []
        assert result.report.clearance.distance == every_sample(monkeypatch, model, q)[0]
    assert checked >= 5
