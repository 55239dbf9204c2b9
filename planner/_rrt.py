"""Sampling-based fallback: RRT-Connect in the joint space, then path shortcutting.

Used when no analytical candidate verifies. Both functions work in any joint space dimension D
(14 for the robot) and take the motion validity as an :class:`EdgeChecker`: an object whose
``edges(q0, q1)`` says, for a batch of straight joint-space edges at once, whether each is valid
everywhere (``planner._validity.Validity`` is one). Every validity question of the search is asked
in batches: a whole straight chain of steps, a set of candidate shortcuts.

Determinism: all randomness comes from ``np.random.default_rng(seed)``; the wall clock only
decides when :func:`connect` gives up, never what it samples, so a path it returns for a seed is
always the same bits.

Cost. The motion is executed rest to rest on every straight piece under velocity and
acceleration limits (the shared time law stops at every waypoint), so the cost that
:func:`shortcut` minimises is :func:`path_time`: the sum over pieces of the least rest-to-rest
time of the slowest joint. It is subadditive (the piece a -> c never takes longer than a -> b ->
c), so replacing part of a path by a straight piece never makes it slower. The tree search
measures distance in the joint metric weighted by the inverse velocity limits (a joint twice as
fast counts half), scaled so that the slowest joint's weight is 1: :data:`STEP` is in rad of the
slowest joint.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from ._errors import INVALID_INPUT, PlanningError
from ._validity_checker import EdgeChecker

STEP = 0.5
"""Largest weighted length of one tree edge (rad of the slowest joint, see the module
docstring): the resolution at which the trees grow."""
EXTEND_STEPS = 4
"""Steps the growing tree takes towards a sample in one batched extension (classic RRT-Connect
takes 1); the other tree then connects greedily, with no step limit."""
STUCK_ROOT_FAILURES = 8
"""Extensions refused in a row from a tree's root after which the root counts as stuck."""
ESCAPE_DIRECTIONS = 8
"""Random directions an escape from a stuck root tries (see :func:`_escape`)."""
ESCAPE_SHARES = (1.0, 1 / 4, 1 / 16, 1 / 64)
"""Lengths an escape tries in each direction, as shares of a step, longest first: a
configuration barely clear of the other arm can only be left by edges short enough to certify
(the certified bound grows with the edge's length)."""
CONNECT_CHUNK = 8
"""Steps of a greedy connection checked in one validity call; the next chunk is checked only
when the whole chunk is valid."""
GOAL_BIAS = 0.05
"""Share of iterations whose sample is the other tree's root instead of a uniform draw."""
MAX_ITERATIONS = 20_000
"""Iterations (sample, extend, connect) before :func:`connect` gives up, whatever the budget."""
MAX_NODES = 50_000
"""Capacity of each tree (nodes); a full tree ends the search."""
INITIAL_ROWS = 256
"""Nodes a tree has room for before its arrays first grow (most searches end below it)."""

SHORTCUT_ROUNDS = 10
"""Rounds of random shortcuts (one validity call each) after the greedy pass."""
SHORTCUT_BATCH = 24
"""Candidate shortcuts drawn per round."""
SHORTCUT_CHECKS = 12
"""Candidates of a round that save most time, checked (long candidates near the other arm are
the expensive ones to certify)."""
SHORTCUT_STALL_ROUNDS = 3
"""Consecutive rounds without an improvement after which shortcutting stops early."""
VERTEX_SHARE = 0.5
"""Probability that an end of a candidate shortcut is a path vertex rather than a random point
of a piece (see :func:`_candidates`)."""
MIN_GAIN = 1e-9
"""Least time saved (s) for a shortcut to count as an improvement (rounding of the cost)."""
COLLINEAR_TOLERANCE = 1e-12
"""Largest distance (rad, Euclidean) of a vertex from the straight piece joining the last kept
vertex and the next one for it to be dropped as collinear: rounding of the steps' arithmetic."""


# --- cost ---------------------------------------------------------------------------------------


