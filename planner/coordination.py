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
   its joint-space edge is valid (one batch of ``edges`` for every candidate move).
3. Cheapest monotone path by dynamic programming over the grid's anti-diagonals, a move costing
   the time it takes with both arms moving concurrently, ``max(ds1 * T1, ds2 * T2)`` (``T_i``:
   arm i's own straight-line duration). Ties go to the diagonal move, then to the move of arm 1,
   then to the move of arm 2.
4. Simplification: collinear nodes dropped, then greedy shortcuts: from each kept vertex, the
   farthest later vertex reachable by one valid straight edge of the square (one ``edges`` batch
   per kept vertex). A shortcut never costs more than the moves it replaces (the cost of a
   segment is a norm of ``(ds1, ds2)``, hence subadditive).

An arm that does not move has no timing to coordinate: then the diagonal is the only motion.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np

GRID = 48
"""Intervals per axis of the grid over the square of path parameters (s1, s2)."""
JOINTS_PER_ARM = 7
JOINT_COUNT = 2 * JOINTS_PER_ARM
MOVES = np.array([[1, 1], [1, 0], [0, 1]])
"""Shape (3, 2): the grid steps (di, dj) of the three move kinds, in tie-break order: both arms
(diagonal), arm 1 alone (+s1), arm 2 alone (+s2)."""


class ValidityChecker(Protocol):
    """What the search needs of a validity checker (batched, joint positions in rad)."""

    def configurations(self, q: np.ndarray) -> np.ndarray:
        """Shape (N, 14) -> bool (N,): whether each configuration is valid."""
        ...

    def edges(self, q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
        """Shapes (M, 14), (M, 14) -> bool (M,): whether each straight edge is valid throughout."""
        ...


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
        refused_moves: moves between free neighbouring nodes whose edge is invalid.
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
            np.stack([start, goal]), corners, 0, 0, 0, 1, segment_duration(corners, times)
        )
    if any(np.array_equal(start[arm], goal[arm]) for arm in _ARMS):
        return Coordination(None, None, 0, 0, 0, 1, math.inf)
    s = np.arange(grid + 1) / grid
    nodes = configurations_at(start, goal, np.stack(np.meshgrid(s, s, indexing="ij"), axis=-1))
    free = np.asarray(validity.configurations(nodes.reshape(-1, JOINT_COUNT)), dtype=bool)
    free = free.reshape(grid + 1, grid + 1)
    candidates = moves_between(free)
    allowed, checked = _check_moves(nodes, candidates, validity)
    base = Coordination(
        None,
        None,
        grid,
        int(free.size - np.count_nonzero(free)),
        int(np.count_nonzero(candidates & ~allowed)),
        1 + checked,
        math.inf,
    )
    path = monotone_path(allowed, step_costs(times, grid))
    if path is None:
        return base
    vertices = corner_nodes(path) / grid
    kept, shortcut_checks = shortcut(vertices, start, goal, validity)
    parameters = vertices[kept]
    return Coordination(
        configurations_at(start, goal, parameters),
        parameters,
        grid,
        base.blocked_nodes,
        base.refused_moves,
        base.checked_edges + shortcut_checks,
        segment_duration(parameters, times),
    )


_ARMS = (slice(0, JOINTS_PER_ARM), slice(JOINTS_PER_ARM, JOINT_COUNT))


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


def monotone_path(allowed: np.ndarray, costs: np.ndarray) -> np.ndarray | None:
    """The cheapest monotone path from node (0, 0) to node (n - 1, n - 1).

    Dynamic programming over the anti-diagonals i + j = k (each depends only on the two before
    it), vectorised along each. Among equally cheap arrivals the earlier kind of :data:`MOVES`
    wins (diagonal, then arm 1 alone, then arm 2 alone).

    Args:
        allowed: shape (3, n, n) bool, as returned by :func:`moves_between`.
        costs: shape (3,), cost of one move of each kind (:func:`step_costs`), >= 0.

    Returns:
        Shape (K, 2) int, the nodes (i, j) of the path from (0, 0) to (n - 1, n - 1), or ``None``
        when the last node cannot be reached.
    """
    n = allowed.shape[1]
    cost = np.full((n + 1, n + 1), np.inf)  # cost[i + 1, j + 1] belongs to node (i, j)
    cost[1, 1] = 0.0
    arrival = np.full((n, n), -1, dtype=np.int8)
    for k in range(1, 2 * n - 1):
        i = np.arange(max(0, k - n + 1), min(k, n - 1) + 1)
        j = k - i
        # Padded predecessors: diagonal (i - 1, j - 1), arm 1 (i - 1, j), arm 2 (i, j - 1).
        options = np.stack([cost[i, j], cost[i, j + 1], cost[i + 1, j]]) + costs[:, None]
        options[~allowed[:, i, j]] = np.inf
        kind = options.argmin(axis=0)
        best = options[kind, np.arange(i.size)]
        cost[i + 1, j + 1] = best
        arrival[i, j] = np.where(np.isfinite(best), kind, -1)
    if arrival[n - 1, n - 1] < 0 and n > 1:
        return None
    path = [(n - 1, n - 1)]
    while path[-1] != (0, 0):
        i, j = path[-1]
        di, dj = MOVES[arrival[i, j]]
        path.append((i - int(di), j - int(dj)))
    return np.array(path[::-1])


def corner_nodes(path: np.ndarray) -> np.ndarray:
    """The path's ends and the nodes where its direction changes: shape (L, 2) of (K, 2)."""
    if len(path) < 3:
        return path
    steps = np.diff(path, axis=0)
    turns = np.flatnonzero(np.any(steps[1:] != steps[:-1], axis=1)) + 1
    return path[np.concatenate([[0], turns, [len(path) - 1]])]


def shortcut(
    vertices: np.ndarray, start: np.ndarray, goal: np.ndarray, validity: ValidityChecker
) -> tuple[np.ndarray, int]:
    """Greedy shortcuts of a valid monotone polyline in the square.

    From each kept vertex the farthest later vertex that one valid straight edge reaches is kept
    next (all later vertices checked in one batch; the next vertex is reachable, the polyline
    being valid).

    Args:
        vertices: shape (L, 2), path parameters of the polyline's vertices, monotone.
        start, goal: shape (14,), rad.
        validity: the checker.

    Returns:
        Indices (M,) int of the kept vertices, first 0 and last L - 1; and the number of edges
        checked.
    """
    q = configurations_at(start, goal, vertices)
    kept = [0]
    checked = 0
    while kept[-1] < len(vertices) - 1:
        here = kept[-1]
        later = np.arange(len(vertices) - 1, here + 1, -1)  # farthest first, next one excluded
        reach = here + 1
        if later.size:
            ok = np.asarray(validity.edges(np.repeat(q[here][None], later.size, 0), q[later]))
            checked += int(later.size)
            if ok.any():
                reach = int(later[int(np.argmax(ok))])
        kept.append(reach)
    return np.array(kept), checked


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
    "corner_nodes",
    "monotone_path",
    "moves_between",
    "search",
    "segment_duration",
    "shortcut",
    "step_costs",
]
