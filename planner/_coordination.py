"""The coordination diagram: each arm keeps its own straight joint line, only the timing changes.

Arm i moves on the straight joint-space line from its start to its goal,
``q_i(s_i) = (1 - s_i) start_i + s_i goal_i`` with ``s_i`` in [0, 1] (exact at both ends). The
pair's configuration is a point of the unit square of path parameters ``(s1, s2)``; a motion in
which neither arm goes back is a monotone path from (0, 0) to (1, 1). Since ``q`` is affine in
``(s1, s2)``, a straight segment in the square is a straight edge in joint space, so the
checker's ``edges`` certifies segments of the square directly.

The search:

1. If the square's diagonal (both arms straight and synchronised) is valid, it is the answer.
2. Grid: :data:`GRID` intervals per axis. A node is free if its configuration is valid (one batch
   of ``configurations``); a move between neighbouring free nodes (+s1, +s2 or both) is allowed if
   its joint-space edge is valid.
3. Cheapest monotone path by dynamic programming over the grid's anti-diagonals, a move costing
   the time it takes with both arms moving concurrently, ``max(ds1 * T1, ds2 * T2)`` (``T_i``:
   arm i's own straight-line duration). Ties go to the diagonal move, then to the move of arm 1,
   then to the move of arm 2. Edges are checked lazily: the cheapest path over the moves between
   free nodes not known to be invalid is the answer once its own moves are valid (each round one
   ``edges`` batch of at most ``2 GRID`` edges; invalid moves are dropped and the path found
   again). After :data:`LAZY_ROUNDS` rounds every move still unchecked between free nodes that
   lie on some monotone path of free nodes from corner to corner is checked in one batch. Either
   way the result is a cheapest path of valid moves.
4. Simplification: greedy shortcuts over the path's corners (its ends and the nodes where its
   direction changes, so collinear nodes are dropped): from each kept node, the farthest later
   corner reachable by one valid straight edge of the square (farthest first, in batches that
   double in size; see :func:`shortcut_grid_path`). A shortcut never costs more than the moves it
   replaces (the cost of a segment is a norm of ``(ds1, ds2)``, hence subadditive).

An arm that does not move has no timing to coordinate: then the diagonal is the only motion.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from ._layout import ARMS, JOINT_COUNT, JOINTS_PER_ARM
from ._line_profile import bang_bang_duration
from ._validity_checker import ValidityChecker

GRID = 48
"""Intervals per axis of the grid over the square of path parameters (s1, s2)."""
FIRST_SHORTCUT_BATCH = 1
"""Shortcut candidates checked in the first batch from a kept node (then 2x more each batch)."""
LAZY_ROUNDS = 8
"""Rounds of lazy edge checking (cheapest path, check its moves, drop the invalid ones) before
every remaining candidate move is checked in one batch."""
MOVES = np.array([[1, 1], [1, 0], [0, 1]])
"""Shape (3, 2): the grid steps (di, dj) of the three move kinds, in tie-break order: both arms
(diagonal), arm 1 alone (+s1), arm 2 alone (+s2)."""


@dataclass(frozen=True, eq=False)
class Coordination:
    """The outcome of a search over the coordination diagram.

    Attributes:
        waypoints: shape (K, 14), rad: the motion's corners, first exactly the start and last
            exactly the goal; ``None`` when no monotone path exists on the grid.
        parameters: shape (K, 2): the waypoints' path parameters (s1, s2) in [0, 1], or ``None``.
        grid: intervals per axis of the grid searched, 0 when none was needed or possible (the
            diagonal is valid, or an arm does not move).
        blocked_nodes: grid nodes whose configuration is invalid (of ``(grid + 1) ** 2``).
        refused_moves: moves between free nodes found invalid (only checked moves count: the
            lazy search checks few besides the path's).
        checked_edges: edges given to the checker, shortcuts included.
        duration: s, ``sum max(ds1 * T1, ds2 * T2)`` over the path's segments (concurrent motion
            of the two arms at their own straight-line speeds), ``inf`` without a path.
    """

    waypoints: np.ndarray | None
    parameters: np.ndarray | None
    grid: int
    blocked_nodes: int
    refused_moves: int
    checked_edges: int
    duration: float


def coordinate(
    start: np.ndarray,
    goal: np.ndarray,
    validity: ValidityChecker,
    arm_times: tuple[float, float] | np.ndarray,
    grid: int = GRID,
) -> np.ndarray | None:
    """Joint waypoints (K, 14), rad, of a coordinated motion, or ``None``; see :func:`search`."""
    return search(start, goal, validity, arm_times, grid).waypoints


def search(
    start: np.ndarray,
    goal: np.ndarray,
    validity: ValidityChecker,
    arm_times: tuple[float, float] | np.ndarray,
    grid: int = GRID,
) -> Coordination:
    """Coordinate the timing of both arms on their straight joint lines.

    Args:
        start, goal: shape (14,), rad, both arms.
        validity: the checker of configurations and straight edges.
        arm_times: shape (2,), s: each arm's own straight-line duration, finite and >= 0.
        grid: intervals per axis of the grid, >= 1.

    Returns:
        The :class:`Coordination`; its ``waypoints`` are ``[start, goal]`` when the diagonal is
        valid.

    Raises:
        ValueError: on a wrong shape, a non-finite joint or time, a negative time, grid < 1.
    """
    start = _joints("start", start)
    goal = _joints("goal", goal)
    times = _arm_times(arm_times)
    if not isinstance(grid, int) or grid < 1:
        raise ValueError(f"grid must be an integer >= 1, got {grid!r}")
    corners = np.array([[0.0, 0.0], [1.0, 1.0]])
    if bool(validity.edges(start[None], goal[None])[0]):
        return Coordination(
            waypoints=np.stack([start, goal]),
            parameters=corners,
            grid=0,
            blocked_nodes=0,
            refused_moves=0,
            checked_edges=1,
            duration=segment_duration(corners, times),
        )
    if any(np.array_equal(start[arm], goal[arm]) for arm in ARMS):
        return Coordination(
            waypoints=None,
            parameters=None,
            grid=0,
            blocked_nodes=0,
            refused_moves=0,
            checked_edges=1,
            duration=math.inf,
        )
    nodes, free = _grid_nodes(start, goal, validity, grid)
    blocked = int(free.size - np.count_nonzero(free))
    path, refused, checked = _cheapest_valid_path(nodes, free, validity, step_costs(times, grid))
    if path is None:
        return Coordination(
            waypoints=None,
            parameters=None,
            grid=grid,
            blocked_nodes=blocked,
            refused_moves=refused,
            checked_edges=1 + checked,
            duration=math.inf,
        )
    points = path / grid
    kept, shortcut_checks = shortcut_grid_path(points, corner_indices(path), start, goal, validity)
    parameters = points[kept]
    return Coordination(
        waypoints=configurations_at(start, goal, parameters),
        parameters=parameters,
        grid=grid,
        blocked_nodes=blocked,
        refused_moves=refused,
        checked_edges=1 + checked + shortcut_checks,
        duration=segment_duration(parameters, times),
    )


def _grid_nodes(
    start: np.ndarray, goal: np.ndarray, validity: ValidityChecker, grid: int
) -> tuple[np.ndarray, np.ndarray]:
    """The grid's configurations (n, n, 14), rad, and which are free (n, n) bool, one batch."""
    s = np.arange(grid + 1) / grid
    nodes = configurations_at(start, goal, np.stack(np.meshgrid(s, s, indexing="ij"), axis=-1))
    free = np.asarray(validity.configurations(nodes.reshape(-1, JOINT_COUNT)), dtype=bool)
    return nodes, free.reshape(grid + 1, grid + 1)