def piece_times(
    q0: np.ndarray, q1: np.ndarray, velocity: np.ndarray, acceleration: np.ndarray
) -> np.ndarray:
    """Least rest-to-rest time (s) of straight pieces q0 -> q1, each (M, D) rad, under velocity
    (D,) rad/s and acceleration (D,) rad/s^2 limits: the slowest joint's bang-bang (or
    bang-coast-bang) time. Shape (M,)."""
    distance = np.abs(np.asarray(q1, dtype=float) - np.asarray(q0, dtype=float))
    cruise = distance * acceleration >= velocity**2
    joint_time = np.where(
        cruise,
        distance / velocity + velocity / acceleration,
        2.0 * np.sqrt(distance / acceleration),
    )
    return joint_time.max(axis=-1)


def path_time(waypoints: np.ndarray, velocity: np.ndarray, acceleration: np.ndarray) -> float:
    """Least time (s) to follow waypoints (K, D) rad rest to rest on every piece: the sum of
    :func:`piece_times`; 0 for a single waypoint."""
    waypoints = np.asarray(waypoints, dtype=float)
    return float(piece_times(waypoints[:-1], waypoints[1:], velocity, acceleration).sum())


# --- RRT-Connect --------------------------------------------------------------------------------


@dataclass
class _Tree:
    """A search tree: ``nodes`` (rows, D) rad of which ``count`` are used, ``parents`` (rows,)
    index of each node's parent (-1 for the root), room for ``capacity`` nodes in all (the
    arrays grow as nodes are added, by doubling), ``root_failures`` extensions from the root
    refused in a row."""

    nodes: np.ndarray
    parents: np.ndarray
    count: int
    capacity: int
    root_failures: int = 0

    @classmethod
    def rooted_at(cls, root: np.ndarray, capacity: int) -> _Tree:
        rows = min(capacity, INITIAL_ROWS)
        nodes = np.empty((rows, root.shape[0]))
        nodes[0] = root
        parents = np.full(rows, -1, dtype=np.int64)
        return cls(nodes, parents, 1, capacity)

    @property
    def root(self) -> np.ndarray:
        return self.nodes[0]

    def room(self) -> int:
        return self.capacity - self.count

    def nearest(self, q: np.ndarray, weights: np.ndarray) -> int:
        """Index of the node nearest q (D,) in the weighted Euclidean metric."""
        gap = (self.nodes[: self.count] - q) * weights
        return int(np.einsum("ij,ij->i", gap, gap).argmin())

    def add_chain(self, parent: int, chain: np.ndarray) -> int:
        """Append chain (n, D) as a path of nodes hanging from ``parent``; the last one's index."""
        n = chain.shape[0]
        first = self.count
        if first + n > self.nodes.shape[0]:
            rows = min(self.capacity, max(2 * self.nodes.shape[0], first + n))
            nodes = np.empty((rows, self.nodes.shape[1]))
            nodes[:first] = self.nodes[:first]
            parents = np.full(rows, -1, dtype=np.int64)
            parents[:first] = self.parents[:first]
            self.nodes, self.parents = nodes, parents
        self.nodes[first : first + n] = chain
        self.parents[first] = parent
        self.parents[first + 1 : first + n] = np.arange(first, first + n - 1)
        self.count += n
        return first + n - 1

    def path_from_root(self, index: int) -> np.ndarray:
        """Nodes (k, D) from the root to node ``index``."""
        chain = []
        while index >= 0:
            chain.append(index)
            index = int(self.parents[index])
        return self.nodes[chain[::-1]]


def _steps(a: np.ndarray, b: np.ndarray, weights: np.ndarray, step: float) -> np.ndarray:
    """Points (n, D) from a (excluded) to b (included, exactly) at most ``step`` apart in the
    weighted metric; n >= 1."""
    length = float(np.linalg.norm((b - a) * weights))
    n = max(1, math.ceil(length / step))
    shares = np.arange(1, n + 1, dtype=float)[:, None] / n
    chain = a + shares * (b - a)
    chain[-1] = b
    return chain


