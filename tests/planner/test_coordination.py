"""Tests of the coordination diagram (planner/_coordination.py).

First the algorithm alone: the dynamic programme on hand-made boolean grids (expected paths and
costs derived by hand in the comments), then the whole search against a checker whose obstacles
are rectangles of the square of path parameters (arm 1's first joint is s1, arm 2's first joint
is s2), with the result checked by dense sampling written here. Then the real dual-iiwa14 model
with the planner's validity checker, each returned edge checked by the independent checker.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
import world_checker
from old_world import version_1_document
from twinarm.evaluation import checker
from twinarm.evaluation.scenarios import crossing_scenarios, random_scenarios
from twinarm.planner import RobotModel, preset
from twinarm.planner import _coordination as coordination
from twinarm.planner._coordination import (
    MOVES,
    Coordination,
    configurations_at,
    coordinate,
    corner_indices,
    monotone_path,
    moves_between,
    search,
    segment_duration,
    step_costs,
    straight_line_durations,
)
from twinarm.planner._validity import Validity

SQUARE_SAMPLES = 2001
"""Points per returned segment at which the rectangle obstacles are checked."""
COST_SLACK = 1e-12
"""s: rounding allowed between a hand-summed cost and the programme's."""
GRID_SLACK_STEPS = 2
"""Grid steps by which a grid path may exceed the continuous optimum (it rounds corners)."""

START = np.zeros(14)
GOAL = np.zeros(14)
GOAL[0] = GOAL[7] = 1.0
"""With these ends, joint 0 is s1 and joint 7 is s2 all along the diagram."""


# --- the dynamic programme on hand-made grids ----------------------------------------------------


def grid_from(rows: list[str]) -> np.ndarray:
    """A free-node grid (n, n) from text drawn with s2 upwards and s1 rightwards ('#' blocked)."""
    picture = np.array([list(row) for row in rows[::-1]]) != "#"  # [j, i]
    return picture.T


def path_cost(path: np.ndarray, costs: np.ndarray) -> float:
    kinds = {tuple(step): m for m, step in enumerate(MOVES.tolist())}
    return float(sum(costs[kinds[tuple(step)]] for step in np.diff(path, axis=0).tolist()))


def assert_monotone_on_free(path: np.ndarray, free: np.ndarray) -> None:
    n = free.shape[0]
    assert path[0].tolist() == [0, 0] and path[-1].tolist() == [n - 1, n - 1]
    assert {tuple(step) for step in np.diff(path, axis=0).tolist()} <= {(1, 1), (1, 0), (0, 1)}
    assert free[path[:, 0], path[:, 1]].all()


def test_free_grid_gives_the_diagonal() -> None:
    free = np.ones((5, 5), dtype=bool)
    path = monotone_path(moves_between(free), np.array([1.0, 1.0, 1.0]))
    assert path is not None
    assert path.tolist() == [[k, k] for k in range(5)]


def test_blocked_centre_costs_one_extra_move() -> None:
    # Node (2, 2) blocked, equal arm times: the diagonal needs 4 moves; every detour replaces one
    # diagonal move by two single-arm moves: cost 5 (in units of one move).
    free = grid_from(
        [
            ".....",
            ".....",
            "..#..",
            ".....",
            ".....",
        ]
    )
    costs = np.array([1.0, 1.0, 1.0])
    path = monotone_path(moves_between(free), costs)
    assert path is not None
    assert_monotone_on_free(path, free)
    assert path_cost(path, costs) == 5.0


