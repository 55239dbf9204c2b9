"""The candidates of plan(): each strategy on its own, auto's order, the report of what was
tried, and the contract of the strategy and budget options. Every plan is judged by the checker."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
import world_checker
from old_world import axis_model
from sample_requests import SAMPLE_GOAL, SAMPLE_START
from twinarm.evaluation import checker
from twinarm.evaluation.scenarios import random_scenarios
from twinarm.planner import PlanningError, PlanOptions, plan, preset
from twinarm.planner import _candidates as candidates
from twinarm.planner._errors import IN_COLLISION, INVALID_INPUT, NO_COLLISION_FREE_PATH
from twinarm.planner._line_profile import bang_bang_duration
from twinarm.planner._result import STRATEGIES, VERIFIED
from twinarm.planner._scene import build_scene
from twinarm.schemas import messages

MODEL = preset("dual-iiwa14")
DOCUMENT = MODEL.to_document()
START, GOAL = np.array(SAMPLE_START), np.array(SAMPLE_GOAL)
METHODS = tuple(name for name in STRATEGIES if name != "auto")
DIRECT_OVERHEAD = 1.1
"""Largest ratio of a direct plan's duration to the time-optimal bang-bang duration of its
straight line (the issue's aim, per plan here; the closed form adds one filter width)."""


def crossing() -> tuple[np.ndarray, np.ndarray]:
    """A crossing whose straight line collides (the case the other candidates are for): a
    seeded random draw with clear ends, rounded to 10 mrad."""
    start = [1.35, -0.86, -1.71, -1.01, 0.09, 0.23, 1.22, 1.62, -0.25, 1.15, -0.24, -0.46, -0.92]
    goal = [-0.58, 0.37, 0.06, 1.25, -0.87, 0.13, 1.06, -1.1, 0.81, 0.21, -1.0, 1.67, -0.22]
    return np.array([*start, 1.35]), np.array([*goal, -0.09])


def assert_accepted(start: np.ndarray, goal: np.ndarray, result) -> None:
    """The checker's verdict, and every sample's surface gaps by the world checker."""
    assert checker.plan_violations(DOCUMENT, start, goal, result) == []
    gaps, slack = world_checker.least_gap(DOCUMENT, result.trajectory.positions)
    assert (gaps - slack).min() >= MODEL.safety_distance


@pytest.mark.parametrize("method", METHODS)
def test_each_candidate_alone_returns_a_plan_the_checker_accepts(method: str) -> None:
    start, goal = (START, GOAL) if method != "fallback" else crossing()
    result = plan(MODEL, start, goal, PlanOptions(strategy=method))
    assert result.report.method == method
    assert [(a.method, a.outcome) for a in result.report.tried] == [(method, VERIFIED)]
    assert result.report.tried[0].duration == result.report.duration
    assert_accepted(start, goal, result)


def test_auto_returns_the_straight_line_where_it_is_clear() -> None:
    result = plan(MODEL, START, GOAL)
    assert result.report.method == "direct"
    assert len(result.report.tried) == 1
    line = bang_bang_duration(GOAL - START, MODEL.velocity_limits, MODEL.acceleration_limits)
    assert line < result.report.duration <= DIRECT_OVERHEAD * line


def test_auto_reports_every_refused_candidate_before_the_one_it_returns() -> None:
    start, goal = crossing()
    result = plan(MODEL, start, goal)
    tried = result.report.tried
    assert tried[0].method == "direct" and tried[0].outcome == NO_COLLISION_FREE_PATH
    assert "apart" in tried[0].message and tried[0].duration is None
    assert tried[-1].outcome == VERIFIED or result.report.method != "fallback"
    verified = [a for a in tried if a.outcome == VERIFIED]
    assert result.report.method in {a.method for a in verified}
    assert result.report.duration == min(a.duration for a in verified)
    assert_accepted(start, goal, result)


def test_a_direct_request_through_a_collision_is_refused_with_the_links() -> None:
    start, goal = crossing()
    with pytest.raises(PlanningError) as caught:
        plan(MODEL, start, goal, PlanOptions(strategy="direct"))
    assert caught.value.code == NO_COLLISION_FREE_PATH
    assert caught.value.detail["tried"] == [
        {"method": "direct", "code": NO_COLLISION_FREE_PATH, "message": caught.value.message}
    ]


@pytest.mark.parametrize(
    ("options", "message", "field"),
    [
        (
            {"strategy": "teleport"},
            "options.strategy must be one of auto, direct, coordinated, paper, paper_strategy, "
            "fallback, got 'teleport'",
            "options.strategy",
        ),
        ({"budget": 0.0}, "options.budget must be in (0, 60] s, got 0.0", "options.budget"),
        ({"budget": 61.0}, "options.budget must be in (0, 60] s, got 61.0", "options.budget"),
    ],
)
def test_bad_strategy_and_budget_are_named(
    options: dict[str, Any], message: str, field: str
) -> None:
    """Refused where the options are made, before any planning."""
    with pytest.raises(PlanningError) as caught:
        PlanOptions(**options)
    assert (caught.value.code, caught.value.message) == (INVALID_INPUT, message)
    assert caught.value.detail["field"] == field


def test_the_contract_names_the_same_strategies_as_the_planner() -> None:
    from typing import get_args

    assert get_args(messages.Strategy) == STRATEGIES
    assert get_args(messages.Method) == METHODS


def test_direct_plans_stay_within_ten_percent_of_the_bang_bang_line() -> None:
    """On every seeded random request that auto plans directly, the duration is at most
    DIRECT_OVERHEAD times the time-optimal straight line's."""
    count = 0
    for scenario in random_scenarios(axis_model("dual-iiwa14"), 60, 5):
        try:
            result = plan(MODEL, scenario.start, scenario.goal)
        except PlanningError as error:
            assert error.code == IN_COLLISION  # drawn where only the axes keep 0.14 m
            continue
        if result.report.method != "direct":
            continue
        line = bang_bang_duration(
            scenario.goal - scenario.start, MODEL.velocity_limits, MODEL.acceleration_limits
        )
        assert result.report.duration <= DIRECT_OVERHEAD * line
        count += 1
    assert count >= 15


def test_the_paper_motion_is_shortened_where_that_verifies_and_saves_time() -> None:
    """On the seeded crossing, shortcutting the paper path's configurations gives a faster
    motion than the paper path itself, and that is what the paper candidate returns."""
    start, goal = crossing()
    request = candidates.Request(
        MODEL,
        start,
        goal,
        MODEL.safety_distance,
        MODEL.velocity_limits,
        MODEL.acceleration_limits,
        0.01,
        2.0,
        build_scene(MODEL),
    )
    own = candidates._paper_motion(request, "paper", least_intervention=True)
    assert isinstance(own, candidates.Motion)
    shorter = candidates.shortened(request, own)
    assert shorter.duration < 0.9 * own.duration
    assert "paper.shortcut" in shorter.stages
    result = plan(MODEL, start, goal, PlanOptions(strategy="paper"))
    assert result.report.method == "paper"
    assert result.report.duration == shorter.duration
    assert_accepted(start, goal, result)


def test_a_refusal_at_a_fixed_gap_is_kept_before_the_other_variants() -> None:
    """A candidate returns a check out of work at a fixed gap as a refusal, like too many
    samples near a singularity, but keeps it before its other variants' refusals, first or
    last, so that ``auto`` knows not to run the fallback."""
    from twinarm.planner._errors import WORK_LIMIT, Refusal
    from twinarm.planner._fixed_gaps import FixedGapLimitError

    def raising(error: PlanningError):
        def candidate(request):
            raise error

        return candidates._candidate(candidate)

    for error in (PlanningError(WORK_LIMIT, "too many"), FixedGapLimitError(WORK_LIMIT, "gap")):
        refused = raising(error)(None)
        assert isinstance(refused, Refusal) and refused.error is error
    ended = Refusal(FixedGapLimitError(WORK_LIMIT, "at a fixed gap"))
    other = Refusal(PlanningError(WORK_LIMIT, "too many samples"))
    assert candidates.at_fixed_gap(ended) and not candidates.at_fixed_gap(other)
    for first in (True, False):
        assert candidates._kept(other, ended, first=first) is ended
        assert candidates._kept(ended, other, first=first) is ended
    last = Refusal(PlanningError(WORK_LIMIT, "too many samples"))
    assert candidates._kept(other, last, first=False) is last
    assert candidates._kept(other, last, first=True) is other