def _valid_prefix(
    checker: EdgeChecker, origin: np.ndarray, chain: np.ndarray, chunk: int | None
) -> int:
    """How many leading points of ``chain`` (n, D) are reached from ``origin`` (D,) by valid
    edges, checking ``chunk`` edges per validity call (all at once if None)."""
    n = chain.shape[0]
    size = n if chunk is None else chunk
    done = 0
    while done < n:
        stop = min(n, done + size)
        starts = np.vstack(
            [(origin if done == 0 else chain[done - 1])[None], chain[done : stop - 1]]
        )
        valid = np.asarray(checker.edges(starts, chain[done:stop]), dtype=bool)
        if not valid.all():
            return done + int(valid.argmin())
        done = stop
    return n


def connect(
    start: np.ndarray,
    goal: np.ndarray,
    validity: EdgeChecker,
    limits: np.ndarray,
    seed: int,
    budget_s: float,
    *,
    weights: np.ndarray | None = None,
    step: float = STEP,
    extend_steps: int = EXTEND_STEPS,
    goal_bias: float = GOAL_BIAS,
    max_iterations: int = MAX_ITERATIONS,
    max_nodes: int = MAX_NODES,
    exits: tuple[np.ndarray | None, np.ndarray | None] = (None, None),
) -> np.ndarray | None:
    """RRT-Connect from ``start`` to ``goal`` inside the joint box ``limits``.

    First the direct edge is tried, and each of ``exits`` (ways out of the start and of the
    goal, e.g. the hands' retreats) is checked as a chain from its root in one validity call,
    its valid prefix hung from that tree's root. Then each iteration draws a sample (uniform in
    the box, or with probability ``goal_bias`` the other tree's root), extends the nearest node
    of one tree towards it by up to ``extend_steps`` steps (the chain checked in one validity
    call, its valid prefix kept), then greedily connects the other tree to the new node (chunks of
    :data:`CONNECT_CHUNK` steps per call); the trees swap roles every iteration.

    Args:
        start, goal: shape (D,), rad, both valid configurations.
        validity: the batched motion validity (see :class:`EdgeChecker`).
        limits: shape (D, 2), rad: the box ``[lo, hi]`` samples are drawn in.
        seed: seed of ``np.random.default_rng``, derived by the caller from the request.
        budget_s: wall time (s) after which the search stops and returns None.
        weights: shape (D,), per-joint metric weights, e.g. 1 / velocity limits (s/rad); scaled
            so that the largest is 1. Default: all joints alike.
        step, extend_steps, goal_bias, max_iterations, max_nodes: see the module constants.
        exits: per tree (start, goal), a chain (n, D) rad leading away from its root, or None.

    Returns:
        Waypoints (K, D) rad, K >= 2, the first exactly ``start`` and the last exactly ``goal``,
        every straight edge between consecutive waypoints valid; None when the budget, the
        iterations or a tree's capacity run out first.

    Raises:
        PlanningError: ``INVALID_INPUT`` for inconsistent shapes or a budget that is not a
            positive finite number of seconds.
    """
    deadline = time.perf_counter() + _positive(budget_s, "budget_s (s)")
    start, goal, limits, metric = _search_inputs(start, goal, limits, weights)
    if bool(np.asarray(validity.edges(start[None], goal[None]), dtype=bool)[0]):
        return np.stack([start, goal])
    rng = np.random.default_rng(seed)
    trees = [_Tree.rooted_at(start, max_nodes), _Tree.rooted_at(goal, max_nodes)]
    for tree, chain in zip(trees, exits, strict=True):
        if chain is not None and 0 < chain.shape[0] < tree.room():
            keep = _valid_prefix(validity, tree.root, np.asarray(chain, dtype=float), None)
            if keep:
                tree.add_chain(0, chain[:keep])
    grow = 0
    for _ in range(max_iterations):
        if time.perf_counter() >= deadline:
            return None
        active, other = trees[grow], trees[1 - grow]
        if active.room() < extend_steps or other.room() < 1:
            return None
        bias = rng.random() < goal_bias
        target = other.root if bias else rng.uniform(limits[:, 0], limits[:, 1])
        new = _extend(active, target, validity, metric, step, extend_steps, rng, limits)
        if new is not None:
            reached = _connect_tree(other, active.nodes[new], validity, metric, step)
            if reached is not None:
                ahead = active.path_from_root(new)
                behind = other.path_from_root(reached)[::-1][1:]
                path = np.vstack([ahead, behind])
                return path if grow == 0 else path[::-1].copy()
        grow = 1 - grow
    return None


