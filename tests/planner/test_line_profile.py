"""The closed-form time law of a straight joint line: hand-derived durations, limits held
exactly, continuous accelerations, and the checker's contract checks."""

from __future__ import annotations

import math

import numpy as np
import pytest
from twinarm.evaluation import checker
from twinarm.evaluation.scenarios import random_scenarios
from twinarm.planner import preset
from twinarm.planner._line_profile import (
    REVERSAL_S,
    _ramp_integrals,
    bang_bang_duration,
    line_samples,
)

PERIOD = 0.01
ONES = np.ones(14)
RAMP_ROUNDING = 1e-14
"""Relative: the one-expression ramp integrals vs the piecewise formulas (a few ulp)."""


def one_joint(delta: float) -> tuple[np.ndarray, np.ndarray]:
    start = np.zeros(14)
    goal = start.copy()
    goal[3] = delta
    return start, goal


@pytest.mark.parametrize(
    ("delta", "expected"),
    [
        (1.0, 1.0 / 1.0 + 1.0 / 2.0),  # trapezoid: D/v + v/a with v = 1, a = 2
        (0.1, 2.0 * math.sqrt(0.1 / 2.0)),  # triangle: 2 sqrt(D/a)
        (-1.0, 1.5),
    ],
)
def test_durations_are_bang_bang_plus_one_reversal_time(delta: float, expected: float) -> None:
    start, goal = one_joint(delta)
    assert bang_bang_duration(goal - start, ONES, 2.0 * ONES) == pytest.approx(expected)
    samples = line_samples(start, goal, ONES, 2.0 * ONES, PERIOD)
    assert samples.time[-1] == pytest.approx(expected + REVERSAL_S, rel=1e-12)


def test_the_slowest_joint_sets_the_pace_and_all_joints_stay_in_step() -> None:
    start = np.zeros(14)
    goal = np.linspace(-1.0, 1.0, 14)
    velocity, acceleration = np.full(14, 1.0), np.full(14, 4.0)
    samples = line_samples(start, goal, velocity, acceleration, PERIOD)
    s = samples.path_parameter
    np.testing.assert_allclose(samples.positions, start + s[:, None] * goal, atol=1e-15)
    assert np.abs(samples.velocities).max(axis=0)[0] == pytest.approx(1.0, rel=1e-9)


def test_limits_hold_at_every_sample_and_the_acceleration_has_no_jumps() -> None:
    start, goal = one_joint(2.0)
    velocity, acceleration = 1.5 * ONES, 3.0 * ONES
    samples = line_samples(start, goal, velocity, acceleration, PERIOD)
    assert np.all(np.abs(samples.velocities) <= velocity * (1 + 1e-12))
    assert np.all(np.abs(samples.accelerations) <= acceleration * (1 + 1e-12))
    jerk = 2.0 * acceleration[3] / REVERSAL_S  # a ramp from -A to A takes one width
    steps = np.abs(np.diff(samples.accelerations[:, 3]))
    assert steps.max() <= jerk * PERIOD * (1 + 1e-9)
    np.testing.assert_array_equal(samples.positions[[0, -1]], np.stack([start, goal]))
    assert not samples.velocities[[0, -1]].any() and not samples.accelerations[[0, -1]].any()


@pytest.mark.parametrize("period", [0.001, PERIOD, 0.1])
def test_a_collision_free_line_passes_the_checker(period: float) -> None:
    model = preset("dual-iiwa14")
    document = model.to_document()
    checked = 0
    for scenario in random_scenarios(model, 12, 3):
        samples = line_samples(
            scenario.start, scenario.goal, model.velocity_limits, model.acceleration_limits, period
        )
        violations = checker.check_trajectory(
            document,
            scenario.start,
            scenario.goal,
            samples.time,
            samples.positions,
            samples.velocities,
            samples.accelerations,
            sample_period=period,
        )
        if any(v.startswith("clearance") for v in violations):
            continue
        assert violations == []
        checked += 1
    assert checked >= 8


def test_a_motion_too_small_to_compute_in_floats_stays_finite() -> None:
    start, goal = one_joint(1e-300)
    samples = line_samples(start, goal, ONES, ONES, PERIOD)
    assert np.all(np.isfinite(samples.positions)) and np.all(np.isfinite(samples.velocities))
    np.testing.assert_array_equal(samples.positions[-1], goal)


def test_no_motion_is_one_sample_at_rest() -> None:
    start = np.full(14, 0.3)
    samples = line_samples(start, start.copy(), ONES, ONES, PERIOD)
    assert samples.time.tolist() == [0.0]
    np.testing.assert_array_equal(samples.positions, start[None])


def test_ramp_integrals_are_the_piecewise_step_filter() -> None:
    """The filtered step and its integrals, computed in one expression for all pieces, equal
    the three-piece formulas evaluated everywhere and selected, up to rounding, at the pieces'
    joints too; the ramp is exactly 0 before and exactly 1 after."""
    width = REVERSAL_S
    x = np.concatenate(
        [
            np.linspace(-2 * width, 3 * width, 998),
            [0.0, -0.0, width, np.nextafter(width, 0.0), np.nextafter(0.0, 1.0), 5e-324],
        ]
    ).reshape(-1, 4)
    inside = (x > 0.0) & (x < width)
    after = x >= width
    ramp = np.clip(x / width, 0.0, 1.0)
    first = np.where(inside, x**2 / (2.0 * width), np.where(after, x - width / 2.0, 0.0))
    second = np.where(
        inside,
        x**3 / (6.0 * width),
        np.where(after, x**2 / 2.0 - width * x / 2.0 + width**2 / 6.0, 0.0),
    )
    for ours, plain in zip(_ramp_integrals(x, width), (ramp, first, second), strict=True):
        assert ours.shape == x.shape
        np.testing.assert_allclose(ours, plain, rtol=RAMP_ROUNDING, atol=0)
    got = _ramp_integrals(x, width)
    assert np.all(got[0][after] == 1.0) and np.all(got[:, x <= 0.0] == 0.0)
    assert inside.any() and after.any() and (~inside & ~after).any()
