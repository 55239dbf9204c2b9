"""The pair of IK solutions a pose goal is planned to: ranked, checked, refined.

Given both arms' solutions (:mod:`._pose_solutions`), the goal configuration is chosen in
closed form as far as it can be:

1. **Ranking** (:func:`rank_pairs`): pairs by the time-optimal rest-to-rest duration of the
   straight joint line from the start (the ``direct`` candidate's bang-bang law,
   :func:`~._line_profile.bang_bang_duration`). Synchronised, a line's path-speed and
   path-acceleration limits are the lesser of the two arms', so the grid of pairs is one numpy
   expression; a pair lasts at least as long as either of its solutions alone, so only the
   solutions within :data:`PAIR_SLACK` of the quickest pair are paired first.
2. **Clearance** (:func:`choose_pairs`): in that order, in batches of :data:`PAIR_BATCH`, each
   solution against the arm itself and the world as its pairs come up, each pair arm against
   arm; up to :data:`CANDIDATE_PAIRS` clear pairs of the first batch that has one. None:
   ``ALL_SOLUTIONS_IN_COLLISION``, naming the bodies of the least bad solution or pair.
3. **Straight lines first** (:func:`order_pairs`): the candidates whose straight joint line is
   valid (:meth:`~._validity.Validity.edges`), then the others, at most :data:`PLANNED_PAIRS` of
   distinct branch combinations.
4. **Refinement** (:func:`refine`): the first pair's arm angles, each arm in turn, on a finer
   grid around them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ._errors import ALL_SOLUTIONS_IN_COLLISION, PlanningError
from ._layout import ARM_COUNT, JOINTS_PER_ARM, per_arm
from ._model import RobotModel
from ._pose_solutions import ArmSolutions, ArmTarget, PoseGoal, arm_solutions, check_own, least_gaps
from ._scene import ARM_ARM, KINDS, Scene

PLANNED_PAIRS = 3
"""Most goal configurations (pairs of solutions) planned to."""
PAIR_SLACK = 1.1
"""Pairs are first sought among the solutions that alone last at most this many times the
quickest pair (dimensionless; see :func:`rank_pairs`)."""
PAIR_BATCH = 32
"""Pairs of solutions checked arm against arm in one batch."""
CANDIDATE_PAIRS = 16
"""Clear pairs (least duration first) whose straight joint lines are checked to order them."""
MAX_PAIR_CHECKS = 4096
"""Most pairs checked arm against arm per request (a bound on the work)."""
REFINE_SAMPLES = 10
"""Arm angles per arm and level of :func:`refine`."""
REFINE_CHECKED = 3
"""Of :func:`refine`'s quicker arm angles, how many (the quickest) are checked for clearance."""
REFINE_WIDTH = 0.2
"""Half-width (rad) of :func:`refine`'s first level: about the spacing of the arm angles drawn
over a whole turn (2 pi / :data:`~._pose_solutions.ARM_ANGLE_SAMPLES`)."""


@dataclass(frozen=True, eq=False)
class GoalPair:
    """A goal configuration: one solution per arm.

    Attributes:
        q: shape (14,), rad.
        arm_angles: per arm, rad.
        branches: per arm, the branch signs.
        position_errors: per arm, model units; angle_errors: per arm, rad.
        duration: s, of the time-optimal straight line from the start.
    """

    q: np.ndarray
    arm_angles: tuple[float, float]
    branches: tuple[tuple[int, int, int], tuple[int, int, int]]
    position_errors: tuple[float, float]
    angle_errors: tuple[float, float]
    duration: float

    @classmethod
    def of(
        cls, arms: tuple[ArmSolutions, ArmSolutions], a: int, b: int, duration: float
    ) -> GoalPair:
        """The pair of solution ``a`` of the first arm and ``b`` of the second."""
        picks = (a, b)

        def branch(i: int) -> tuple[int, int, int]:
            signs = arms[i].branch[picks[i]]
            return int(signs[0]), int(signs[1]), int(signs[2])

        return cls(
            q=np.concatenate([arms[0].q[a], arms[1].q[b]]),
            arm_angles=per_arm(lambda i: float(arms[i].arm_angle[picks[i]])),
            branches=per_arm(branch),
            position_errors=per_arm(lambda i: float(arms[i].position_error[picks[i]])),
            angle_errors=per_arm(lambda i: float(arms[i].angle_error[picks[i]])),
            duration=duration,
        )


