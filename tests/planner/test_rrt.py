"""RRT-Connect and shortcutting (planner/_rrt.py): toy 2-D problems through an exact checker, and
crossing scenarios of the embedded models judged by the independent checker."""

from __future__ import annotations

import hashlib
import itertools
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
import pytest
import world_checker
from old_world import version_1_document, version_1_model
from twinarm.evaluation import checker
from twinarm.evaluation.scenarios import Scenario, crossing_scenarios, uniform_scenarios
from twinarm.planner._errors import INVALID_INPUT, PlanningError
from twinarm.planner._model import RobotModel
from twinarm.planner._rrt import connect, path_time, piece_times, shortcut
from twinarm.planner._validity import Validity

UNIT_BOX = np.array([[0.0, 1.0], [0.0, 1.0]])
WALL_WITH_GAP = np.array([[0.45, 0.0, 0.55, 0.45], [0.45, 0.55, 0.55, 1.0]])
"""Rectangles [x_lo, y_lo, x_hi, y_hi]: a wall at x = 0.5 with a gap at 0.45 < y < 0.55."""
FULL_WALL = np.array([[0.45, 0.0, 0.55, 1.0]])
TOY_STEP = 0.05
"""Tree step (unit-box lengths) for the toy problems."""
UNIT_LIMITS = (np.ones(2), np.ones(2))
"""Velocity 1 and acceleration 1 per axis for the toy cost."""
START, GOAL = np.array([0.1, 0.9]), np.array([0.9, 0.9])
BLOCKED_BUDGET_S = 0.2
"""Budget (s) of the fully blocked search."""
BUDGET_SLACK_S = 2.0
"""Generous wall time (s) beyond the budget within which a blocked search must have returned
(one iteration takes well under a millisecond; the slack is for a loaded machine)."""


