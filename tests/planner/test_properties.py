"""Property tests: random valid requests of both presets; every returned plan passes the checker.

A request is valid when start and goal are inside the position limits, each hand keeps its
arm's hand-forearm limit where the model sets one (the paper preset: 90 deg; dual-iiwa14: none)
and the arms keep the safety distance (all judged by the checker). The
planner may refuse (a PlanningError with one of CODES), but whatever it returns must satisfy the
contract (checker.check_trajectory() == []).

Configurations are drawn by a numpy generator seeded from hypothesis (so they are never the exact
zeros hypothesis likes: an exactly straight wrist once made the planner allocate gigabytes, see
test_planning.py::test_straight_wrist_start_plans_in_bounded_time_and_memory; a relapse must not
take this process down). Each plan gets PLAN_TIMEOUT_S.
"""

from __future__ import annotations

import signal
from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np
import pytest
import world_checker
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from twinarm.evaluation import checker
from twinarm.planner import CODES, PlanningError, PlanOptions, RobotModel, plan, preset
from twinarm.planner._result import MAX_BUDGET_S

PLAN_TIMEOUT_S = 20
"""s: longest one plan() may take here (they take ~0.1-1 s)."""
EXAMPLES_PER_PRESET = 8
"""Hypothesis examples per preset (keeps the file under a minute on 2 cores)."""
CANDIDATES = 4000
"""Configurations drawn at once from which valid ones are picked."""
MODELS = {name: preset(name) for name in ("paper", "dual-iiwa14")}
DOCUMENTS = {name: model.to_document() for name, model in MODELS.items()}


@contextmanager
def time_limit(seconds: int) -> Iterator[None]:
    def expire(signum: int, frame: object) -> None:
        raise TimeoutError(f"plan() took more than {seconds} s")

    previous = signal.signal(signal.SIGALRM, expire)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)


def valid(name: str, q: np.ndarray) -> np.ndarray:
    """Mask (N,) of configurations q (N, 14) that are valid ends of a request."""
    document, model = DOCUMENTS[name], MODELS[name]
    limits = model.position_limits
    ok = np.all((q >= limits[:, 0]) & (q <= limits[:, 1]), axis=1)
    for i, arm in enumerate(document["arms"]):
        limit = checker.hand_forearm_limit(arm)
        if limit is not None:
            ok &= checker.hand_forearm_angle(arm, q[:, 7 * i : 7 * i + 7]) >= limit
    gaps, slack = world_checker.least_gap(document, q)
    return ok & (gaps - slack >= model.safety_distance)


def draw_valid(name: str, rng: np.random.Generator, count: int) -> np.ndarray:
    """Shape (count, 14): valid configurations drawn uniformly inside the limits."""
    limits = MODELS[name].position_limits
    q = rng.uniform(limits[:, 0], limits[:, 1], size=(CANDIDATES, 14))
    picked = q[valid(name, q)]
    assert len(picked) >= count, "too few valid configurations: widen CANDIDATES"
    return picked[:count]


def check(name: str, start: np.ndarray, goal: np.ndarray) -> bool:
    """Plan; a refusal must carry a known code, a plan must pass the checker. True if planned."""
    try:
        with time_limit(PLAN_TIMEOUT_S):
            result = plan(MODELS[name], start, goal)
    except PlanningError as error:
        assert error.code in CODES
        assert error.message
        return False
    assert checker.plan_violations(DOCUMENTS[name], start, goal, result) == []
    gaps, slack = world_checker.least_gap(DOCUMENTS[name], result.trajectory.positions)
    assert (gaps - slack).min() >= MODELS[name].safety_distance
    return True


@pytest.mark.parametrize("name", sorted(MODELS))
@settings(
    derandomize=True,
    max_examples=EXAMPLES_PER_PRESET,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)
@given(seed=st.integers(0, 2**32 - 1))
def test_random_requests_plan_or_refuse_cleanly(name: str, seed: int) -> None:
    start, goal = draw_valid(name, np.random.default_rng(seed), 2)
    check(name, start, goal)


def wrist_lines_gap(model: RobotModel, start: np.ndarray, goal: np.ndarray) -> np.ndarray:
    """Least distance (N,) of the wrists moving on straight lines (closed form of eq. 3-4)."""
    document = model.to_document()
    w = [
        np.stack(
            [
                checker.arm_points(document["arms"][i], q[:, 7 * i : 7 * i + 7])[:, 3]
                for i in range(2)
            ],
            axis=1,
        )
        for q in (start, goal)
    ]
    a = w[0][:, 1] - w[0][:, 0]
    rate = (w[1][:, 1] - w[1][:, 0]) - a
    rate2 = np.einsum("nk,nk->n", rate, rate)
    u = np.clip(-np.einsum("nk,nk->n", a, rate) / np.where(rate2 > 0, rate2, 1.0), 0.0, 1.0)
    return np.linalg.norm(a + u[:, None] * rate, axis=1)


def crossing_requests(name: str, seed: int, count: int) -> tuple[np.ndarray, np.ndarray]:
    """Valid start/goal pairs whose straight wrist lines come closer than the wrist bodies'
    radii plus the safety distance (like the paper's example, where they meet): the case
    stage 1 exists for."""
    rng = np.random.default_rng(seed)
    model = MODELS[name]
    starts, goals = [], []
    while sum(len(s) for s in starts) < count:
        start = draw_valid(name, rng, 400)
        goal = draw_valid(name, rng, 400)
        crossing = wrist_lines_gap(model, start, goal) < WRIST_SEPARATION[name]
        starts.append(start[crossing])
        goals.append(goal[crossing])
    return np.concatenate(starts)[:count], np.concatenate(goals)[:count]


WRIST_SEPARATION = {"dual-iiwa14": 0.114 + 0.114 + 0.02, "paper": 10.0}
"""Model units: the distance between wrist axes at which the wrist bodies (forearm radii,
dual-iiwa14; r = 5, paper) keep the safety distance: the paper's r_t."""
CROSSING_METHODS = {
    "paper": ["fallback", "direct", "direct", "direct", "coordinated", "direct"],
    "dual-iiwa14": ["fallback", "fallback", "paper", "direct", "direct", "direct"],
}
"""The candidate each seeded wide-range crossing request is planned by (deterministic: the
fallback's search is seeded from the request and its budget is never reached here)."""


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(CROSSING_METHODS))
def test_crossing_requests_all_plan_and_pass_the_checker(name: str) -> None:
    """Every one plans (once the paper preset's were a strict xfail: a joint crossed its limit
    mid-path on all four), by the pinned candidate, and passes the checker."""
    expected = CROSSING_METHODS[name]
    starts, goals = crossing_requests(name, seed=31, count=len(expected))
    methods = []
    for start, goal in zip(starts, goals, strict=True):
        result = plan(MODELS[name], start, goal, PlanOptions(budget=MAX_BUDGET_S))
        assert checker.plan_violations(DOCUMENTS[name], start, goal, result) == []
        gaps, slack = world_checker.least_gap(DOCUMENTS[name], result.trajectory.positions)
        assert (gaps - slack).min() >= MODELS[name].safety_distance
        methods.append(result.report.method)
    assert methods == expected
