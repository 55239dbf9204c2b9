"""The compiled check of a motion (:mod:`twinarm.planner.kernels._approach`), called as the
verification calls it: its least gaps are the independent checker's over the samples, it names
a start in collision, and a level of subdivision cuts each uncertain interval into pieces."""

from __future__ import annotations

import numpy as np
from twinarm.evaluation import checker
from twinarm.planner import preset
from twinarm.planner._line_profile import line_samples
from twinarm.planner._scene import KINDS, build_scene
from twinarm.planner._verification import _PIECES, SEED_PAIRS, SUBDIVISIONS, _Check
from twinarm.planner.kernels import compiled

MODEL = preset("dual-iiwa14")
SCENE = build_scene(MODEL)
START = np.array([0.0, 0.4, 0.0, -1.6, 0.0, 1.0, 0.0] * 2)
GOAL = np.array([0.3, 0.6, 0.0, -1.4, 0.0, 1.0, 0.0, -0.3, 0.6, 0.0, -1.4, 0.0, 1.0, 0.0])
CHECKER_TOLERANCE = 1e-6
"""m: the checker's gaps (a certified search) against the kernels' closed forms."""


def samples(start: np.ndarray = START, goal: np.ndarray = GOAL) -> np.ndarray:
    """The direct line's samples (N, 14), rad, at the model's limits."""
    line = line_samples(start, goal, MODEL.velocity_limits, MODEL.acceleration_limits, 0.01)
    return np.array(line.positions)


def start(q: np.ndarray, safety: float, long_motion: bool = False) -> tuple[int, _Check]:
    """The kernel's first call on samples q, as :func:`.verification.closest_approach` makes it."""
    check = _Check(SCENE, q.shape[0])
    none = np.empty(0, dtype=np.int64)
    status = compiled("approach").check(
        0,
        q,
        _PIECES,
        none,
        _PIECES,
        long_motion,
        3,
        SEED_PAIRS,
        safety,
        *SCENE.approach_arrays,
        *check.state(),
    )
    return status, check


def test_the_least_gap_of_each_kind_is_the_checkers_over_the_samples() -> None:
    q = samples()
    status, check = start(q, 0.0)
    assert status == compiled("approach").OK
    world = checker.World(MODEL.to_document())
    for kind in SCENE.kinds_present:
        least, _ = checker.least_gaps(world, q, KINDS[kind])
        n = int(np.argmin(least))
        assert abs(check.value[kind] - least[n]) < CHECKER_TOLERANCE
        assert check.where[kind] == n  # a short motion: every sample checked, none between
        np.testing.assert_array_equal(check.config[kind], q[n])
        a, b = check.witness[kind]
        apart = float(np.linalg.norm(a - b))
        assert abs(apart - abs(check.value[kind])) < CHECKER_TOLERANCE  # on the surfaces


def test_a_long_motion_checked_at_knots_first_finds_the_same_least_gaps() -> None:
    q = samples()
    _, every = start(q, 0.0)
    status, knots_first = start(q, 0.0, long_motion=True)
    assert status == compiled("approach").OK
    np.testing.assert_array_equal(knots_first.value, every.value)
    np.testing.assert_array_equal(knots_first.where, every.where)


def test_a_start_closer_than_the_safety_distance_ends_the_check_at_once() -> None:
    q = samples()
    at_start = float(SCENE.gaps(SCENE.geometry(q[:1])).min())
    status, _ = start(q, at_start + 1e-6)
    assert status == compiled("approach").END_COLLISION


def test_a_safety_distance_just_below_the_least_gap_leaves_intervals_to_subdivide() -> None:
    q = samples()
    _, free = start(q, 0.0)
    safety = float(free.value.min()) - 1e-9
    kernels = compiled("approach")
    status, check = start(q, safety)
    assert status == kernels.UNCERTAIN
    rows, uncertain = (int(n) for n in check.counts)
    assert rows == q.shape[0] and 0 < uncertain < rows
    first = int(check.uncertain[0])
    assert check.worst[1] == first and check.worst[0] < safety
    last = check.next()
    status = kernels.check(
        1, *last, _PIECES, False, 0, 0, safety, *SCENE.approach_arrays, *check.state()
    )
    assert status in (kernels.UNCERTAIN, kernels.OK)
    pieces = check.index[: SUBDIVISIONS + 1]
    np.testing.assert_array_equal(pieces, first + _PIECES)
    np.testing.assert_array_equal(check.q[0], q[first])
    np.testing.assert_array_equal(check.q[SUBDIVISIONS], q[first] + 1.0 * (q[first + 1] - q[first]))
