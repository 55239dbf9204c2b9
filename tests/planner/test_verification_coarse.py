"""The first, coarse round of the verification of long motions (knots every few samples, then
sample by sample only where the knots do not certify) finds what checking every sample finds:
the same least distance at the same sample, the same refusals with the same messages, and
plans that the independent checker passes."""

from __future__ import annotations

import numpy as np
import pytest
import world_checker
from twinarm.evaluation.scenarios import crossing_scenarios, uniform_scenarios
from twinarm.planner import PlanningError, RobotModel, plan, preset
from twinarm.planner import _verification as verification
from twinarm.planner._line_profile import line_samples
from twinarm.planner._scene import build_scene
from twinarm.planner._verification import COARSE_SAMPLES, closest_approach

PERIOD = 0.01
"""s: the default sample period."""


def outcome(model: RobotModel, q: np.ndarray) -> tuple:
    """What the check says of samples q: the least gap of each kind and where, or the
    refusal."""
    try:
        approach = closest_approach(build_scene(model), q, model.safety_distance)
    except PlanningError as error:
        return error.code, error.message
    return tuple((each.kind, each.gap, each.index, each.bodies) for each in approach.by_kind)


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
    # The crossing family draws wrists closer than the safety distance: none for the paper's
    # gap of 0 (the evaluation redraws its families for the world).
    crossing = crossing_scenarios(model, 15, 5) if model.safety_distance > 0 else []
    scenarios = uniform_scenarios(model, 40 - len(crossing), 5) + crossing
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


def test_long_direct_plans_keep_the_gap_on_the_world_checker(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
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
        gaps, _ = world_checker.least_gap(document, q)
        assert gaps.min() >= model.safety_distance
        by_kind = every_sample(monkeypatch, model, q)
        assert tuple((c.kind, c.gap) for c in result.report.clearances) == tuple(
            (kind, gap) for kind, gap, _, _ in by_kind
        )
    assert checked >= 5