def _cheapest_valid_path(
    nodes: np.ndarray, free: np.ndarray, validity: ValidityChecker, costs: np.ndarray
) -> tuple[np.ndarray | None, int, int]:
    """The cheapest monotone path (K, 2) int of valid moves between free nodes, or ``None``; the
    number of moves found invalid, and of edges checked.

    Lazily: the cheapest path over the moves not known to be invalid is the answer once its own
    moves are all valid (each round checks its unchecked moves in one batch and drops the invalid
    ones). After :data:`LAZY_ROUNDS` rounds, every move still unchecked between useful nodes is
    checked in one batch and the path found once more over the valid ones.
    """
    allowed = moves_between(free)
    valid = np.zeros_like(allowed)
    refused = 0
    checked = 0
    for _ in range(LAZY_ROUNDS):
        path = monotone_path(allowed, costs)
        if path is None:
            return None, refused, checked
        unchecked = path_moves(path, len(free)) & ~valid
        accepted, count = _check_moves(nodes, unchecked, validity)
        checked += count
        if np.array_equal(accepted, unchecked):
            return path, refused, checked
        valid |= accepted
        allowed &= ~(unchecked & ~accepted)
        refused += int(np.count_nonzero(unchecked & ~accepted))
    unchecked = moves_between(useful_nodes(free)) & allowed & ~valid
    accepted, count = _check_moves(nodes, unchecked, validity)
    refused += int(np.count_nonzero(unchecked & ~accepted))
    allowed &= valid | accepted
    return monotone_path(allowed, costs), refused, checked + count