def _extend(
    tree: _Tree,
    target: np.ndarray,
    checker: EdgeChecker,
    metric: np.ndarray,
    step: float,
    extend_steps: int,
    rng: np.random.Generator,
    limits: np.ndarray,
) -> int | None:
    """Grow ``tree`` from its node nearest ``target`` by up to ``extend_steps`` valid steps
    towards it; the index of the last node added, or None if not even one step is valid.

    A tree whose root (the request's start or goal, which may be barely clear of the other arm)
    has been refused :data:`STUCK_ROOT_FAILURES` times in a row is stuck: the samples, uniform
    in the box, all lie to one side of a root near the box's edge, and only short edges can be
    certified to leave a configuration barely clear. Then a refused step from the root is
    followed by an escape (:func:`_escape`)."""
    near = tree.nearest(target, metric)
    origin = tree.nodes[near]
    chain = _steps(origin, target, metric, step)[:extend_steps]
    keep = _valid_prefix(checker, origin, chain, None)
    if keep > 0:
        tree.root_failures = 0 if near == 0 else tree.root_failures
        return tree.add_chain(near, chain[:keep])
    if near != 0:
        return None
    tree.root_failures += 1
    if tree.root_failures < STUCK_ROOT_FAILURES:
        return None
    escape = _escape(origin, checker, metric, step, rng, limits)
    return None if escape is None else tree.add_chain(near, escape[None])


def _escape(
    origin: np.ndarray,
    checker: EdgeChecker,
    metric: np.ndarray,
    step: float,
    rng: np.random.Generator,
    limits: np.ndarray,
) -> np.ndarray | None:
    """A point (D,) reached from ``origin`` by a valid edge: :data:`ESCAPE_DIRECTIONS` random
    directions (uniform in the weighted metric) at the shares :data:`ESCAPE_SHARES` of a step,
    all checked in one validity call; the longest valid share, in the first direction that has
    it. None if every edge is refused."""
    directions = rng.normal(size=(ESCAPE_DIRECTIONS, origin.shape[0])) / metric
    directions /= np.linalg.norm(directions * metric, axis=1, keepdims=True)
    shares = np.array(ESCAPE_SHARES)[:, None, None]
    ends = np.clip(origin + shares * step * directions, limits[:, 0], limits[:, 1])
    ends = ends.reshape(-1, origin.shape[0])
    valid = np.asarray(checker.edges(np.broadcast_to(origin, ends.shape), ends), dtype=bool)
    return ends[int(valid.argmax())] if valid.any() else None


def _connect_tree(
    tree: _Tree, target: np.ndarray, checker: EdgeChecker, metric: np.ndarray, step: float
) -> int | None:
    """Grow ``tree`` greedily from its node nearest ``target`` towards it, as far as the steps
    stay valid (and the tree has room); the index of the node equal to ``target`` if reached."""
    near = tree.nearest(target, metric)
    chain = _steps(tree.nodes[near], target, metric, step)[: tree.room()]
    keep = _valid_prefix(checker, tree.nodes[near], chain, CONNECT_CHUNK)
    if keep == 0:
        return None
    last = tree.add_chain(near, chain[:keep])
    return last if keep == chain.shape[0] and np.array_equal(chain[-1], target) else None