def test_wall_forces_arm_1_to_wait() -> None:
    # Column s1 = 2 is blocked below s2 = 3: arm 2 must reach s2 = 3 before arm 1 passes s1 = 2,
    # so arm 1 waits. Cheapest with equal times: (0,0) d (1,1) +s2 (1,2) d (2,3) d (3,4) +s1
    # (4,4): 5 moves; the diagonal would be 4.
    free = grid_from(
        [
            ".....",
            ".....",
            "..#..",
            "..#..",
            "..#..",
        ]
    )
    costs = np.array([1.0, 1.0, 1.0])
    path = monotone_path(moves_between(free), costs)
    assert path is not None
    assert_monotone_on_free(path, free)
    assert path_cost(path, costs) == 5.0
    at_column = path[path[:, 0] == 2]
    assert (at_column[:, 1] >= 3).all()
    waits = np.diff(path, axis=0).tolist().count([0, 1])
    assert waits >= 1


def test_unequal_times_blocked_centre() -> None:
    # Node (2, 2) blocked; arm 1 takes 3 s per move, arm 2 1 s, so a diagonal move costs 3 s.
    # Arm 1 needs 4 advances of 3 s each, whether alone or diagonal, and at most 3 can be
    # diagonal (a path of 4 diagonals passes (2, 2)), so one +s2 move (1 s) is added: 13 s.
    free = grid_from(
        [
            ".....",
            ".....",
            "..#..",
            ".....",
            ".....",
        ]
    )
    costs = np.array([3.0, 3.0, 1.0])
    path = monotone_path(moves_between(free), costs)
    assert path is not None
    assert_monotone_on_free(path, free)
    assert path_cost(path, costs) == 13.0


def brute_force_cost(allowed: np.ndarray, costs: np.ndarray) -> float:
    """Least cost to the last node by plain recursion over every arrival (no vectorising)."""
    n = allowed.shape[1]
    best: dict[tuple[int, int], float] = {(0, 0): 0.0}

    def to(i: int, j: int) -> float:
        if (i, j) not in best:
            options = [
                to(i - di, j - dj) + costs[m]
                for m, (di, dj) in enumerate(MOVES.tolist())
                if i - di >= 0 and j - dj >= 0 and allowed[m, i, j]
            ]
            best[(i, j)] = min(options, default=float("inf"))
        return best[(i, j)]

    return to(n - 1, n - 1)


@pytest.mark.parametrize("seed", range(40))
def test_programme_matches_brute_force_on_random_grids(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 9))
    free = rng.uniform(size=(n, n)) > rng.uniform(0.0, 0.5)
    free[0, 0] = free[-1, -1] = True
    allowed = moves_between(free) & (rng.uniform(size=(3, n, n)) > 0.1)
    costs = rng.uniform(0.0, 2.0, size=3)
    costs[0] = max(costs[0], costs[1], costs[2])  # as step_costs gives: max of the two arms
    expected = brute_force_cost(allowed, costs)
    path = monotone_path(allowed, costs)
    if expected == float("inf"):
        assert path is None
        return
    assert path is not None
    assert_monotone_on_free(path, free)
    kinds = {tuple(step): m for m, step in enumerate(MOVES.tolist())}
    assert all(
        allowed[kinds[tuple(path[k + 1] - path[k])], *path[k + 1]] for k in range(len(path) - 1)
    )
    assert path_cost(path, costs) == pytest.approx(expected, abs=COST_SLACK)


def test_no_monotone_path_gives_none() -> None:
    wall = grid_from(
        [
            "..#..",
            "..#..",
            "..#..",
            "..#..",
            "..#..",
        ]
    )
    assert monotone_path(moves_between(wall), np.ones(3)) is None
    assert monotone_path(moves_between(np.zeros((5, 5), dtype=bool)), np.ones(3)) is None
    blocked_goal = np.ones((5, 5), dtype=bool)
    blocked_goal[4, 4] = False
    assert monotone_path(moves_between(blocked_goal), np.ones(3)) is None
    # A free node reached only against the monotone order does not help: the goal corner's
    # neighbours (3, 4), (4, 3) and (3, 3) are blocked.
    cut = np.ones((5, 5), dtype=bool)
    cut[3, 4] = cut[4, 3] = cut[3, 3] = False
    assert monotone_path(moves_between(cut), np.ones(3)) is None