def straight_line_durations(
    start: np.ndarray,
    goal: np.ndarray,
    velocity_limits: np.ndarray,
    acceleration_limits: np.ndarray,
) -> np.ndarray:
    """Shape (2,), s: each arm's least rest-to-rest time along its own straight joint line.

    On the line ``start_i + u (goal_i - start_i)`` the path speed is bounded by
    ``V = min_j v_j / |dq_j|`` and the path acceleration by ``A = min_j a_j / |dq_j|`` (joints
    j of the arm, ``dq = goal - start``); the least time over ``u`` in [0, 1] is the trapezoid's
    ``1 / V + V / A`` when ``V^2 / A <= 1``, else the triangle's ``2 / sqrt(A)``. An arm that does
    not move takes 0 s. A jerk-limited or smoothed time law takes a little longer; the search
    only compares the two arms' times.

    Args:
        start, goal: shape (14,), rad.
        velocity_limits, acceleration_limits: shape (14,), rad/s and rad/s^2, positive.
    """
    delta = np.asarray(goal, dtype=float) - np.asarray(start, dtype=float)
    return np.array(
        [
            bang_bang_duration(delta[arm], velocity_limits[arm], acceleration_limits[arm])
            for arm in ARMS
        ]
    )


def configurations_at(start: np.ndarray, goal: np.ndarray, parameters: np.ndarray) -> np.ndarray:
    """Configurations (..., 14), rad, at path parameters (..., 2) of the square.

    ``(1 - s) start + s goal`` per arm: exactly the start at s = 0 and the goal at s = 1.
    """
    s = np.repeat(parameters, JOINTS_PER_ARM, axis=-1)
    return (1.0 - s) * start + s * goal


def step_costs(arm_times: np.ndarray, grid: int) -> np.ndarray:
    """Shape (3,), s: duration of one grid move of each kind of :data:`MOVES`."""
    return (MOVES * arm_times).max(axis=1) / grid


def segment_duration(parameters: np.ndarray, arm_times: np.ndarray) -> float:
    """Duration, s, of the polyline through parameters (K, 2), ``sum max(ds1 T1, ds2 T2)``."""
    steps = np.abs(np.diff(parameters, axis=0)) * arm_times
    return float(steps.max(axis=1).sum()) if len(steps) else 0.0


def moves_between(free: np.ndarray) -> np.ndarray:
    """Moves whose two end nodes are free.

    Args:
        free: shape (n, n) bool, ``free[i, j]`` for the node (s1, s2) = (i, j) / (n - 1).

    Returns:
        Shape (3, n, n) bool: ``[m, i, j]`` for the move of kind m (:data:`MOVES`) that arrives
        at node (i, j), i.e. comes from node (i, j) - MOVES[m].
    """
    moves = np.zeros((len(MOVES), *free.shape), dtype=bool)
    for m, (di, dj) in enumerate(MOVES):
        moves[m, di:, dj:] = free[di:, dj:] & free[: free.shape[0] - di, : free.shape[1] - dj]
    return moves


def reachable(moves: np.ndarray) -> np.ndarray:
    """Nodes (n, n) bool that some monotone path of allowed moves (3, n, n) reaches from (0, 0)."""
    return np.isfinite(least_costs(moves, np.zeros(len(MOVES))))


def useful_nodes(free: np.ndarray) -> np.ndarray:
    """Free nodes (n, n) bool on some monotone path of free nodes from (0, 0) to (n - 1, n - 1).

    Only moves between such nodes can be part of a motion, so only theirs are checked. The
    backward sweep is the forward one on the square turned by half a turn.
    """
    forward = reachable(moves_between(free))
    backward = reachable(moves_between(free[::-1, ::-1]))[::-1, ::-1]
    return forward & backward


