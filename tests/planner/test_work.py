"""Every request's work is bounded: the caller's deadline (``DEADLINE_EXCEEDED``), the samples
a motion may have (``WORK_LIMIT``) and the fallback's budget; and a safety distance of 0."""

from __future__ import annotations

import re
import time

import numpy as np
import pytest
from sample_requests import SAMPLE_GOAL, SAMPLE_START
from thin_arms import COLUMNS, arms_alone
from twinarm.evaluation import checker
from twinarm.planner import PlanningError, PlanOptions, RobotModel, plan, preset
from twinarm.planner._errors import DEADLINE_EXCEEDED, NO_COLLISION_FREE_PATH, WORK_LIMIT
from twinarm.planner._work import Meter

MODEL = preset("dual-iiwa14")
DOCUMENT = MODEL.to_document()
THIN = arms_alone()
"""The arms alone with thin links: their least gap is the columns' (:mod:`thin_arms`)."""
STUCK = COLUMNS - 1e-5
"""m: a safety gap the ends keep on :data:`THIN` but no search keeps between its samples (the
upper arms start at the shoulders, the columns' gap apart), yet far enough from that fixed gap
not to be refused before the search (:mod:`twinarm.planner._fixed_gaps`: within about 2e-6 m)."""


def refusal(options: PlanOptions, model: RobotModel = MODEL, **keywords: float) -> PlanningError:
    with pytest.raises(PlanningError) as caught:
        plan(model, SAMPLE_START, SAMPLE_GOAL, options, **keywords)
    return caught.value


def stopped_in(candidate: str) -> re.Pattern[str]:
    """The message of a request stopped by its deadline while ``candidate`` ran."""
    return re.compile(
        rf"planning stopped after \d+\.\d{{3}} s, past the request's deadline, while the "
        rf"{candidate} candidate ran"
    )


# --- the deadline -------------------------------------------------------------------------------


def test_a_meter_without_a_deadline_never_stops() -> None:
    Meter().check()
    Meter(deadline=time.monotonic() + 60.0).check()


def test_a_meter_past_its_deadline_says_how_long_and_where() -> None:
    meter = Meter(deadline=time.monotonic() - 1.0, started=time.monotonic() - 2.0)
    meter.candidate = "paper"
    with pytest.raises(PlanningError) as caught:
        meter.check()
    assert caught.value.code == DEADLINE_EXCEEDED
    assert stopped_in("paper").fullmatch(caught.value.message)
    assert caught.value.detail["candidate"] == "paper"
    assert caught.value.detail["elapsed"] >= 2.0


def test_a_deadline_already_past_stops_before_the_first_candidate() -> None:
    error = refusal(PlanOptions(), deadline=time.monotonic() - 1.0)
    assert error.code == DEADLINE_EXCEEDED
    assert stopped_in("direct").fullmatch(error.message)


def test_a_deadline_stops_the_fallback_search_before_its_budget() -> None:
    """The search cannot succeed (STUCK) and has 60 s of budget; the deadline stops it."""
    options = PlanOptions(safety_distance=STUCK, strategy="fallback", budget=60.0)
    error = refusal(options, THIN, deadline=time.monotonic() + 0.3)
    assert error.code == DEADLINE_EXCEEDED
    assert stopped_in("fallback").fullmatch(error.message)


def test_the_timeout_option_sets_a_deadline() -> None:
    error = refusal(PlanOptions(timeout=1e-9))
    assert error.code == DEADLINE_EXCEEDED
    assert stopped_in("direct").fullmatch(error.message)


def test_a_distant_deadline_changes_nothing() -> None:
    free = plan(MODEL, SAMPLE_START, SAMPLE_GOAL, PlanOptions(strategy="paper"))
    timed = plan(
        MODEL,
        SAMPLE_START,
        SAMPLE_GOAL,
        PlanOptions(strategy="paper", timeout=600.0),
        deadline=time.monotonic() + 600.0,
    )
    np.testing.assert_array_equal(free.trajectory.positions, timed.trajectory.positions)
    np.testing.assert_array_equal(free.trajectory.time_from_start, timed.trajectory.time_from_start)


