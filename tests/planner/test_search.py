"""The fallback's search (planner/_search.py) on shelf scenarios: arm by arm, retreats, rounds;
the paths judged by the independent checker."""

from __future__ import annotations

import numpy as np
import pytest
from twinarm.evaluation import checker as oracle
from twinarm.evaluation.scenarios import shelf_scenarios
from twinarm.planner import PlanOptions, plan, preset
from twinarm.planner._candidates import Request
from twinarm.planner._layout import ARMS
from twinarm.planner._planning import request_scene
from twinarm.planner._result import MAX_BUDGET_S
from twinarm.planner._search import ArmEdges, arm_validity, find_path, overlapped
from twinarm.planner._validity import Validity

EDGES = 64
"""Random one-arm edges compared between the one-arm and the full validity."""
STEP = 0.4
"""rad: length of those edges."""
DENSE = 40
"""Points per path edge at which the checker judges a found path."""
SHELF_SEED = 0
SHELF_COUNT = 4


@pytest.fixture(scope="module")
def shelf() -> tuple:
    model = preset("default")
    return model, shelf_scenarios(model.to_document(), SHELF_COUNT, SHELF_SEED)


def _request(model, scenario) -> Request:
    scene = request_scene(model, list(scenario.obstacles), ((), ()))
    return Request(
        model=model,
        start=scenario.start,
        goal=scenario.goal,
        safety=model.safety_distance,
        velocity=model.velocity_limits,
        acceleration=model.acceleration_limits,
        period=0.01,
        budget=MAX_BUDGET_S,
        scene=scene,
    )


def test_one_arm_validity_agrees_with_the_whole_world_on_one_arm_edges(shelf) -> None:
    model, scenarios = shelf
    scenario = scenarios[0]
    scene = request_scene(model, list(scenario.obstacles), ((), ()))
    full = Validity(model, model.safety_distance, scene)
    rng = np.random.default_rng(5)
    for arm in range(2):
        edges = ArmEdges(arm_validity(full, arm), scenario.start, arm)
        columns = ARMS[arm]
        q0 = scenario.start[columns] + rng.uniform(-STEP, STEP, (EDGES, 7))
        q1 = q0 + rng.uniform(-STEP, STEP, (EDGES, 7))
        limits = model.position_limits[columns]
        q0, q1 = np.clip(q0, *limits.T), np.clip(q1, *limits.T)
        mine = edges.edges(q0, q1)
        assert np.array_equal(mine, full.edges(edges.embed(q0), edges.embed(q1)))
        assert 0 < mine.sum() < EDGES  # both answers occur


def test_found_paths_are_valid_by_the_checker(shelf) -> None:
    model, scenarios = shelf
    document = model.to_document()
    for scenario in scenarios:
        request = _request(model, scenario)
        validity = request.validity()
        path = find_path(
            scenario.start,
            scenario.goal,
            validity,
            model.position_limits,
            model.velocity_limits,
            model.acceleration_limits,
            request.seed,
            MAX_BUDGET_S,
        )
        assert path is not None, scenario.name
        assert np.array_equal(path[0], scenario.start) and np.array_equal(path[-1], scenario.goal)
        lam = np.linspace(0.0, 1.0, DENSE + 1)[None, :, None]
        dense = (path[:-1, None] + lam * (path[1:] - path[:-1])[:, None]).reshape(-1, 14)
        world = oracle.World(document, list(scenario.obstacles), ([], []))
        hits = oracle.first_collisions(world, dense, model.safety_distance)
        assert not any(hits), scenario.name


def test_a_hand_in_the_shelf_is_planned_and_the_plan_passes_the_checker(shelf) -> None:
    model, scenarios = shelf
    scenario = scenarios[0]  # failed before the retreats, in 14-D and arm by arm alike
    result = plan(
        model,
        scenario.start,
        scenario.goal,
        PlanOptions(budget=MAX_BUDGET_S),
        obstacles=list(scenario.obstacles),
    )
    assert result.report.method == "fallback"
    document = model.to_document()
    violations = oracle.plan_violations(
        document, scenario.start, scenario.goal, result, obstacles=list(scenario.obstacles)
    )
    assert violations == []


class _OneArmAtATime:
    """Edges valid where at most one arm moves (or all, with ``everything``)."""

    def __init__(self, everything: bool) -> None:
        self.everything = everything

    def edges(self, q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
        moving = [np.abs(q1[:, c] - q0[:, c]).max(axis=1) > 0 for c in ARMS]
        return np.ones(len(q0), bool) if self.everything else ~(moving[0] & moving[1])


def test_the_second_arm_starts_at_once_where_valid_else_after_the_first() -> None:
    start, goal = np.zeros(14), np.ones(14)
    first = np.array([[0.0] * 7, [0.5] * 7, [1.0] * 7])
    second = np.array([[0.0] * 7, [1.0] * 7])
    weights = np.ones(14)
    together = overlapped(start, goal, (0, 1), [first, second], _OneArmAtATime(True), weights)
    assert together.shape == (3, 14) and np.array_equal(together[1], np.r_[[0.5] * 7, [0.5] * 7])
    apart = overlapped(start, goal, (1, 0), [second, first], _OneArmAtATime(False), weights)
    assert np.array_equal(apart[:, :7], [[0.0] * 7, [0.0] * 7, [0.5] * 7, [1.0] * 7])
    assert np.array_equal(apart[:, 7:], [[0.0] * 7, [1.0] * 7, [1.0] * 7, [1.0] * 7])