def _search_inputs(
    start: np.ndarray, goal: np.ndarray, limits: np.ndarray, weights: np.ndarray | None
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Checked float copies of the inputs and the normalised metric weights (D,)."""
    start = np.array(start, dtype=float)
    goal = np.array(goal, dtype=float)
    limits = np.array(limits, dtype=float)
    if start.ndim != 1 or goal.shape != start.shape or limits.shape != (start.shape[0], 2):
        raise PlanningError(
            INVALID_INPUT,
            f"connect: start {start.shape} and goal {goal.shape} must be (D,) and limits "
            f"{limits.shape} must be (D, 2)",
        )
    if not (np.all(np.isfinite(limits)) and np.all(limits[:, 0] <= limits[:, 1])):
        raise PlanningError(INVALID_INPUT, "connect: limits must be finite [lo, hi] with lo <= hi")
    metric = np.ones(start.shape[0]) if weights is None else np.array(weights, dtype=float)
    if metric.shape != start.shape or not np.all(np.isfinite(metric)) or np.any(metric <= 0):
        raise PlanningError(
            INVALID_INPUT, f"connect: weights {metric.shape} must be D positive finite numbers"
        )
    return start, goal, limits, metric / metric.max()


def _positive(value: float, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not value > 0:
        raise PlanningError(INVALID_INPUT, f"{what} must be a positive number, got {value!r}")
    if not math.isfinite(value):
        raise PlanningError(INVALID_INPUT, f"{what} must be finite, got {value!r}")
    return float(value)


# --- shortcutting -------------------------------------------------------------------------------


def shortcut(
    waypoints: np.ndarray,
    validity: EdgeChecker,
    seed: int,
    velocity: np.ndarray,
    acceleration: np.ndarray,
    *,
    rounds: int = SHORTCUT_ROUNDS,
    batch: int = SHORTCUT_BATCH,
    checks: int = SHORTCUT_CHECKS,
) -> np.ndarray:
    """A path no slower than ``waypoints`` (by :func:`path_time`) with the same ends, every edge
    valid if the input's were.

    1. Collinear vertices are dropped (:func:`drop_collinear`).
    2. Greedy pass: from each kept vertex, jump to the farthest later vertex it sees by a valid
       edge (all candidates in one validity call).
    3. ``rounds`` rounds of random shortcuts (``np.random.default_rng(seed)``): ``batch``
       candidate pairs of points of the path per round (an end a vertex with probability
       :data:`VERTEX_SHARE`); of the :data:`SHORTCUT_CHECKS` that would save most time, the
       valid ones that save most and do not overlap are applied. Their new pieces ``a -> b``
       are checked in one validity call; then, most saving first, the outer pieces of each
       whose new piece is valid and that overlaps none applied, one call each (a candidate
       whose new piece is refused, or that overlaps one applied, needs no more: the outer
       pieces, along the path near the other arm, cost most to certify). Stops early after
       :data:`SHORTCUT_STALL_ROUNDS` rounds without a gain.
    4. Collinear vertices are dropped again.

    The work is bounded by ``rounds`` (at most ``rounds`` (1 + ``checks``) + K + 2 validity
    calls), not by the clock, so the same input and seed always give the same bits.

    Args:
        waypoints: shape (K, D), rad, K >= 2.
        validity: the batched motion validity (see :class:`EdgeChecker`).
        seed: seed of the random rounds.
        velocity, acceleration: shape (D,), rad/s and rad/s^2: the limits of the cost.
        rounds, batch, checks: see the module constants.

    Returns:
        Waypoints (K', D) rad, K' >= 2, first and last exactly those of ``waypoints``.
    """
    path = np.array(waypoints, dtype=float)
    if path.ndim != 2 or path.shape[0] < 2:
        raise PlanningError(
            INVALID_INPUT, f"shortcut: waypoints must have shape (K >= 2, D), got {path.shape}"
        )
    velocity = np.asarray(velocity, dtype=float)
    acceleration = np.asarray(acceleration, dtype=float)
    path = drop_collinear(path, validity)
    path = _farthest_visible(path, validity)
    rng = np.random.default_rng(seed)
    stalled = 0
    for _ in range(rounds):
        if path.shape[0] < 3 or stalled >= SHORTCUT_STALL_ROUNDS:
            break
        shorter = _shortcut_round(path, validity, rng, velocity, acceleration, batch, checks)
        stalled = 0 if shorter is not None else stalled + 1
        path = path if shorter is None else shorter
    return drop_collinear(path, validity)


def drop_collinear(path: np.ndarray, validity: EdgeChecker) -> np.ndarray:
    """``path`` (K, D) without the vertices that lie on the straight piece joining their
    neighbours, within :data:`COLLINEAR_TOLERANCE` (the chains of steps the trees grow by),
    where the merged piece is valid: a long piece can fail to be certified where its short
    pieces were, so all merged pieces are checked in one validity call and a run whose merged
    piece is refused keeps its vertices."""
    if path.shape[0] < 3:
        return path
    keep = np.ones(path.shape[0], dtype=bool)
    last = 0
    for i in range(1, path.shape[0] - 1):
        if _off_line(path[last], path[i], path[i + 1]) > COLLINEAR_TOLERANCE:
            last = i
        else:
            keep[i] = False
    kept = np.flatnonzero(keep)
    merged = np.flatnonzero(np.diff(kept) > 1)
    if merged.size == 0:
        return path
    valid = np.asarray(validity.edges(path[kept[merged]], path[kept[merged + 1]]), dtype=bool)
    for m in merged[~valid]:
        keep[kept[m] + 1 : kept[m + 1]] = True
    return path[keep]


def _off_line(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> float:
    """Distance (rad) of b (D,) from the straight piece a -> c."""
    along = c - a
    length2 = float(along @ along)
    share = 0.0 if length2 == 0.0 else min(max(float((b - a) @ along) / length2, 0.0), 1.0)
    return float(np.linalg.norm(b - (a + share * along)))


def _farthest_visible(path: np.ndarray, validity: EdgeChecker) -> np.ndarray:
    """Greedy pass: from each kept vertex to the farthest later vertex joined by a valid edge."""
    kept = [0]
    last = path.shape[0] - 1
    while kept[-1] < last:
        i = kept[-1]
        candidates = np.arange(i + 2, last + 1)
        j = i + 1
        if candidates.size:
            origin = np.broadcast_to(path[i], (candidates.size, path.shape[1]))
            valid = np.asarray(validity.edges(origin, path[candidates]), dtype=bool)
            if valid.any():
                j = int(candidates[valid].max())
        kept.append(j)
    return path[kept]


def _shortcut_round(
    path: np.ndarray,
    validity: EdgeChecker,
    rng: np.random.Generator,
    velocity: np.ndarray,
    acceleration: np.ndarray,
    batch: int,
    checks: int,
) -> np.ndarray | None:
    """One round of random shortcuts; the improved path, or None if no candidate helped."""
    times = piece_times(path[:-1], path[1:], velocity, acceleration)
    pieces = times.size
    first, second, a, b = _candidates(path, rng, batch)
    useful = first < second
    first, second, a, b = first[useful], second[useful], a[useful], b[useful]
    if first.size == 0:
        return None
    elapsed = np.concatenate([[0.0], np.cumsum(times)])
    old = elapsed[second + 1] - elapsed[first]
    to_a, a_to_b, from_b = piece_times(
        np.stack([path[first], a, b]), np.stack([a, b, path[second + 1]]), velocity, acceleration
    )
    new = to_a + a_to_b + from_b
    gain = old - new
    promising = np.flatnonzero(gain > MIN_GAIN)
    if promising.size == 0:
        return None
    promising = promising[np.argsort(-gain[promising], kind="stable")[:checks]]
    middle = np.asarray(validity.edges(a[promising], b[promising]), dtype=bool)
    taken = np.zeros(pieces, dtype=bool)
    applied = []
    for c in promising[middle]:
        if taken[first[c] : second[c] + 1].any():
            continue  # overlaps one that saves more: never applied, valid or not
        if _outer_pieces_valid(path, validity, int(first[c]), int(second[c]), a[c], b[c]):
            taken[first[c] : second[c] + 1] = True
            applied.append(int(c))
    if not applied:
        return None
    result = path
    for c in sorted(applied, key=lambda k: int(first[k]), reverse=True):
        inner = [
            point
            for point, vertex in ((a[c], first[c]), (b[c], second[c] + 1))
            if not np.array_equal(point, path[vertex])
        ]
        result = np.vstack([result[: first[c] + 1], *inner, result[second[c] + 1 :]])
    return result


def _outer_pieces_valid(
    path: np.ndarray,
    validity: EdgeChecker,
    first: int,
    second: int,
    a: np.ndarray,
    b: np.ndarray,
) -> bool:
    """Whether the outer pieces ``path[first] -> a`` and ``b -> path[second + 1]`` of the
    shortcut ``a -> b`` (each (D,)) are valid, those that are not zero-length checked in one
    validity call (they lie on valid pieces of the path, but the certification of a piece is
    not inherited by its parts)."""
    q0 = [q for q, keep in ((path[first], not np.array_equal(a, path[first])),) if keep]
    q1 = [a] if q0 else []
    if not np.array_equal(b, path[second + 1]):
        q0.append(b)
        q1.append(path[second + 1])
    if not q0:
        return True
    return bool(np.asarray(validity.edges(np.stack(q0), np.stack(q1)), dtype=bool).all())


def _candidates(
    path: np.ndarray, rng: np.random.Generator, batch: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``batch`` candidate shortcuts a -> b: the index of the piece holding a and of the piece
    holding b (M,), and the points a, b (M, D). Both ends are drawn uniformly along the path's
    Euclidean length; each end independently, with probability :data:`VERTEX_SHARE`, is moved
    to its piece's outer vertex (a to the piece's first vertex, b to its last), so that some
    candidates remove vertices (each one a stop of the motion) rather than move them."""
    pieces = path.shape[0] - 1
    lengths = np.linalg.norm(np.diff(path, axis=0), axis=1)
    along = np.concatenate([[0.0], np.cumsum(lengths)])
    positions = np.sort(rng.uniform(0.0, along[-1], size=(batch, 2)), axis=1)
    piece = np.clip(np.searchsorted(along, positions, side="right") - 1, 0, pieces - 1)
    share = (positions - along[piece]) / np.where(lengths[piece] > 0, lengths[piece], 1.0)
    snap = rng.random(size=(batch, 2)) < VERTEX_SHARE
    share = np.where(snap, np.array([0.0, 1.0]), share)
    points = path[piece] + share[..., None] * (path[piece + 1] - path[piece])
    points[snap[:, 0], 0] = path[piece[snap[:, 0], 0]]
    points[snap[:, 1], 1] = path[piece[snap[:, 1], 1] + 1]
    return piece[:, 0], piece[:, 1], points[:, 0], points[:, 1]


__all__ = [
    "COLLINEAR_TOLERANCE",
    "CONNECT_CHUNK",
    "ESCAPE_DIRECTIONS",
    "ESCAPE_SHARES",
    "EXTEND_STEPS",
    "GOAL_BIAS",
    "INITIAL_ROWS",
    "MAX_ITERATIONS",
    "MAX_NODES",
    "MIN_GAIN",
    "SHORTCUT_BATCH",
    "SHORTCUT_CHECKS",
    "SHORTCUT_ROUNDS",
    "SHORTCUT_STALL_ROUNDS",
    "STEP",
    "STUCK_ROOT_FAILURES",
    "VERTEX_SHARE",
    "connect",
    "drop_collinear",
    "path_time",
    "piece_times",
    "shortcut",
]
