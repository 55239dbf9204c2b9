"""TOPP-RA along a path: against the hand-derived time-optimal motion of a straight line."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from twinarm.evaluation import toppra_ratio
from twinarm.planner import preset

pytest.importorskip("toppra")


def test_straight_line_takes_the_bang_bang_time() -> None:
    # One joint moves 1 rad, acceleration limit 4 rad/s^2, speed limit out of reach (10 rad/s):
    # accelerate for half the way and brake for the other, T = 2 sqrt(1 / 4) = 1 s.
    positions = np.zeros((101, 14))
    positions[:, 0] = np.linspace(0.0, 1.0, 101)
    times = np.linspace(0.0, 1.0, 101)
    duration = toppra_ratio.duration_along(
        times, positions, [], np.full(14, 10.0), np.full(14, 4.0)
    )
    assert duration == pytest.approx(1.0, rel=0.02)


def test_a_stop_in_the_middle_makes_two_rest_to_rest_pieces() -> None:
    # Out 1 rad and back, split at the turn: two 1 s bang-bang pieces (speed limit 10 rad/s).
    there = np.linspace(0.0, 1.0, 51)
    positions = np.zeros((101, 14))
    positions[:, 0] = np.r_[there, there[-2::-1]]
    times = np.linspace(0.0, 2.0, 101)
    pieces = toppra_ratio.split(times, positions, [1.0])
    assert [len(p) for p in pieces] == [51, 51]
    duration = toppra_ratio.duration_along(
        times, positions, [1.0], np.full(14, 10.0), np.full(14, 4.0)
    )
    assert duration == pytest.approx(2.0, rel=0.02)
    # A speed limit of 1 rad/s binds: 1 rad at 1 rad/s plus 1/(2*4) s lost at each end: 1.25 s.
    slow = toppra_ratio.duration_along(
        times[:51], positions[:51], [], np.full(14, 1.0), np.full(14, 4.0)
    )
    assert slow == pytest.approx(1.0 + 2 * (1.0 / 4.0) / 2, rel=0.02)
    assert math.isfinite(slow)


def test_a_path_that_stands_still_has_no_duration() -> None:
    assert toppra_ratio.waypoints(np.zeros((10, 14))) is None


CRAWLING_PATH = Path(__file__).parent / "data" / "crawling_path.npz"
"""A recorded motion (times, positions, corners, its duration in s): the paper-strategy plan
of the 3000-scenario run's random-s0-1497 by an earlier planner version, on which TOPP-RA at
its default grid fails numerically."""


def test_a_grid_where_toppra_fails_numerically_does_not_set_the_duration() -> None:
    """At 200 grid points TOPP-RA crawls through the end of the recorded path (about 7500 s
    against its own 9.5 s); 400 points give 8.5 s. The duration along the path is the shorter
    one, at most the motion's own."""
    recorded = np.load(CRAWLING_PATH)
    t, q = recorded["time_from_start"], recorded["positions"]
    corners = list(recorded["corners"])
    duration = float(recorded["duration"])
    model = preset("default")
    v, a = model.velocity_limits, model.acceleration_limits
    one_grid = sum(
        toppra_ratio.parameterise(*toppra_ratio.waypoints(piece), v, a).duration
        for piece in toppra_ratio.split(t, q, corners)
    )
    assert one_grid > 100 * duration
    assert toppra_ratio.duration_along(t, q, corners, v, a) < duration
