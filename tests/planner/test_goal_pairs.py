"""Ranking pairs of IK solutions: the vectorised straight-line durations are the time law's."""

from __future__ import annotations

import numpy as np
from twinarm.planner import preset
from twinarm.planner._goal_pairs import line_durations, line_limits, rank_pairs
from twinarm.planner._line_profile import bang_bang_duration
from twinarm.planner._pose_solutions import ArmSolutions


def solutions(q: np.ndarray) -> ArmSolutions:
    """Solutions with joints q (K, 7) and nothing else of interest."""
    k = len(q)
    zeros = np.zeros(k)
    return ArmSolutions(
        "arm",
        q,
        zeros,
        np.ones((k, 3), int),
        zeros,
        zeros,
        zeros,
        np.full((k, 2), -1),
        np.ones(k, bool),
        np.ones(k, bool),
    )


def test_the_pair_durations_are_the_bang_bang_durations_of_the_joint_lines() -> None:
    model = preset()
    rng = np.random.default_rng(7)
    start = rng.uniform(-1, 1, 14)
    first, second = rng.uniform(-1, 1, (9, 7)), rng.uniform(-1, 1, (11, 7))
    first[0] = start[:7]  # an arm that does not move
    v, a = model.velocity_limits, model.acceleration_limits
    pairs, durations = rank_pairs(start, (solutions(first), solutions(second)), v, a)
    assert len(pairs) == 9 * 11 and (np.diff(durations) >= 0).all()
    for (i, j), duration in zip(pairs, durations, strict=True):
        goal = np.concatenate([first[i], second[j]])
        assert duration == bang_bang_duration(goal - start, v, a)
    alone = line_durations(*line_limits(second - start[7:], v[7:], a[7:]))
    for k in range(11):
        assert alone[k] == bang_bang_duration(
            np.concatenate([np.zeros(7), second[k] - start[7:]]), v, a
        )


def test_the_slack_keeps_every_pair_that_could_be_within_it() -> None:
    model = preset()
    rng = np.random.default_rng(8)
    start = rng.uniform(-1, 1, 14)
    arms = (solutions(rng.uniform(-1, 1, (40, 7))), solutions(rng.uniform(-1, 1, (40, 7))))
    v, a = model.velocity_limits, model.acceleration_limits
    every, all_durations = rank_pairs(start, arms, v, a)
    kept, durations = rank_pairs(start, arms, v, a, slack=1.1)
    bound = 1.1 * durations[0]
    assert all_durations[0] == durations[0] and len(kept) < len(every)
    within = {tuple(p) for p, d in zip(every, all_durations, strict=True) if d <= bound}
    assert within <= {tuple(p) for p in kept}