def test_refused_move_between_free_nodes_is_avoided() -> None:
    # All nodes free, but the diagonal move into (2, 2) is refused (its edge is invalid): the
    # path goes round it through (2, 1) or (1, 2), still through (2, 2) at most by a single move.
    allowed = moves_between(np.ones((5, 5), dtype=bool))
    allowed[0, 2, 2] = False
    costs = np.ones(3)
    path = monotone_path(allowed, costs)
    assert path is not None
    assert path_cost(path, costs) == 5.0
    steps = np.diff(path, axis=0)
    into = [k for k in range(len(steps)) if path[k + 1].tolist() == [2, 2]]
    assert all(steps[k].tolist() != [1, 1] for k in into)


def test_moves_between_needs_both_ends_free() -> None:
    free = np.ones((3, 3), dtype=bool)
    free[1, 1] = False
    moves = moves_between(free)
    assert moves.shape == (3, 3, 3)
    # Nothing arrives at the blocked node, nothing leaves it, nothing arrives from outside.
    assert not moves[:, 1, 1].any()
    assert not moves[0, 2, 2] and not moves[1, 2, 1] and not moves[2, 1, 2]
    assert not moves[0, 0, :].any() and not moves[0, :, 0].any()
    assert not moves[1, 0, :].any() and not moves[2, :, 0].any()
    assert moves[0, 1, 2] and moves[1, 2, 0] and moves[2, 0, 2]


def test_corner_indices_drop_collinear_nodes() -> None:
    path = np.array([[0, 0], [1, 1], [2, 2], [2, 3], [2, 4], [3, 4], [4, 4]])
    assert corner_indices(path).tolist() == [0, 2, 4, 6]
    assert corner_indices(path[:2]).tolist() == [0, 1]


def test_step_costs_and_duration() -> None:
    times = np.array([2.0, 0.5])
    assert step_costs(times, 4).tolist() == [0.5, 0.5, 0.125]
    # (0,0) -> (0.5, 1) -> (1, 1): max(1, 0.5) + max(1, 0) = 2 s.
    assert segment_duration(np.array([[0, 0], [0.5, 1.0], [1.0, 1.0]]), times) == 2.0


def test_straight_line_durations() -> None:
    velocity = np.full(14, 2.0)
    acceleration = np.full(14, 4.0)
    start = np.zeros(14)
    goal = np.zeros(14)
    # Arm 1: joint 0 moves 3 rad at 2 rad/s, 4 rad/s^2: ramps of 0.5 s over 0.5 rad each, 2 rad
    # coasting for 1 s: 2 s. Joint 1 moves 1 rad: slower path limits come from joint 0 alone.
    goal[0], goal[1] = 3.0, 1.0
    # Arm 2: joint 7 moves 0.25 rad: a triangle, 2 sqrt(0.25 / 4) = 0.5 s.
    goal[7] = -0.25
    durations = straight_line_durations(start, goal, velocity, acceleration)
    assert durations == pytest.approx([2.0, 0.5], abs=COST_SLACK)
    assert straight_line_durations(start, start, velocity, acceleration).tolist() == [0.0, 0.0]


# --- the whole search against rectangle obstacles of the square ----------------------------------