def _check_moves(
    nodes: np.ndarray, candidates: np.ndarray, validity: ValidityChecker
) -> tuple[np.ndarray, int]:
    """The candidate moves (3, n, n) whose edges are valid, one batch; and how many were checked.

    ``nodes`` is shape (n, n, 14), rad.
    """
    m, i, j = np.nonzero(candidates)
    allowed = np.zeros_like(candidates)
    if m.size:
        q1 = nodes[i, j]
        q0 = nodes[i - MOVES[m, 0], j - MOVES[m, 1]]
        allowed[m, i, j] = np.asarray(validity.edges(q0, q1), dtype=bool)
    return allowed, int(m.size)


@functools.lru_cache(maxsize=4)
def _anti_diagonals(n: int) -> tuple[tuple[np.ndarray, np.ndarray, np.ndarray], ...]:
    """Index arrays of the anti-diagonals i + j = k, k = 1 .. 2n - 2, of an (n, n) grid.

    Each entry: the nodes' flat indices into an (n, n) array, into the padded (n + 1, n + 1)
    array of :func:`least_costs` (node (i, j) at [i + 1, j + 1], a border of unreachable
    entries), and their three predecessors' padded indices (3, L), in :data:`MOVES` order.
    """
    width = n + 1
    out = []
    for k in range(1, 2 * n - 1):
        i = np.arange(max(0, k - n + 1), min(k, n - 1) + 1)
        j = k - i
        padded = (i + 1) * width + (j + 1)
        before = np.stack([padded - (di * width + dj) for di, dj in MOVES.tolist()])
        out.append((i * n + j, padded, before))
    return tuple(out)


def least_costs(allowed: np.ndarray, costs: np.ndarray) -> np.ndarray:
    """Least cost (n, n) of a monotone path of allowed moves from node (0, 0) to each node.

    Dynamic programming over the anti-diagonals i + j = k (each depends only on the two before
    it), vectorised along each; ``inf`` where no path arrives.

    Args:
        allowed: shape (3, n, n) bool, as returned by :func:`moves_between`.
        costs: shape (3,), cost of one move of each kind (:func:`step_costs`), finite, >= 0.
    """
    n = allowed.shape[1]
    arrival = np.where(allowed, costs[:, None, None], np.inf).reshape(len(MOVES), -1)
    total = np.full((n + 1) * (n + 1), np.inf)
    total[n + 2] = 0.0  # node (0, 0)
    for node, padded, before in _anti_diagonals(n):
        best = total[before[0]] + arrival[0, node]
        np.minimum(best, total[before[1]] + arrival[1, node], out=best)
        np.minimum(best, total[before[2]] + arrival[2, node], out=best)
        total[padded] = best
    return total.reshape(n + 1, n + 1)[1:, 1:]


def monotone_path(allowed: np.ndarray, costs: np.ndarray) -> np.ndarray | None:
    """The cheapest monotone path from node (0, 0) to node (n - 1, n - 1).

    :func:`least_costs`, then back from the last node: of the moves whose predecessor's cost
    plus the move's equals the node's cost, the earliest kind of :data:`MOVES` is taken
    (diagonal, then arm 1 alone, then arm 2 alone), so ties are broken the same way every time.

    Args:
        allowed: shape (3, n, n) bool, as returned by :func:`moves_between`.
        costs: shape (3,), cost of one move of each kind (:func:`step_costs`), finite, >= 0.

    Returns:
        Shape (K, 2) int, the nodes (i, j) of the path from (0, 0) to (n - 1, n - 1), or ``None``
        when the last node cannot be reached.
    """
    n = allowed.shape[1]
    total = least_costs(allowed, costs)
    if not np.isfinite(total[n - 1, n - 1]):
        return None
    path = [(n - 1, n - 1)]
    while path[-1] != (0, 0):
        i, j = path[-1]
        for m, (di, dj) in enumerate(MOVES.tolist()):
            came_from = (i - di, j - dj)
            if min(came_from) < 0 or not allowed[m, i, j]:
                continue
            if total[came_from] + costs[m] == total[i, j]:
                path.append(came_from)
                break
    return np.array(path[::-1])


def path_moves(path: np.ndarray, n: int) -> np.ndarray:
    """The moves (3, n, n) bool, as in :func:`moves_between`, of a monotone path (K, 2) int."""
    steps = np.diff(path, axis=0)
    kinds = (1 - steps[:, 1]) + 2 * (1 - steps[:, 0])  # (1, 1) -> 0, (1, 0) -> 1, (0, 1) -> 2
    moves = np.zeros((len(MOVES), n, n), dtype=bool)
    moves[kinds, path[1:, 0], path[1:, 1]] = True
    return moves


