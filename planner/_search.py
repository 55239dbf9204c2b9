"""The fallback's search: rounds of RRT-Connect over both arms at once and one arm at a time.

One RRT-Connect run (:func:`~._rrt.connect`) has a heavy-tailed cost: on a goal in a narrow
place (a hand inside a shelf's compartment) most seeds connect within a few hundred
iterations, a few wander for thousands. And in the 14-D joint space of both arms, a sample
must suit both arms at once, which gets rarer the more the surroundings close in. So the
search runs in rounds, each a fresh set of seeded runs with twice the iterations of the round
before (:data:`FIRST_ROUND_ITERATIONS`, :data:`ROUND_GROWTH`, up to
:data:`~._rrt.MAX_ITERATIONS`):

1. both arms at once: RRT-Connect in the 14-D joint space;
2. one arm at a time (prioritised): for each order in which it is possible (the first arm at
   its goal clear of the second at its start), RRT-Connect of the first arm in its 7-D joint
   space with the second held at its start, then of the second with the first held at its
   goal. Each arm's path is shortcut in its own joint space (:func:`~._rrt.shortcut`), then
   the two are joined with the second arm starting as early as is valid
   (:func:`overlapped`): at once, or after a share of the first arm's path, or, always valid,
   after all of it.

A one-arm run asks its validity only about the pairs of bodies that involve the moving arm
(:meth:`~._scene.Scene.subset`): the held arm's pairs with the surroundings and with itself do
not change, and they were valid at the start or the goal, where it is held.

Determinism: every run's seed is derived from the request's seed, the round and the run; the
wall clock only decides when the search gives up, so a path it returns for a request is always
the same bits. Work: at most :data:`MAX_ROUNDS` rounds of at most three runs, and the budget;
six validity checkers, each bounded by :data:`~._validity.MAX_CERTIFY_ROWS`: the search's own
and one per arm, and the same three without the budget's checkpoint for the bounded work after
an arm's path is found (its shortcutting, bounded by rounds, and the joining, at most four
validity calls), so that a path found is never lost to the budget.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np

from ._layout import ARM_COUNT, ARMS
from ._retreat import retreat
from ._rrt import MAX_ITERATIONS, connect, shortcut
from ._validity import Validity

FIRST_ROUND_ITERATIONS = 128
"""Iterations of each run of the first round."""
ROUND_GROWTH = 2
"""Factor by which each round's iterations grow."""
MAX_ROUNDS = 8
"""Rounds before the search gives up, whatever the budget (the last ones run
:data:`~._rrt.MAX_ITERATIONS` iterations)."""
OVERLAPS = (0.0, 0.25, 0.5, 0.75, 1.0)
"""Shares of the first arm's path (by weighted length) after which the second arm starts, tried
in turn when the arms moved one at a time: 0 both at once, 1 one after the other."""
BOTH_ARMS = -1
"""The run index of the 14-D run in a round's seeds (one-arm runs use the first arm's index)."""