class Rectangles:
    """Exact validity of 2-D segments among axis-aligned rectangles (closed), unit box."""

    def __init__(self, boxes: np.ndarray) -> None:
        self.boxes = boxes
        self.calls = 0

    def edges(self, q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
        """(M, 2), (M, 2) -> bool (M,): the segment meets no rectangle (Liang-Barsky clipping)."""
        self.calls += 1
        q0, q1 = np.asarray(q0, dtype=float), np.asarray(q1, dtype=float)
        d = (q1 - q0)[:, None, :]
        lo, hi = self.boxes[None, :, :2], self.boxes[None, :, 2:]
        with np.errstate(divide="ignore", invalid="ignore"):
            t_lo = (lo - q0[:, None, :]) / d
            t_hi = (hi - q0[:, None, :]) / d
        enter = np.where(d != 0, np.minimum(t_lo, t_hi), -np.inf)
        leave = np.where(d != 0, np.maximum(t_lo, t_hi), np.inf)
        inside = (q0[:, None, :] >= lo) & (q0[:, None, :] <= hi)
        parallel_out = (d == 0) & ~inside
        t_in = np.maximum(enter.max(axis=2), 0.0)
        t_out = np.minimum(leave.min(axis=2), 1.0)
        hit = (t_in <= t_out) & ~parallel_out.any(axis=2)
        return ~hit.any(axis=1)


def through_gap(path: np.ndarray) -> bool:
    """Whether the polyline crosses x = 0.5 only inside the gap 0.45 < y < 0.55."""
    crossings = []
    for a, b in itertools.pairwise(path):
        if (a[0] - 0.5) * (b[0] - 0.5) <= 0 and a[0] != b[0]:
            s = (0.5 - a[0]) / (b[0] - a[0])
            crossings.append(a[1] + s * (b[1] - a[1]))
    return bool(crossings) and all(0.45 < y < 0.55 for y in crossings)


def all_edges_valid(checker: Rectangles, path: np.ndarray) -> bool:
    return bool(checker.edges(path[:-1], path[1:]).all())


def test_checker_of_the_tests_sees_the_wall() -> None:
    checker = Rectangles(WALL_WITH_GAP)
    q0 = np.array([[0.1, 0.9], [0.1, 0.5], [0.1, 0.1], [0.5, 0.2]])
    q1 = np.array([[0.9, 0.9], [0.9, 0.5], [0.4, 0.1], [0.5, 0.3]])
    assert checker.edges(q0, q1).tolist() == [False, True, True, False]


def test_direct_edge_when_it_is_free() -> None:
    checker = Rectangles(WALL_WITH_GAP)
    path = connect(np.array([0.1, 0.5]), np.array([0.9, 0.5]), checker, UNIT_BOX, 0, 1.0)
    assert path is not None
    assert path.tolist() == [[0.1, 0.5], [0.9, 0.5]]
    assert checker.calls == 1


def test_wall_with_gap_path_passes_through_the_gap() -> None:
    checker = Rectangles(WALL_WITH_GAP)
    path = connect(START, GOAL, checker, UNIT_BOX, 0, 5.0, step=TOY_STEP)
    assert path is not None
    assert np.array_equal(path[0], START) and np.array_equal(path[-1], GOAL)
    assert all_edges_valid(checker, path)
    assert through_gap(path)
    assert np.all((path >= UNIT_BOX[:, 0]) & (path <= UNIT_BOX[:, 1]))


def test_fully_blocked_returns_none_within_the_budget() -> None:
    checker = Rectangles(FULL_WALL)
    began = time.perf_counter()
    path = connect(
        START,
        GOAL,
        checker,
        UNIT_BOX,
        0,
        BLOCKED_BUDGET_S,
        step=TOY_STEP,
        max_iterations=10**9,
    )
    elapsed = time.perf_counter() - began
    assert path is None
    assert BLOCKED_BUDGET_S <= elapsed < BLOCKED_BUDGET_S + BUDGET_SLACK_S


def test_iteration_cap_ends_a_blocked_search() -> None:
    checker = Rectangles(FULL_WALL)
    path = connect(START, GOAL, checker, UNIT_BOX, 0, 60.0, step=TOY_STEP, max_iterations=50)
    assert path is None
    # The direct edge, then per iteration one extension and at most two connection chunks (the
    # unit box's diagonal is 29 steps).
    assert checker.calls <= 1 + 50 * 3


def test_same_seed_same_bits_whatever_the_budget() -> None:
    first = connect(START, GOAL, Rectangles(WALL_WITH_GAP), UNIT_BOX, 7, 5.0, step=TOY_STEP)
    again = connect(START, GOAL, Rectangles(WALL_WITH_GAP), UNIT_BOX, 7, 50.0, step=TOY_STEP)
    assert first is not None and again is not None
    assert first.tobytes() == again.tobytes()


def test_different_seeds_may_give_different_paths() -> None:
    paths = [
        connect(START, GOAL, Rectangles(WALL_WITH_GAP), UNIT_BOX, seed, 5.0, step=TOY_STEP)
        for seed in range(4)
    ]
    assert all(p is not None for p in paths)
    assert len({p.tobytes() for p in paths}) > 1


def test_metric_weights_change_the_search() -> None:
    plain = connect(START, GOAL, Rectangles(WALL_WITH_GAP), UNIT_BOX, 3, 5.0, step=TOY_STEP)
    weighted = connect(
        START,
        GOAL,
        Rectangles(WALL_WITH_GAP),
        UNIT_BOX,
        3,
        5.0,
        step=TOY_STEP,
        weights=np.array([1.0, 4.0]),
    )
    assert plain is not None and weighted is not None
    assert plain.tobytes() != weighted.tobytes()


class BarelyClearStart(Rectangles):
    """Like :class:`Rectangles`, but an edge touching START is valid only if it is at most
    SHORT_EDGE long: as a configuration barely clear of the other arm, which only short edges
    can be certified to leave."""

    SHORT_EDGE = 0.002

    def edges(self, q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
        valid = super().edges(q0, q1)
        touches = np.all(q0 == START, axis=1) | np.all(q1 == START, axis=1)
        short = np.linalg.norm(np.asarray(q1) - np.asarray(q0), axis=1) <= self.SHORT_EDGE
        return valid & (~touches | short)


def test_a_stuck_root_is_left_by_shorter_steps() -> None:
    """Every step (0.05) from START is refused; a 64th of one (0.00078) is not."""
    checker = BarelyClearStart(WALL_WITH_GAP)
    path = connect(START, GOAL, checker, UNIT_BOX, 0, 5.0, step=TOY_STEP)
    assert path is not None
    assert np.array_equal(path[0], START) and np.array_equal(path[-1], GOAL)
    assert all_edges_valid(checker, path)
    assert np.linalg.norm(path[1] - path[0]) <= BarelyClearStart.SHORT_EDGE


@pytest.mark.parametrize(
    ("arguments", "fragment"),
    [
        ({"budget_s": 0.0}, "budget_s"),
        ({"budget_s": float("inf")}, "budget_s"),
        ({"limits": np.zeros((3, 2))}, "limits"),
        ({"goal": np.zeros(3)}, "goal"),
        ({"weights": np.array([1.0, -1.0])}, "weights"),
    ],
)
def test_bad_input_is_refused_with_what_is_wrong(arguments: dict, fragment: str) -> None:
    call = {
        "start": START,
        "goal": GOAL,
        "validity": Rectangles(WALL_WITH_GAP),
        "limits": UNIT_BOX,
        "seed": 0,
        "budget_s": 1.0,
        **arguments,
    }
    with pytest.raises(PlanningError) as caught:
        connect(**call)
    assert caught.value.code == INVALID_INPUT
    assert fragment in caught.value.message


# --- cost ---------------------------------------------------------------------------------------


def test_piece_times_bang_bang_and_cruise() -> None:
    velocity, acceleration = np.array([1.0, 2.0]), np.array([1.0, 1.0])
    q0 = np.zeros((3, 2))
    q1 = np.array([[4.0, 0.0], [0.25, 0.0], [0.0, 8.0]])
    # 4 rad at 1 rad/s, 1 rad/s^2: 1 s up, 3 s cruise, 1 s down = 5 s; 0.25 rad: 2 sqrt(0.25);
    # 8 rad at 2 rad/s, 1 rad/s^2: 2 s up (2 rad), 2 s cruise, 2 s down = 6 s.
    assert piece_times(q0, q1, velocity, acceleration) == pytest.approx([5.0, 1.0, 6.0])


def test_path_time_is_subadditive() -> None:
    rng = np.random.default_rng(5)
    velocity, acceleration = np.array([1.0, 3.0, 0.5]), np.array([2.0, 1.0, 4.0])
    for _ in range(200):
        a, b, c = rng.uniform(-3, 3, size=(3, 3))
        assert (
            path_time(np.stack([a, c]), velocity, acceleration)
            <= path_time(np.stack([a, b, c]), velocity, acceleration) + 1e-12
        )


# --- shortcut -----------------------------------------------------------------------------------


def test_shortcut_never_lengthens_and_keeps_validity() -> None:
    checker = Rectangles(WALL_WITH_GAP)
    for seed in range(5):
        path = connect(START, GOAL, checker, UNIT_BOX, seed, 5.0, step=TOY_STEP)
        assert path is not None
        short = shortcut(path, checker, seed, *UNIT_LIMITS)
        assert np.array_equal(short[0], START) and np.array_equal(short[-1], GOAL)
        assert all_edges_valid(checker, short)
        assert through_gap(short)
        assert short.shape[0] >= 2
        assert path_time(short, *UNIT_LIMITS) <= path_time(path, *UNIT_LIMITS)


def best_one_turn_time(checker: Rectangles) -> float:
    """Least path_time (s) of START -> v -> GOAL over a 0.005 grid of valid turning points v."""
    grid = np.stack(np.meshgrid(*[np.linspace(0.3, 0.7, 81)] * 2), axis=-1).reshape(-1, 2)
    starts, goals = np.broadcast_to(START, grid.shape), np.broadcast_to(GOAL, grid.shape)
    valid = checker.edges(starts, grid) & checker.edges(grid, goals)
    times = piece_times(starts, grid, *UNIT_LIMITS) + piece_times(grid, goals, *UNIT_LIMITS)
    return float(times[valid].min())


def test_shortcut_comes_near_the_best_one_turn_path() -> None:
    """Rest to rest, the fastest path through the gap turns once in it (each turn is a stop);
    shortcutting the tree's path (5 to 8 times slower) comes within 30 % of it (seeds 0-4:
    1.00 to 1.22 times the best)."""
    checker = Rectangles(WALL_WITH_GAP)
    best = best_one_turn_time(checker)
    for seed in range(5):
        path = connect(START, GOAL, checker, UNIT_BOX, seed, 5.0, step=TOY_STEP)
        assert path is not None
        short = shortcut(path, checker, seed, *UNIT_LIMITS)
        assert path_time(short, *UNIT_LIMITS) <= 1.3 * best


def test_shortcut_is_deterministic() -> None:
    checker = Rectangles(WALL_WITH_GAP)
    path = connect(START, GOAL, checker, UNIT_BOX, 2, 5.0, step=TOY_STEP)
    assert path is not None
    first = shortcut(path, checker, 11, *UNIT_LIMITS)
    again = shortcut(path, Rectangles(WALL_WITH_GAP), 11, *UNIT_LIMITS)
    assert first.tobytes() == again.tobytes()


def test_collinear_vertices_are_dropped() -> None:
    checker = Rectangles(WALL_WITH_GAP)
    line = np.array([[0.1, 0.5], [0.3, 0.5], [0.6, 0.5], [0.9, 0.5]])
    assert shortcut(line, checker, 0, *UNIT_LIMITS).tolist() == [[0.1, 0.5], [0.9, 0.5]]


# --- the real models, judged by the checker ------------------------------------------------------

PRESET_NAMES = ("dual-iiwa14", "paper")
DENSE = 200
"""Checker points per edge (both ends included: 201)."""
REAL_BUDGET_S = 60.0
"""Budget (s) of the real searches: generous, so that the iteration cap, not the machine's
speed, decides (they take milliseconds)."""
HAND_SLACK = 1e-9
"""rad: rounding allowed on the checker's hand-forearm angle."""
BARELY_CLEAR_ITERATIONS = 400
"""Iterations allowed for the barely clear ends: their seeds solve them in 25 and 100; a
stuck root retried with shorter steps towards the samples still found nothing in 1600."""
LIMIT_SLACK = 1e-12
"""rad: rounding allowed on the joint position limits."""


@dataclass(frozen=True)
class Crossing:
    """A crossing scenario whose straight line collides by the checker, and the path found."""

    model: RobotModel
    validity: Validity
    scenario: Scenario
    path: np.ndarray | None


def _dense(path: np.ndarray) -> np.ndarray:
    """Shape (pieces * (DENSE + 1), 14): DENSE + 1 points along each edge of path (K, 14)."""
    lam = np.linspace(0.0, 1.0, DENSE + 1)[None, :, None]
    q0, q1 = path[:-1], path[1:]
    return (q0[:, None] + lam * (q1 - q0)[:, None]).reshape(-1, path.shape[1])


def checker_least_distance(model: RobotModel, path: np.ndarray) -> float:
    """The least surface gap along the path by the independent world checker (less its slack)."""
    gaps, slack = world_checker.least_gap(model.to_document(), _dense(path))
    return float((gaps - slack).min())


def checker_valid(model: RobotModel, path: np.ndarray) -> bool:
    """Every densely resampled point of every edge within the joint limits, the arms' hand limits
    and every checked pair at least the safety distance apart (the world checker)."""
    document = model.to_document()
    q = _dense(path)
    limits = model.position_limits
    if np.any((q < limits[:, 0] - LIMIT_SLACK) | (q > limits[:, 1] + LIMIT_SLACK)):
        return False
    for m, arm in enumerate(document["arms"]):
        limit = checker.hand_forearm_limit(arm)
        angle = checker.hand_forearm_angle(arm, q[:, 7 * m : 7 * m + 7])
        if limit is not None and np.any(angle < limit - HAND_SLACK):
            return False
    return checker_least_distance(model, path) >= model.safety_distance


@pytest.fixture(scope="module", params=PRESET_NAMES)
def crossing(request: pytest.FixtureRequest) -> Crossing:
    # The version 1 world the crossing family is drawn for (capsules of one radius, the axis
    # distance as two radii and a gap).
    model = version_1_model(request.param)
    validity = Validity.for_request(model)
    scenario = next(
        s
        for s in crossing_scenarios(version_1_document(request.param), 10, 0)
        if checker_least_distance(model, np.stack([s.start, s.goal])) < model.safety_distance
    )
    path = connect(
        scenario.start,
        scenario.goal,
        validity,
        model.position_limits,
        0,
        REAL_BUDGET_S,
        weights=1.0 / model.velocity_limits,
    )
    return Crossing(model, validity, scenario, path)


def test_crossing_path_is_valid_by_the_checker(crossing: Crossing) -> None:
    path = crossing.path
    assert path is not None
    assert np.array_equal(path[0], crossing.scenario.start)
    assert np.array_equal(path[-1], crossing.scenario.goal)
    assert path.shape[0] > 2
    assert checker_valid(crossing.model, path)


def test_crossing_shortcut_never_lengthens_and_stays_valid(crossing: Crossing) -> None:
    model, path = crossing.model, crossing.path
    assert path is not None
    velocity, acceleration = model.velocity_limits, model.acceleration_limits
    short = shortcut(path, crossing.validity, 0, velocity, acceleration)
    assert np.array_equal(short[0], path[0]) and np.array_equal(short[-1], path[-1])
    assert short.shape[0] > 2
    assert path_time(short, velocity, acceleration) <= path_time(path, velocity, acceleration)
    assert checker_valid(model, short)


def test_crossing_same_seed_same_bits(crossing: Crossing) -> None:
    model, scenario = crossing.model, crossing.scenario
    again = connect(
        scenario.start,
        scenario.goal,
        Validity.for_request(model),
        model.position_limits,
        0,
        REAL_BUDGET_S,
        weights=1.0 / model.velocity_limits,
    )
    assert again is not None and crossing.path is not None
    assert again.tobytes() == crossing.path.tobytes()


@pytest.mark.parametrize(
    ("family", "seed", "index", "end"),
    [(crossing_scenarios, 1, 22, "goal"), (uniform_scenarios, 1, 41, "start")],
)
def test_an_end_barely_clear_is_left(family: Any, seed: int, index: int, end: str) -> None:
    """dual-iiwa14-crossing-s1-0022: the goal's links are 0.14004 m apart for a safety distance
    of 0.14 m, so no edge of 0.5 rad from it can be certified; dual-iiwa14-uniform-s1-0041: the
    start is 0.1425 m clear, and the steps towards the uniform samples (the start is near the
    box's edge) are refused, a step in about half of all directions is not."""
    model = version_1_model("dual-iiwa14")
    validity = Validity.for_request(model)
    scenario = family(version_1_document("dual-iiwa14"), index + 1, seed)[index]
    clear = float(validity.distances(getattr(scenario, end)[None])[0])
    assert 0.0 < clear - model.safety_distance < 0.003
    path = connect(
        scenario.start,
        scenario.goal,
        validity,
        model.position_limits,
        request_seed(scenario),
        REAL_BUDGET_S,
        weights=1.0 / model.velocity_limits,
        max_iterations=BARELY_CLEAR_ITERATIONS,
    )
    assert path is not None
    assert checker_valid(model, path)


def request_seed(scenario: Scenario) -> int:
    """A seed from the bytes of the scenario's start and goal, as a caller derives it."""
    digest = hashlib.blake2b(scenario.start.tobytes() + scenario.goal.tobytes(), digest_size=8)
    return int.from_bytes(digest.digest(), "little")


def test_every_edge_of_a_shortened_path_passes_the_same_validity() -> None:
    """Merging a chain of short valid steps into one long piece can leave a piece the validity
    cannot certify (its subdivision depth is capped); shortcut() must not return one."""
    model = version_1_model("dual-iiwa14")
    validity = Validity.for_request(model)
    velocity, acceleration = model.velocity_limits, model.acceleration_limits
    for scenario in crossing_scenarios(version_1_document("dual-iiwa14"), 12, 0):
        seed = request_seed(scenario)
        path = connect(
            scenario.start,
            scenario.goal,
            validity,
            model.position_limits,
            seed,
            REAL_BUDGET_S,
            weights=1.0 / velocity,
        )
        assert path is not None
        assert validity.edges(path[:-1], path[1:]).all()
        short = shortcut(path, validity, seed, velocity, acceleration)
        assert validity.edges(short[:-1], short[1:]).all(), scenario.name