def corner_indices(path: np.ndarray) -> np.ndarray:
    """Indices (L,) int of a path's (K, 2) ends and of the nodes where its direction changes."""
    if len(path) < 3:
        return np.arange(len(path))
    steps = np.diff(path, axis=0)
    turns = np.flatnonzero(np.any(steps[1:] != steps[:-1], axis=1)) + 1
    return np.concatenate([[0], turns, [len(path) - 1]])


def shortcut_grid_path(
    points: np.ndarray,
    corners: np.ndarray,
    start: np.ndarray,
    goal: np.ndarray,
    validity: ValidityChecker,
) -> tuple[np.ndarray, int]:
    """Greedy shortcuts of a monotone grid path in the square.

    From each kept point the next one kept is the farthest later corner that one valid straight
    edge reaches (later corners checked farthest first, in growing batches); failing that, the
    farthest point before the next corner that one does (the next point always does, the path's
    moves being valid). So every segment of the result is an edge the checker accepted, or one of
    the path's own moves. The edge from the first point to the last is not tried: it is the
    square's diagonal, which :func:`search` tries first.

    Args:
        points: shape (K, 2), path parameters of the path's nodes, consecutive ones joined by
            valid moves.
        corners: shape (L,) int, increasing indices into ``points`` of the path's ends and turns
            (:func:`corner_indices`).
        start, goal: shape (14,), rad.
        validity: the checker.

    Returns:
        Indices (M,) int into ``points`` of the kept points, first 0 and last K - 1; and the
        number of edges checked.
    """
    q = configurations_at(start, goal, points)
    kept = [0]
    checked = 0
    last = len(points) - 1
    while kept[-1] < last:
        here = kept[-1]
        later_corners = corners[corners > here][::-1]  # farthest first
        if here == 0 and last > 1:
            later_corners = later_corners[1:]  # the whole diagonal, refused before the search
        reach, count = _farthest_valid(q, here, later_corners, validity)
        checked += count
        if reach is None:
            next_corner = int(corners[corners > here][0])
            before_corner = np.arange(next_corner - 1, here + 1, -1)
            reach, count = _farthest_valid(q, here, before_corner, validity)
            checked += count
        kept.append(here + 1 if reach is None else reach)
    return np.array(kept), checked


def _farthest_valid(
    q: np.ndarray, here: int, candidates: np.ndarray, validity: ValidityChecker
) -> tuple[int | None, int]:
    """The first of ``candidates`` (indices into q (K, 14), farthest first) that one valid edge
    from ``q[here]`` reaches, or ``None``; and the number of edges checked.

    Checked in batches of :data:`FIRST_SHORTCUT_BATCH`, then twice as many each time, stopping
    at the first batch with a valid edge: the answer is the same as with one batch of all, but
    the nearer candidates, valid and costly to certify when they skim an obstacle, are mostly
    left unchecked.
    """
    checked = 0
    size = FIRST_SHORTCUT_BATCH
    while checked < candidates.size:
        batch = candidates[checked : checked + size]
        ok = np.asarray(validity.edges(np.repeat(q[here][None], batch.size, 0), q[batch]))
        checked += batch.size
        if ok.any():
            return int(batch[int(np.argmax(ok))]), checked
        size *= 2
    return None, checked


def _joints(name: str, values: np.ndarray) -> np.ndarray:
    q = np.asarray(values, dtype=float)
    if q.shape != (JOINT_COUNT,):
        raise ValueError(f"{name} must have shape ({JOINT_COUNT},) (rad), got {list(q.shape)}")
    if not np.all(np.isfinite(q)):
        raise ValueError(f"{name}[{int(np.flatnonzero(~np.isfinite(q))[0])}] is not finite")
    return q


def _arm_times(values: tuple[float, float] | np.ndarray) -> np.ndarray:
    times = np.asarray(values, dtype=float)
    if times.shape != (2,):
        raise ValueError(f"arm_times must hold 2 durations (s), got shape {list(times.shape)}")
    if not np.all(np.isfinite(times) & (times >= 0.0)):
        raise ValueError(f"arm_times must be finite and >= 0 (s), got {times.tolist()}")
    return times


__all__ = [
    "GRID",
    "MOVES",
    "Coordination",
    "ValidityChecker",
    "configurations_at",
    "coordinate",
    "corner_indices",
    "least_costs",
    "monotone_path",
    "moves_between",
    "path_moves",
    "reachable",
    "search",
    "segment_duration",
    "shortcut_grid_path",
    "step_costs",
    "straight_line_durations",
    "useful_nodes",
]