class ArmEdges:
    """The motion validity of one arm's straight 7-D edges with the other arm held still.

    ``edges(q0, q1)``, each (M, 7) rad -> (M,) bool: the 14-D edges from ``held`` with the arm's
    columns set to ``q0[k]`` and to ``q1[k]`` are valid (by ``validity``, which should check
    the pairs that involve the arm)."""

    def __init__(self, validity: Validity, held: np.ndarray, arm: int) -> None:
        self.validity = validity
        self.held = np.asarray(held, dtype=float)
        self.columns = ARMS[arm]

    def embed(self, q: np.ndarray) -> np.ndarray:
        """Shape (M, 14): ``held`` with the arm's columns set to q (M, 7)."""
        full = np.repeat(self.held[None], q.shape[0], axis=0)
        full[:, self.columns] = q
        return full

    def edges(self, q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
        return self.validity.edges(self.embed(q0), self.embed(q1))


def arm_validity(validity: Validity, arm: int) -> Validity:
    """``validity`` asking only about the pairs of bodies that involve arm ``arm``."""
    scene = validity.scene
    assert scene is not None
    arms = scene.body_arm[scene.pair_bodies]  # (P, 2)
    return replace(validity, scene=scene.subset((arms == arm).any(axis=1)))


def find_path(
    start: np.ndarray,
    goal: np.ndarray,
    validity: Validity,
    limits: np.ndarray,
    velocity: np.ndarray,
    acceleration: np.ndarray,
    seed: int,
    budget_s: float,
) -> np.ndarray | None:
    """A valid joint path from ``start`` to ``goal`` (see the module docstring).

    Args:
        start, goal: shape (14,), rad, both valid.
        validity: the search's validity of both arms (its checkpoint may stop the search by
            raising).
        limits: shape (14, 2), rad, the joint box samples are drawn in.
        velocity, acceleration: shape (14,), rad/s and rad/s^2: the limits; the trees' metric
            weighs each joint by 1 / its velocity limit, and a one-arm path is shortcut
            (:func:`~._rrt.shortcut`) by the time it takes at the limits.
        seed: the request's seed.
        budget_s: wall time (s) after which the search gives up.

    Returns:
        Waypoints (K, 14) rad, the first exactly ``start`` and the last exactly ``goal``, every
        straight edge valid; None when the rounds or the budget run out first.
    """
    velocity = np.asarray(velocity, dtype=float)
    finishing = replace(validity, checkpoint=None)
    moving = tuple(m for m in range(ARM_COUNT) if not np.array_equal(start[ARMS[m]], goal[ARMS[m]]))
    search = _Search(
        start=start,
        goal=goal,
        limits=limits,
        velocity=velocity,
        acceleration=np.asarray(acceleration, dtype=float),
        weights=1.0 / velocity,
        exits=(retreat(validity.model, start, moving), retreat(validity.model, goal, moving)),
        end=time.perf_counter() + budget_s,
        arms=tuple(arm_validity(validity, m) for m in range(ARM_COUNT)),
        finishing=finishing,
        finishing_arms=tuple(arm_validity(finishing, m) for m in range(ARM_COUNT)),
    )
    orders = _orders(start, goal, validity)
    iterations = FIRST_ROUND_ITERATIONS
    for round_index in range(MAX_ROUNDS):
        runs = [(BOTH_ARMS, None), *((order[0], order) for order in orders)]
        for run, order in runs:
            left = search.end - time.perf_counter()
            if left <= 0:
                return None
            run_seed = _run_seed(seed, round_index, run)
            if order is None:
                path = connect(
                    start,
                    goal,
                    validity,
                    limits,
                    run_seed,
                    left,
                    weights=search.weights,
                    max_iterations=iterations,
                    exits=search.exits,
                )
            else:
                path = _one_at_a_time(search, order, run_seed, iterations)
            if path is not None:
                return path
        iterations = min(MAX_ITERATIONS, iterations * ROUND_GROWTH)
    return None


@dataclass(frozen=True, eq=False)
class _Search:
    """What every run of one search shares.

    Attributes:
        start, goal: shape (14,), rad.
        limits: shape (14, 2), rad.
        velocity, acceleration: shape (14,), rad/s and rad/s^2; weights: 1 / velocity.
        exits: the moving hands' retreat chains (n, 14) from the start and from the goal.
        end: ``time.perf_counter()`` value (s) when the budget is spent.
        arms: per arm, the searching validity of the pairs that involve it.
        finishing, finishing_arms: the same validities without the checkpoint, for the bounded
            work after an arm's path is found (its shortcutting, the joining), so that a found
            path is not lost to the budget.
    """

    start: np.ndarray
    goal: np.ndarray
    limits: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    weights: np.ndarray
    exits: tuple[np.ndarray, np.ndarray]
    end: float
    arms: tuple[Validity, ...]
    finishing: Validity
    finishing_arms: tuple[Validity, ...]


def _orders(start: np.ndarray, goal: np.ndarray, validity: Validity) -> list[tuple[int, int]]:
    """The orders (first arm, second arm) in which the arms can move one at a time: the first
    at its goal with the second at its start is valid. Arms that do not move are left out."""
    moving = [m for m in range(ARM_COUNT) if not np.array_equal(start[ARMS[m]], goal[ARMS[m]])]
    if len(moving) < ARM_COUNT:
        return []
    middles = []
    for first in range(ARM_COUNT):
        middle = start.copy()
        middle[ARMS[first]] = goal[ARMS[first]]
        middles.append(middle)
    valid = np.asarray(validity.configurations(np.stack(middles)), dtype=bool)
    return [(first, 1 - first) for first in range(ARM_COUNT) if valid[first]]


def _one_at_a_time(
    search: _Search, order: tuple[int, int], seed: int, iterations: int
) -> np.ndarray | None:
    """The first arm of ``order`` from its start to its goal with the second held at its start,
    then the second with the first held at its goal (RRT-Connect runs of ``iterations``, seeds
    ``seed`` and ``seed + 1``), each path shortcut in its arm's joint space, joined by
    :func:`overlapped`: waypoints (K, 14), or None."""
    start, goal = search.start, search.goal
    held = start
    pieces = []
    for k, arm in enumerate(order):
        left = search.end - time.perf_counter()
        if left <= 0:
            return None
        columns = ARMS[arm]
        path = connect(
            start[columns],
            goal[columns],
            ArmEdges(search.arms[arm], held, arm),
            search.limits[columns],
            seed + k,
            left,
            weights=search.weights[columns],
            max_iterations=iterations,
            exits=(search.exits[0][:, columns], search.exits[1][:, columns]),
        )
        if path is None:
            return None
        finishing = ArmEdges(search.finishing_arms[arm], held, arm)
        velocity, acceleration = search.velocity[columns], search.acceleration[columns]
        pieces.append(shortcut(path, finishing, seed + k, velocity, acceleration))
        held = held.copy()
        held[columns] = goal[columns]
    return overlapped(start, goal, order, pieces, search.finishing, search.weights)


def overlapped(
    start: np.ndarray,
    goal: np.ndarray,
    order: tuple[int, int],
    pieces: list[np.ndarray],
    validity: Validity,
    weights: np.ndarray,
) -> np.ndarray:
    """The two arms' own paths (``pieces``: the first arm's (k1, 7), then the second's (k2, 7),
    rad) joined into one 14-D path, the second arm starting as early as is valid.

    The second arm starts when the first has covered the share :data:`OVERLAPS` of its path
    (by weighted length), earliest first; the configurations at every vertex of either path
    form the joined path, all of a share's edges checked in one validity call. The first share
    whose edges are all valid wins; the last, 1, is the two motions one after the other, whose
    every edge moves one arm along a valid edge of its own path (valid by construction)."""
    first, second = order
    shares = [_fractions(pieces[k], weights[ARMS[arm]]) for k, arm in enumerate(order)]
    for overlap in OVERLAPS:
        times = np.unique(np.concatenate([shares[0], overlap + shares[1]]))
        path = np.repeat(start[None], times.size, axis=0)
        path[:, ARMS[first]] = _along(pieces[0], shares[0], times)
        path[:, ARMS[second]] = _along(pieces[1], shares[1], times - overlap)
        path[0], path[-1] = start, goal
        if overlap == OVERLAPS[-1] or bool(np.all(validity.edges(path[:-1], path[1:]))):
            return path
    raise AssertionError("the last overlap is always taken")


def _fractions(path: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Shape (k,): each vertex's share of the weighted length of ``path`` (k, 7), 0 to 1."""
    lengths = np.linalg.norm(np.diff(path, axis=0) * weights, axis=1)
    total = float(lengths.sum())
    if total == 0.0:
        return np.linspace(0.0, 1.0, path.shape[0])
    fractions = np.r_[0.0, np.cumsum(lengths)] / total
    fractions[-1] = 1.0
    return fractions


def _along(path: np.ndarray, fractions: np.ndarray, at: np.ndarray) -> np.ndarray:
    """Shape (len(at), 7): the points of ``path`` (k, 7) at shares ``at`` of its length
    (clamped to [0, 1]), by linear interpolation between its vertices."""
    at = np.clip(at, 0.0, 1.0)
    return np.stack([np.interp(at, fractions, path[:, j]) for j in range(path.shape[1])], axis=1)


def _run_seed(seed: int, round_index: int, run: int) -> int:
    """The seed of run ``run`` of round ``round_index`` (the request's own in the first 14-D run,
    so that a search that needs no second round samples as a single run would)."""
    if round_index == 0 and run == BOTH_ARMS:
        return seed
    mixed = np.random.SeedSequence([seed % (1 << 64), round_index, run + 1])
    return int(mixed.generate_state(1, np.uint64)[0])


__all__ = ["ArmEdges", "arm_validity", "find_path", "overlapped"]