class RectangleChecker:
    """A checker whose invalid configurations are closed rectangles [lo, hi] of the square
    (s1, s2) = (q[0], q[7]); it counts its calls to check that the search batches them."""

    def __init__(self, *rectangles: tuple[tuple[float, float], tuple[float, float]]) -> None:
        self.rectangles = np.array(rectangles, dtype=float).reshape(-1, 2, 2)  # (R, lo/hi, s)
        self.configuration_calls: list[int] = []
        self.edge_calls: list[int] = []
        self.accepted: set[tuple[bytes, bytes]] = set()

    @staticmethod
    def parameters(q: np.ndarray) -> np.ndarray:
        return q[:, [0, 7]]

    def configurations(self, q: np.ndarray) -> np.ndarray:
        self.configuration_calls.append(len(q))
        s = self.parameters(q)[:, None]
        inside = (s >= self.rectangles[:, 0]) & (s <= self.rectangles[:, 1])
        return ~inside.all(axis=2).any(axis=1)

    def edges(self, q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
        """Exact segment-rectangle test (slabs): the edge is valid if it meets no rectangle."""
        self.edge_calls.append(len(q0))
        a = self.parameters(q0)[:, None]  # (M, 1, 2)
        d = self.parameters(q1)[:, None] - a
        lo, hi = self.rectangles[:, 0], self.rectangles[:, 1]  # (R, 2)
        with np.errstate(divide="ignore", invalid="ignore"):
            t_lo, t_hi = (lo - a) / d, (hi - a) / d
        moving = d != 0
        enter = np.where(moving, np.minimum(t_lo, t_hi), np.where((a >= lo) & (a <= hi), 0, 2))
        leave = np.where(moving, np.maximum(t_lo, t_hi), np.where((a >= lo) & (a <= hi), 1, -1))
        first = np.maximum(enter.max(axis=2), 0.0)
        last = np.minimum(leave.min(axis=2), 1.0)
        valid = ~(first <= last).any(axis=1)
        self.accepted.update(
            (a.tobytes(), b.tobytes()) for a, b, ok in zip(q0, q1, valid, strict=True) if ok
        )
        return valid


def blocked_by(s: np.ndarray, rectangles: np.ndarray) -> np.ndarray:
    """Shape (N,) bool: points s (N, 2) inside any closed rectangle (R, 2, 2)."""
    inside = (s[:, None] >= rectangles[:, 0]) & (s[:, None] <= rectangles[:, 1])
    return inside.all(axis=2).any(axis=1)


def assert_clear_monotone_motion(waypoints: np.ndarray, checker: RectangleChecker) -> None:
    assert np.array_equal(waypoints[0], START) and np.array_equal(waypoints[-1], GOAL)
    # Every segment is an edge the checker accepted (a grid move or a shortcut).
    for a, b in itertools.pairwise(waypoints):
        assert (a.tobytes(), b.tobytes()) in checker.accepted
    # Both arms stay on their own straight joint lines: only joints 0 and 7 move.
    others = np.delete(waypoints, [0, 7], axis=1)
    assert not others.any()
    s = waypoints[:, [0, 7]]
    assert (np.diff(s, axis=0) >= 0).all()
    fractions = np.linspace(0.0, 1.0, SQUARE_SAMPLES)[:, None, None]
    dense = (s[:-1] + fractions * (s[1:] - s[:-1])).reshape(-1, 2)
    assert not blocked_by(dense, checker.rectangles).any()


def test_free_diagonal_is_the_answer() -> None:
    checker = RectangleChecker(((0.7, 0.0), (1.0, 0.2)), ((0.0, 0.8), (0.1, 1.0)))
    result = search(START, GOAL, checker, (1.0, 1.0))
    assert result.waypoints is not None
    assert np.array_equal(result.waypoints, np.stack([START, GOAL]))
    assert result.grid == 0 and result.checked_edges == 1
    assert result.duration == 1.0
    assert checker.configuration_calls == []


def test_obstacle_forces_arm_1_to_wait() -> None:
    # Blocked: s1 in [0.4, 0.6] while s2 <= 0.7. Any motion must have s2 > 0.7 before s1
    # reaches 0.4: arm 1 waits. With equal times the continuous optimum goes straight to the
    # corner (0.4, 0.7) (0.7 s), along the top to (0.6, 0.7) (0.2 s) and on to (1, 1) (0.4 s):
    # 1.3 s, against 1 s on the diagonal.
    checker = RectangleChecker(((0.4, 0.0), (0.6, 0.7)))
    result = search(START, GOAL, checker, (1.0, 1.0), grid=40)
    assert result.waypoints is not None
    assert_clear_monotone_motion(result.waypoints, checker)
    s = result.waypoints[:, [0, 7]]
    before = s[s[:, 0] <= 0.4]
    assert (before[:, 1] >= before[:, 0]).all()  # arm 2 ahead of arm 1 until the obstacle
    assert 1.3 - COST_SLACK <= result.duration <= 1.3 + GRID_SLACK_STEPS / 40
    assert result.duration == pytest.approx(segment_duration(s, np.ones(2)), abs=COST_SLACK)
    assert len(result.waypoints) <= 5
    # Node (i, j) at (i, j) / 40 is blocked for i in 16..24 and j in 0..28: 9 * 29 nodes.
    assert result.blocked_nodes == 9 * 29
    # One batch of configurations for every node; after the diagonal's single edge, one batch
    # of the path's moves (they are all valid: the rectangle is closed, the grid path keeps to
    # free nodes and no move between two free nodes crosses it), then the shortcuts.
    assert checker.configuration_calls == [41 * 41]
    assert checker.edge_calls[0] == 1
    assert 40 <= checker.edge_calls[1] <= 2 * 40
    assert result.refused_moves == 0


@pytest.mark.parametrize("lazy_rounds", [0, 1, 4, 5, 8])
def test_refused_moves_between_free_nodes_are_counted(
    lazy_rounds: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    # A thin obstacle between grid nodes: no node is blocked, but the moves crossing it are.
    # Whether found by lazy rounds or by the one batch of every candidate move after them
    # (0 rounds: at once), the result is as cheap as the cheapest path of accepted moves.
    monkeypatch.setattr(coordination, "LAZY_ROUNDS", lazy_rounds)
    checker = RectangleChecker(((0.51, 0.0), (0.52, 0.6)))
    result = search(START, GOAL, checker, (1.0, 1.0), grid=10)
    batches = list(checker.edge_calls)
    assert result.blocked_nodes == 0
    assert result.refused_moves > 0
    assert result.waypoints is not None
    assert_clear_monotone_motion(result.waypoints, checker)
    # The lazy search is still a cheapest one: no dearer than the brute-force cheapest grid
    # path over every move the checker accepts.
    s = np.arange(11) / 10
    nodes = configurations_at(START, GOAL, np.stack(np.meshgrid(s, s, indexing="ij"), axis=-1))
    every = moves_between(np.ones((11, 11), dtype=bool))
    m, i, j = np.nonzero(every)
    accepted = np.zeros_like(every)
    accepted[m, i, j] = checker.edges(nodes[i - MOVES[m, 0], j - MOVES[m, 1]], nodes[i, j])
    best = brute_force_cost(accepted, step_costs(np.ones(2), 10))
    assert result.duration <= best + COST_SLACK
    # Five lazy rounds find it here (the paths' moves are checked in batches of 10, 7, 7, 1, 2);
    # with fewer, the last batch checks every candidate move left (about 300).
    all_lazy = max(batches[1:]) <= 2 * 10
    assert all_lazy == (lazy_rounds >= 5)
    if lazy_rounds == 0:  # every move was checked: all the checker's refusals are counted
        assert result.refused_moves == np.count_nonzero(every & ~accepted)
    else:
        assert 0 < result.refused_moves <= np.count_nonzero(every & ~accepted)


class ShortEdgeChecker(RectangleChecker):
    """Every configuration valid, but only edges at most ``longest`` long in the square."""

    def __init__(self, longest: float) -> None:
        super().__init__()
        self.longest = longest

    def edges(self, q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
        self.edge_calls.append(len(q0))
        length = np.linalg.norm(self.parameters(q1) - self.parameters(q0), axis=1)
        valid = length <= self.longest
        self.accepted.update(
            (a.tobytes(), b.tobytes()) for a, b, ok in zip(q0, q1, valid, strict=True) if ok
        )
        return valid


def test_refused_collinear_run_is_cut_into_accepted_edges() -> None:
    # The grid path is the diagonal itself (all its moves are short), but the diagonal as one
    # edge is refused: the result must consist of accepted edges, each at most 0.3 long; greedy
    # from (0, 0) takes the farthest grid node within 0.3 (7 of 32 steps: 7 sqrt(2) / 32 =
    # 0.309 > 0.3, so 6), which needs ceil(32 / 6) = 6 segments.
    checker = ShortEdgeChecker(0.3)
    result = search(START, GOAL, checker, (1.0, 1.0), grid=32)
    assert result.waypoints is not None
    assert_clear_monotone_motion(result.waypoints, checker)
    s = result.waypoints[:, [0, 7]]
    assert np.array_equal(s[:, 0], s[:, 1])
    assert len(s) == 7
    assert result.duration == pytest.approx(1.0, abs=COST_SLACK)


def test_slower_arm_is_not_delayed() -> None:
    # Blocked square around the centre, arm 1 three times slower than arm 2: letting arm 2 run
    # ahead (round the top-left) costs nothing over arm 1's own 3 s.
    checker = RectangleChecker(((0.4, 0.4), (0.6, 0.6)))
    result = search(START, GOAL, checker, (3.0, 1.0), grid=48)
    assert result.waypoints is not None
    assert_clear_monotone_motion(result.waypoints, checker)
    s = result.waypoints[:, [0, 7]]
    middle = s[(s[:, 0] >= 0.4) & (s[:, 0] <= 0.6)]
    assert (middle[:, 1] > 0.6).all()
    assert result.duration == pytest.approx(3.0, abs=COST_SLACK)


def test_no_motion_exists() -> None:
    wall = RectangleChecker(((0.45, 0.0), (0.55, 1.0)))
    result = search(START, GOAL, wall, (1.0, 1.0), grid=16)
    assert result.waypoints is None and result.parameters is None
    assert result.duration == float("inf")
    assert coordinate(START, GOAL, wall, (1.0, 1.0), grid=16) is None
    everything = RectangleChecker(((0.0, 0.0), (1.0, 1.0)))
    result = search(START, GOAL, everything, (1.0, 1.0), grid=8)
    assert result.waypoints is None
    assert result.blocked_nodes == 81


def test_arm_that_does_not_move_has_nothing_to_coordinate() -> None:
    # Arm 2 stays at s2 = 0 (its start is its goal): only the bottom edge of the square exists.
    goal = GOAL.copy()
    goal[7] = 0.0
    on_its_line = RectangleChecker(((0.4, 0.0), (0.6, 0.1)))
    result = search(START, goal, on_its_line, (1.0, 0.0))
    assert result.waypoints is None and result.grid == 0
    off_its_line = RectangleChecker(((0.4, 0.2), (0.6, 1.0)))
    waypoints = coordinate(START, goal, off_its_line, (1.0, 0.0))
    assert waypoints is not None
    assert np.array_equal(waypoints, np.stack([START, goal]))


def test_zero_time_of_a_moving_arm_still_plans() -> None:
    checker = RectangleChecker(((0.4, 0.0), (0.6, 0.7)))
    result = search(START, GOAL, checker, (0.0, 1.0), grid=20)
    assert result.waypoints is not None
    assert_clear_monotone_motion(result.waypoints, checker)


def test_same_request_gives_identical_output() -> None:
    results = [
        search(START, GOAL, RectangleChecker(((0.3, 0.2), (0.5, 0.6))), (1.3, 0.7))
        for _ in range(2)
    ]
    assert results[0].waypoints is not None and results[1].waypoints is not None
    assert results[0].waypoints.tobytes() == results[1].waypoints.tobytes()


def test_configurations_are_exact_at_the_ends() -> None:
    rng = np.random.default_rng(3)
    start, goal = rng.uniform(-2, 2, size=(2, 14))
    q = configurations_at(start, goal, np.array([[0.0, 0.0], [1.0, 1.0], [1.0, 0.0]]))
    assert np.array_equal(q[0], start) and np.array_equal(q[1], goal)
    assert np.array_equal(q[2, :7], goal[:7]) and np.array_equal(q[2, 7:], start[7:])


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        ((np.zeros(13), GOAL, (1.0, 1.0)), r"start must have shape \(14,\)"),
        ((START, np.full(14, np.nan), (1.0, 1.0)), r"goal\[0\] is not finite"),
        ((START, GOAL, (1.0,)), "arm_times must hold 2 durations"),
        ((START, GOAL, (1.0, -1.0)), "arm_times must be finite and >= 0"),
        ((START, GOAL, (1.0, np.inf)), "arm_times must be finite and >= 0"),
    ],
)
def test_bad_arguments_are_refused(arguments: tuple, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        start, goal, arm_times = arguments
        search(start, goal, RectangleChecker(), arm_times)


def test_bad_grid_is_refused() -> None:
    with pytest.raises(ValueError, match="grid must be an integer >= 1, got 0"):
        search(START, GOAL, RectangleChecker(((0.4, 0.0), (0.6, 0.7))), (1.0, 1.0), grid=0)


# --- the real dual-iiwa14 model ------------------------------------------------------------------

CHECKER_SAMPLES = 200
"""Points per edge at which the checker measures the link distance."""
CHECKER_SLACK = 1e-9
"""Model units: rounding allowed between the planner's kinematics and the checker's."""
CROSSING_START = np.array(
    [
        *(1.35, -0.86, -1.71, -1.01, 0.09, 0.23, 1.22),
        *(1.62, -0.25, 1.15, -0.24, -0.46, -0.92, 1.35),
    ]
)
CROSSING_GOAL = np.array(
    [
        *(-0.58, 0.37, 0.06, 1.25, -0.87, 0.13, 1.06),
        *(-1.1, 0.81, 0.21, -1.0, 1.67, -0.22, -0.09),
    ]
)
"""A start and goal (a seeded random draw in the world of link capsules, rounded to 10 mrad)
whose ends keep 0.056 and 0.156 m between the housings and whose straight joint line brings
them into contact: the first arm has to get out of the second one's way before the second
arrives."""


@pytest.fixture(scope="module")
def iiwa() -> RobotModel:
    return preset("dual-iiwa14")


def checker_clearance(model: RobotModel, waypoints: np.ndarray) -> float:
    """Least surface gap (the independent world checker) over the polyline through waypoints
    (K, 14), densely."""
    fractions = np.linspace(0.0, 1.0, CHECKER_SAMPLES)[:, None, None]
    q = (waypoints[:-1] + fractions * (waypoints[1:] - waypoints[:-1])).reshape(-1, 14)
    gaps, slack = world_checker.least_gap(model.to_document(), q)
    return float((gaps - slack).min())


def assert_checker_clear(
    model: RobotModel, start: np.ndarray, goal: np.ndarray, result: Coordination
) -> None:
    """Ends exact, monotone, on the arms' lines, in limits, every edge clear by the checker."""
    waypoints = result.waypoints
    assert waypoints is not None and result.parameters is not None
    assert np.array_equal(waypoints[0], start) and np.array_equal(waypoints[-1], goal)
    assert (np.diff(result.parameters, axis=0) >= 0).all()
    assert np.array_equal(waypoints, configurations_at(start, goal, result.parameters))
    limits = model.position_limits
    assert ((waypoints >= limits[:, 0]) & (waypoints <= limits[:, 1])).all()
    for a, b in itertools.pairwise(waypoints):
        pair = np.stack([a, b])
        assert checker_clearance(model, pair) >= model.safety_distance - CHECKER_SLACK


def durations_of(model: RobotModel, start: np.ndarray, goal: np.ndarray) -> np.ndarray:
    return straight_line_durations(start, goal, model.velocity_limits, model.acceleration_limits)


def test_real_model_coordination_clears_a_colliding_straight_line(iiwa: RobotModel) -> None:
    start, goal = CROSSING_START, CROSSING_GOAL
    assert checker_clearance(iiwa, np.stack([start, goal])) < iiwa.safety_distance
    validity = Validity(iiwa, iiwa.safety_distance)
    assert not validity.edges(start[None], goal[None])[0]
    result = search(start, goal, validity, durations_of(iiwa, start, goal))
    assert result.waypoints is not None
    assert 3 <= len(result.waypoints) <= 6
    assert_checker_clear(iiwa, start, goal, result)
    # The first arm goes ahead: somewhere its share of the way exceeds the second arm's.
    assert (result.parameters[:, 0] > result.parameters[:, 1]).any()
    again = search(start, goal, validity, durations_of(iiwa, start, goal))
    assert again.waypoints is not None
    assert again.waypoints.tobytes() == result.waypoints.tobytes()


def test_real_model_seeded_draw_every_result_is_clear(iiwa: RobotModel) -> None:
    # Every coordinated motion over a seeded draw is clear by the checker; the draw contains
    # straight lines the checker sees collide, and coordination clears some of them.
    validity = Validity(iiwa, iiwa.safety_distance)
    colliding = cleared = 0
    # Drawn where the axes keep 0.14 m; those whose ends are clear in the world of capsules.
    for scenario in random_scenarios(version_1_document("dual-iiwa14"), 150, 0):
        start, goal = scenario.start, scenario.goal
        if not validity.configurations(np.stack([start, goal])).all():
            continue
        result = search(start, goal, validity, durations_of(iiwa, start, goal))
        straight_clear = checker_clearance(iiwa, np.stack([start, goal])) >= iiwa.safety_distance
        colliding += not straight_clear
        if validity.edges(start[None], goal[None])[0]:
            assert result.waypoints is not None and len(result.waypoints) == 2
        if result.waypoints is None:
            assert not straight_clear
            continue
        assert_checker_clear(iiwa, start, goal, result)
        cleared += not straight_clear
    assert colliding >= 10  # 13 of the 70 with clear ends when written
    assert cleared >= 5  # 6 when written


HAND_SLACK = 1e-9
"""rad: rounding allowed on the checker's hand-forearm angle against the model's limit."""


def test_paper_model_results_keep_distance_and_hand_limit() -> None:
    # The paper model limits the hand-forearm angle to 90 deg on both arms. Every coordinated
    # motion over a seeded crossing draw keeps it and the safety distance by the checker, densely;
    # the draw's straight lines all collide, and coordination clears some of them.
    paper = preset("paper")
    document = paper.to_document()
    validity = Validity(paper, paper.safety_distance)
    solved = 0
    # The crossing family of the axis distance r_t = 10 (the paper's), where both ends are
    # clear in the world (the torso and head included).
    for scenario in crossing_scenarios(version_1_document("paper"), 10, 0):
        start, goal = scenario.start, scenario.goal
        if not validity.configurations(np.stack([start, goal])).all():
            continue
        assert checker_clearance(paper, np.stack([start, goal])) < paper.safety_distance
        result = search(start, goal, validity, durations_of(paper, start, goal))
        if result.waypoints is None:
            continue
        solved += 1
        assert_checker_clear(paper, start, goal, result)
        fractions = np.linspace(0.0, 1.0, CHECKER_SAMPLES)[:, None, None]
        w = result.waypoints
        q = (w[:-1] + fractions * (w[1:] - w[:-1])).reshape(-1, 14)
        for i, arm in enumerate(document["arms"]):
            limit = checker.hand_forearm_limit(arm)
            assert limit == pytest.approx(np.pi / 2)
            angle = checker.hand_forearm_angle(arm, q[:, 7 * i : 7 * i + 7])
            assert angle.min() >= limit - HAND_SLACK
    assert solved >= 3  # 5 of these 10 when written