def line_limits(
    delta: np.ndarray, velocity: np.ndarray, acceleration: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Path-speed (1/s) and path-acceleration (1/s^2) limits, each (K,), of straight joint
    lines ``delta`` (K, J) rad under limits (J,): ``min_j v_j / |delta_j|`` (inf: no motion)."""
    size = np.abs(delta)
    with np.errstate(divide="ignore"):
        speed = np.where(size > 0, velocity / size, np.inf).min(axis=1)
        accel = np.where(size > 0, acceleration / size, np.inf).min(axis=1)
    return speed, accel


def line_durations(speed: np.ndarray, accel: np.ndarray) -> np.ndarray:
    """Time-optimal rest-to-rest durations (s) of straight lines with path limits ``speed``
    and ``accel`` (any shape): the bang-bang profile of
    :func:`~._line_profile.bang_bang_duration`, vectorised."""
    with np.errstate(divide="ignore", invalid="ignore"):
        root = np.sqrt(accel)
        duration = np.where(speed <= root, 1.0 / speed + speed / accel, 2.0 / root)
    return np.where(np.isinf(speed), 0.0, duration)


def rank_pairs(
    start: np.ndarray,
    arms: tuple[ArmSolutions, ArmSolutions],
    velocity: np.ndarray,
    acceleration: np.ndarray,
    slack: float = np.inf,
) -> tuple[np.ndarray, np.ndarray]:
    """Pairs of the arms' solutions by the straight-line duration from ``start`` (14,): the
    pairs' (first, second) indices (M, 2), least duration first (ties by index), and their
    durations (M,) s.

    A pair lasts at least as long as either of its solutions alone (the pair's path limits are
    the lesser of the two arms'), so with ``slack`` only the solutions that alone last at most
    ``slack`` times the pair of each arm's quickest solution are paired (every pair within that
    bound is kept; inf: all pairs)."""
    limits = []
    for i, solutions in enumerate(arms):
        columns = slice(JOINTS_PER_ARM * i, JOINTS_PER_ARM * (i + 1))
        limits.append(
            line_limits(solutions.q - start[columns], velocity[columns], acceleration[columns])
        )
    (speed_a, accel_a), (speed_b, accel_b) = limits
    kept = [np.arange(len(arms[0].q)), np.arange(len(arms[1].q))]
    if math.isfinite(slack):
        alone_a, alone_b = line_durations(speed_a, accel_a), line_durations(speed_b, accel_b)
        a, b = int(np.argmin(alone_a)), int(np.argmin(alone_b))
        bound = slack * float(
            line_durations(min(speed_a[a], speed_b[b]), min(accel_a[a], accel_b[b]))
        )
        kept = [np.flatnonzero(alone_a <= bound), np.flatnonzero(alone_b <= bound)]
    durations = line_durations(
        np.minimum.outer(speed_a[kept[0]], speed_b[kept[1]]),
        np.minimum.outer(accel_a[kept[0]], accel_b[kept[1]]),
    ).ravel()
    order = np.argsort(durations, kind="stable")
    first, second = np.divmod(order, len(kept[1]))
    return np.stack([kept[0][first], kept[1][second]], axis=1), durations[order]


def choose_pairs(
    scene: Scene,
    start: np.ndarray,
    arms: tuple[ArmSolutions, ArmSolutions],
    velocity: np.ndarray,
    acceleration: np.ndarray,
    safety: float,
) -> list[GoalPair]:
    """Up to :data:`CANDIDATE_PAIRS` pairs of solutions clear of themselves and the world
    (checked as their pairs come up, :func:`check_own`) and arm against arm, least duration
    first: first among the pairs within :data:`PAIR_SLACK` of the quickest, then, if none of
    those is clear, among all.

    Raises:
        PlanningError: ``ALL_SOLUTIONS_IN_COLLISION`` when every solution of an arm collides
            (naming that arm), or when no pair checked is clear.
    """
    for slack in (PAIR_SLACK, np.inf):
        pairs, durations = rank_pairs(start, arms, velocity, acceleration, slack)
        chosen, worst, checked = _clear_pairs(scene, start, arms, pairs, durations, safety)
        if chosen:
            return chosen
    for i, solutions in enumerate(arms):
        check_own(solutions, scene, i, start, safety, np.arange(len(solutions.q)))
        _all_in_collision(scene, solutions, safety, f"goal_poses[{i}]")
    gap, bodies = worst
    names = [scene.ids[int(b)] if b >= 0 else "?" for b in bodies]
    raise PlanningError(
        ALL_SOLUTIONS_IN_COLLISION,
        f"every pair of the arms' clear IK solutions checked ({checked} of {len(pairs)}, least "
        f"duration first) brings the arms closer than the safety distance {safety:.6g}: the "
        f"least bad keeps {gap:.6g} between {names[0]} and {names[1]}",
        {"field": "goal_poses", "bodies": names, "gap": gap, "checked": checked},
    )


def _clear_pairs(
    scene: Scene,
    start: np.ndarray,
    arms: tuple[ArmSolutions, ArmSolutions],
    pairs: np.ndarray,
    durations: np.ndarray,
    safety: float,
) -> tuple[list[GoalPair], tuple[float, np.ndarray], int]:
    """Up to :data:`CANDIDATE_PAIRS` of ``pairs`` (M, 2) whose solutions are clear and which
    are clear arm against arm, in order (from the first batch that has one), the least gap and
    bodies of the least bad pair checked arm against arm, and the number of pairs looked at
    (at most :data:`MAX_PAIR_CHECKS`)."""
    keep = scene.pair_kind == KINDS.index(ARM_ARM)
    chosen: list[GoalPair] = []
    worst: tuple[float, np.ndarray] = (-np.inf, np.array([-1, -1]))
    checked = min(len(pairs), MAX_PAIR_CHECKS)
    done = 0
    for begin in range(0, checked, PAIR_BATCH):
        batch = pairs[begin : min(begin + PAIR_BATCH, checked)]
        done = begin + len(batch)
        for i in range(ARM_COUNT):
            check_own(arms[i], scene, i, start, safety, np.unique(batch[:, i]))
        own = arms[0].clear[batch[:, 0]] & arms[1].clear[batch[:, 1]]
        rows = np.flatnonzero(own)
        if not rows.size:
            continue
        q = np.hstack([arms[0].q[batch[rows, 0]], arms[1].q[batch[rows, 1]]])
        least, bodies = least_gaps(scene, keep, q)
        best = int(np.argmax(least))
        if least[best] > worst[0]:
            worst = (float(least[best]), bodies[best])
        for k in np.flatnonzero(least >= safety)[:CANDIDATE_PAIRS]:
            a, b = (int(v) for v in batch[rows[k]])
            chosen.append(GoalPair.of(arms, a, b, float(durations[begin + rows[k]])))
        if chosen:  # the next batch's pairs are all longer
            break
    return chosen, worst, done


def order_pairs(
    scene: Scene, start: np.ndarray, candidates: list[GoalPair], safety: float
) -> tuple[list[GoalPair], bool]:
    """The candidates to plan to: those whose straight joint line from ``start`` is valid
    (:meth:`~._validity.Validity.edges`, the ``direct`` candidate's question; the others are
    asked only when the first one's is not valid) first, each group least duration first; of
    those, the first of each branch combination, at most :data:`PLANNED_PAIRS`. Also whether
    the first one's straight line is valid."""
    from ._validity import Validity

    validity = Validity(scene.model, safety, scene)
    goals = np.stack([pair.q for pair in candidates])
    straight = np.zeros(len(candidates), dtype=bool)  # unasked: taken as not valid
    straight[0] = validity.edges(start[None], goals[:1])[0]  # most often it is valid
    if not straight[0] and len(candidates) > 1:
        straight[1:] = validity.edges(np.tile(start, (len(candidates) - 1, 1)), goals[1:])
    order = sorted(range(len(candidates)), key=lambda k: (not straight[k], k))
    chosen: list[GoalPair] = []
    combos: set[tuple[tuple[int, ...], ...]] = set()
    for k in order:
        if candidates[k].branches not in combos:
            combos.add(candidates[k].branches)
            chosen.append(candidates[k])
        if len(chosen) == PLANNED_PAIRS:
            break
    return chosen, bool(straight[order[0]])


def refine(
    model: RobotModel,
    scene: Scene,
    goals: tuple[PoseGoal, PoseGoal],
    start: np.ndarray,
    pair: GoalPair,
    velocity: np.ndarray,
    acceleration: np.ndarray,
    safety: float,
    targets: tuple[ArmTarget | None, ArmTarget | None] = (None, None),
) -> GoalPair:
    """``pair`` with its arm angles refined: each arm in turn, its branch kept, the other arm
    fixed, :data:`REFINE_SAMPLES` arm angles over +-:data:`REFINE_WIDTH` rad, then a tenth of
    that, keeping the quickest straight line that stays clear (own, world, arm against arm);
    the pair itself if none is quicker or if the refined pair's straight joint line from
    ``start`` is not valid."""
    from ._validity import Validity

    best = pair
    keep = scene.pair_kind == KINDS.index(ARM_ARM)
    validity = Validity(model, safety, scene)
    for width in (REFINE_WIDTH, REFINE_WIDTH / 10):
        for i in range(ARM_COUNT):
            columns = slice(JOINTS_PER_ARM * i, JOINTS_PER_ARM * (i + 1))
            offsets = np.linspace(-width, width, REFINE_SAMPLES)
            around = (best.arm_angles[i] + offsets, best.branches[i])
            found = arm_solutions(
                model, i, goals[i], start, scene, safety, "", around, False, targets[i]
            )
            full = np.tile(best.q, (len(found.q), 1))
            full[:, columns] = found.q
            durations = line_durations(*line_limits(full - start, velocity, acceleration))
            quicker = np.flatnonzero(durations < best.duration)
            quicker = quicker[np.argsort(durations[quicker], kind="stable")][:REFINE_CHECKED]
            if not quicker.size:
                continue
            check_own(found, scene, i, start, safety, quicker)  # only the quickest few
            quicker = quicker[found.clear[quicker]]
            if not quicker.size:
                continue
            quicker = quicker[least_gaps(scene, keep, full[quicker])[0] >= safety]
            if not quicker.size:
                continue
            k = int(quicker[0])
            best = replace(
                best,
                q=full[k],
                arm_angles=_set(best.arm_angles, i, float(found.arm_angle[k])),
                position_errors=_set(best.position_errors, i, float(found.position_error[k])),
                angle_errors=_set(best.angle_errors, i, float(found.angle_error[k])),
                duration=float(durations[k]),
            )
    if best is pair or validity.edges(start[None], best.q[None])[0]:
        return best
    return pair


def _set(values: tuple[float, float], index: int, value: float) -> tuple[float, float]:
    out = list(values)
    out[index] = value
    return out[0], out[1]


def _all_in_collision(scene: Scene, solutions: ArmSolutions, safety: float, field: str) -> None:
    """``ALL_SOLUTIONS_IN_COLLISION`` if none of an arm's solutions is clear."""
    if solutions.clear.any():
        return
    best = int(np.argmax(solutions.least_gap))
    names = [scene.ids[int(b)] for b in solutions.closest[best]]
    gap = float(solutions.least_gap[best])
    raise PlanningError(
        ALL_SOLUTIONS_IN_COLLISION,
        f"arm {solutions.arm!r}: all {len(solutions.q)} IK solutions within limits of {field} "
        f"are closer than the safety distance {safety:.6g} to the arm itself or the world: the "
        f"least bad keeps {gap:.6g} between {names[0]} and {names[1]}",
        {"field": field, "arm": solutions.arm, "bodies": names, "gap": gap},
    )


__all__ = [
    "GoalPair",
    "choose_pairs",
    "line_durations",
    "line_limits",
    "order_pairs",
    "rank_pairs",
    "refine",
]