# --- the fallback's budget ----------------------------------------------------------------------


def test_a_tiny_budget_stops_the_fallback_within_its_first_validity_call() -> None:
    options = PlanOptions(safety_distance=STUCK, strategy="fallback", budget=1e-9)
    error = refusal(options, THIN)
    assert error.code == NO_COLLISION_FREE_PATH
    assert error.message == (
        "fallback: no collision-free joint path found within the budget of 1e-09 s"
    )


# --- samples ------------------------------------------------------------------------------------


@pytest.mark.parametrize("strategy", ["auto", "direct"])
def test_too_many_samples_is_a_work_limit_naming_the_options(strategy: str) -> None:
    options = PlanOptions(
        velocity_scale=0.001, acceleration_scale=0.001, sample_period=0.001, strategy=strategy
    )
    error = refusal(options)
    assert error.code == WORK_LIMIT
    assert error.message == (
        "the motion would take 229.683 s at these limits: more than 40000 samples at 0.001 s "
        "(options.velocity_scale, options.acceleration_scale or options.sample_period is too "
        "small)"
    )
    assert error.detail["fields"] == [
        "options.velocity_scale",
        "options.acceleration_scale",
        "options.sample_period",
    ]


def test_a_path_with_too_many_samples_names_the_singularity_too() -> None:
    options = PlanOptions(velocity_scale=0.001, acceleration_scale=0.001, strategy="paper_strategy")
    error = refusal(options)
    assert error.code == WORK_LIMIT
    assert re.fullmatch(
        r"the motion would take [0-9.]+ s at these limits: more than 40000 samples at 0\.01 s "
        r"\(the path passes too close to a singularity, or options\.velocity_scale, "
        r"options\.acceleration_scale or options\.sample_period is too small\)",
        error.message,
    )


# --- safety distance 0 --------------------------------------------------------------------------


def test_a_safety_distance_of_zero_is_accepted() -> None:
    result = plan(MODEL, SAMPLE_START, SAMPLE_GOAL, PlanOptions(safety_distance=0.0))
    assert result.report.safety_distance == 0.0
    assert result.report.method == "direct"
    violations = checker.plan_violations(
        DOCUMENT, np.array(SAMPLE_START), np.array(SAMPLE_GOAL), result, safety_distance=0.0
    )
    assert violations == []


def test_a_safety_distance_of_zero_lets_the_arms_come_closer() -> None:
    """A start that leans the left arm towards the right one: at the model's safety distance
    the straight line does not verify, at 0 it does, and the arms come closer than that."""
    start = np.array(SAMPLE_START)
    start[[0, 1, 3]] = [-np.pi / 2, 0.55, 0.0]
    goal = np.array(SAMPLE_GOAL)
    assert plan(MODEL, start, goal).report.method != "direct"
    result = plan(MODEL, start, goal, PlanOptions(safety_distance=0.0, strategy="direct"))
    assert result.report.clearance.kind == "arm_arm"
    assert result.report.clearance.gap < MODEL.safety_distance
    assert checker.plan_violations(DOCUMENT, start, goal, result, safety_distance=0.0) == []


def test_the_time_law_calls_its_checkpoint_before_each_round() -> None:
    from twinarm.planner._time_law import parameterise

    start, goal = np.array(SAMPLE_START), np.array(SAMPLE_GOAL)

    def path(t: np.ndarray) -> np.ndarray:
        return start + np.asarray(t)[:, None] * (goal - start)

    calls: list[int] = []

    class StopError(Exception):
        pass

    def checkpoint() -> None:
        calls.append(1)
        raise StopError

    limits = (MODEL.velocity_limits, MODEL.acceleration_limits)
    with pytest.raises(StopError):
        parameterise(path, np.array([0.0, 1.0]), *limits, 0.01, checkpoint=checkpoint)
    assert calls == [1]
    free = parameterise(path, np.array([0.0, 1.0]), *limits, 0.01)
    counted = parameterise(path, np.array([0.0, 1.0]), *limits, 0.01, checkpoint=calls.clear)
    np.testing.assert_array_equal(free.positions, counted.positions)
