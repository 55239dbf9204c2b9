"""The naive baseline: the quintic law's duration, rest to rest, and the checker's verdicts."""

from __future__ import annotations

import math

import numpy as np
import pytest
from twinarm.evaluation import baseline, checker
from twinarm.planner import preset

V = np.full(14, 2.0)
"""rad/s."""
A = np.full(14, 4.0)
"""rad/s^2."""


def test_duration_is_set_by_the_binding_limit() -> None:
    # Joint 0 moves 1 rad: speed bound 15/8 * 1 / 2 = 0.9375 s; acceleration bound
    # sqrt(10 / sqrt(3) * 1 / 4) = 1.2014 s, which binds.
    delta = np.zeros(14)
    delta[0] = 1.0
    assert baseline.quintic_duration(delta, V, A) == pytest.approx(
        math.sqrt(10 / math.sqrt(3) / 4), rel=1e-12
    )
    # 10 rad on a slow joint: the speed bound 15/8 * 10 / 0.5 = 37.5 s binds.
    delta[3], slow = 10.0, V.copy()
    slow[3] = 0.5
    assert baseline.quintic_duration(delta, slow, A) == pytest.approx(37.5, rel=1e-12)


def test_motion_is_rest_to_rest_at_the_limits() -> None:
    start = np.zeros(14)
    goal = np.linspace(-0.5, 0.8, 14)
    motion = baseline.straight_line(start, goal, V, A, period=0.01)
    assert motion.positions[0].tolist() == start.tolist()
    assert motion.positions[-1].tolist() == goal.tolist()
    assert np.abs(motion.velocities[[0, -1]]).max() < 1e-12
    assert np.abs(motion.accelerations[[0, -1]]).max() < 1e-12
    # The binding joint reaches its limit (to the sampling), none exceeds it.
    share = max(np.abs(motion.velocities).max() / 2.0, np.abs(motion.accelerations).max() / 4.0)
    assert 0.99 < share <= 1.0 + 1e-12
    np.testing.assert_allclose(np.diff(motion.time_from_start)[:-1], 0.01, atol=1e-12)


def test_checker_accepts_a_clear_motion_and_flags_a_crossing_one() -> None:
    model = preset("default")
    doc = model.to_document()
    v, a = model.velocity_limits, model.acceleration_limits
    ready = np.array([-0.4, 0.5, 0.0, -1.9, 0.0, -0.5, 0.0, 0.4, 0.5, 0.0, -1.9, 0.0, -0.5, 0.0])
    # Both first joints turn outward (+ for the left arm, - for the right): the arms part.
    apart = ready.copy()
    apart[0], apart[7] = 0.2, -0.2
    motion = baseline.straight_line(ready, apart, v, a)
    assert (
        checker.check_trajectory(
            doc,
            ready,
            apart,
            motion.time_from_start,
            motion.positions,
            motion.velocities,
            motion.accelerations,
        )
        == []
    )
    # Both first joints turn inward by 1 rad: the hands sweep through each other.
    inward = ready.copy()
    inward[0], inward[7] = -1.4, 1.4
    motion = baseline.straight_line(ready, inward, v, a)
    kinds = {
        m.split(":")[0]
        for m in checker.check_trajectory(
            doc,
            ready,
            inward,
            motion.time_from_start,
            motion.positions,
            motion.velocities,
            motion.accelerations,
        )
    }
    assert "clearance" in kinds
