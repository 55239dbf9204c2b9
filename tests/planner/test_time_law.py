"""The time law's pieces: the rest-to-rest jerk-limited Profile and the Slowness integral."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad
from twinarm.planner.time_law import JERK_FRACTION, Profile, Slowness

EXACT = 1e-12
"""s, 1/s, 1/s^2: closed-form values that must hold up to rounding."""
SIDE_STEP = 1e-9
"""s: how far either side of a phase boundary the profile is evaluated."""
CONTINUITY = 1e-6
"""Path-time units: change allowed across SIDE_STEP (accelerations are <= A, jerk <= A / t_j)."""
QUADRATURE = 1e-9
"""s: Slowness integral vs adaptive quadrature of its value."""

PROFILES = {
    "cruising": (5.0, 2.0),  # length (s of path time), peak acceleration (1/s)
    "short": (0.1, 2.0),
    "long and gentle": (40.0, 0.5),
}


def boundaries(p: Profile) -> list[float]:
    """Phase changes: jerk on/off in each ramp, start and end of cruise."""
    tj, tr, d = p.jerk_time, p.ramp, p.duration
    return [tj, tr - tj, tr, d - tr, d - tr + tj, d - tj]


@pytest.mark.parametrize("label", sorted(PROFILES))
def test_profile_is_rest_to_rest(label: str) -> None:
    length, accel = PROFILES[label]
    p = Profile.fastest(length, accel)
    start = [float(x[0]) for x in p.at(np.array([0.0]))]
    end = [float(x[0]) for x in p.at(np.array([p.duration]))]
    assert start == pytest.approx([0.0, 0.0, 0.0], abs=EXACT)
    assert end == pytest.approx([length, 0.0, 0.0], abs=1e-9 * max(length, 1.0))


@pytest.mark.parametrize("label", sorted(PROFILES))
def test_profile_is_continuous_at_every_phase_boundary(label: str) -> None:
    p = Profile.fastest(*PROFILES[label])
    for tau in boundaries(p):
        before = p.at(np.array([tau - SIDE_STEP]))
        after = p.at(np.array([tau + SIDE_STEP]))
        for b, a in zip(before, after, strict=True):
            assert float(a[0]) == pytest.approx(float(b[0]), abs=CONTINUITY), tau


@pytest.mark.parametrize("label", sorted(PROFILES))
def test_profile_respects_its_bounds_and_derivatives(label: str) -> None:
    length, accel = PROFILES[label]
    p = Profile.fastest(length, accel)
    tau = np.linspace(0.0, p.duration, 20001)
    sigma, rate, acc = p.at(tau)
    assert np.all(np.diff(sigma) >= -EXACT)
    assert np.all(rate <= p.speed + EXACT) and p.speed <= 1.0
    assert np.all(np.abs(acc) <= accel + EXACT)
    # Derivatives, numerically: rate = d sigma / d tau, acc = d rate / d tau.
    step = tau[1] - tau[0]
    np.testing.assert_allclose(np.gradient(sigma, step)[1:-1], rate[1:-1], atol=1e-3 * p.speed)
    np.testing.assert_allclose(np.gradient(rate, step)[2:-2], acc[2:-2], atol=2e-2 * accel)


def test_profile_durations_by_hand() -> None:
    """Each speed change of v lasts (1 + J) v / A and, symmetric about its middle, covers
    v * ramp / 2; so a cruising profile lasts L / v + ramp, a short one reaches
    v = sqrt(A L / (1 + J)) and lasts 2 ramp."""
    cruising = Profile.fastest(5.0, 2.0)
    assert cruising.speed == 1.0
    assert cruising.ramp == pytest.approx((1 + JERK_FRACTION) / 2.0, abs=EXACT)
    assert cruising.duration == pytest.approx(5.0 + cruising.ramp, abs=EXACT)
    short = Profile.fastest(0.1, 2.0)
    assert short.speed == pytest.approx(np.sqrt(2.0 * 0.1 / (1 + JERK_FRACTION)), abs=EXACT)
    assert short.duration == pytest.approx(2 * (1 + JERK_FRACTION) * short.speed / 2.0, abs=EXACT)
    assert Profile.fastest(0.0, 2.0).duration == 0.0


def slowness() -> Slowness:
    knots = np.linspace(0.2, 0.7, 9)
    values = np.array([1.0, 1.5, 4.0, 3.9, 0.7, 0.7, 2.0, 8.0, 1.0])
    return Slowness.from_knots(knots, values)


def test_slowness_interpolates_its_knots_and_integrates_like_quadrature() -> None:
    s = slowness()
    _, at_knots, _ = s.value(s.knots)
    np.testing.assert_allclose(at_knots, s.values, atol=EXACT)
    for t in np.linspace(0.2, 0.7, 23):
        expected, _ = quad(lambda x: float(s.value(np.array([x]))[1][0]), 0.2, t,
                           points=list(s.knots), limit=200, epsabs=1e-13)
        assert float(s.value(np.array([t]))[0][0]) == pytest.approx(expected, abs=QUADRATURE)
    assert s.total == pytest.approx(quad(lambda x: float(s.value(np.array([x]))[1][0]), 0.2, 0.7,
                                         points=list(s.knots), limit=200)[0], abs=QUADRATURE)


def test_slowness_stays_positive_and_its_derivative_is_its_slope() -> None:
    s = slowness()
    t = np.linspace(0.2, 0.7, 5001)
    _, value, slope = s.value(t)
    assert np.all(value > 0)  # monotone cubic between positive knots
    np.testing.assert_allclose(np.gradient(value, t)[1:-1], slope[1:-1], atol=0.05 * value.max())


def test_invert_round_trip() -> None:
    s = slowness()
    t = np.linspace(0.2, 0.7, 777)
    sigma, _, _ = s.value(t)
    np.testing.assert_allclose(s.invert(sigma), t, atol=1e-12)
    targets = np.linspace(0.0, s.total, 333)
    np.testing.assert_allclose(s.value(s.invert(targets))[0], targets, atol=1e-12)
