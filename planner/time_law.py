"""One time law for both arms: rest to rest on each stage-1 segment, C2 in time.

The path ``q(t)`` has corners at the intermediate points (the wrists change direction there),
so any finite acceleration needs the motion to stop there: each segment is a rest-to-rest motion
and the segments follow one another. On a segment:

1. Slowness. At knots ``t_i`` the path's derivatives give the least time per unit of ``t``
   that every joint's velocity limit allows, ``|q'_j| / v_j``, and the curvature's share of the
   acceleration limit, ``sqrt(|q''_j| / a_j)``; their maximum ``S_i`` (s per unit t) is
   interpolated by a shape-preserving (monotone) cubic, so ``S(t) > 0`` is C1.
2. Path time. ``sigma(t) = integral of S`` (s) is the time the segment takes at the velocity
   limits; ``sigma`` is C2 and strictly increasing.
3. Profile. ``sigma`` follows a rest-to-rest jerk-limited profile in ``tau``: speed at most 1,
   acceleration at most ``A = min_j a_j / v_j``, ramps of linear acceleration over a fraction
   :data:`JERK_FRACTION` of each speed change, so acceleration is continuous and zero at rest.
4. Check and scale. Joint velocities and accelerations at the output samples are
   ``q' t_dot`` and ``q'' t_dot^2 + q' t_ddot``; if any exceeds its limit the segment is
   slowed uniformly (time scaled by ``k``: velocities / k, accelerations / k^2) and sampled
   again.

All stages are closed form or a few vectorised Newton steps.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

JERK_FRACTION = 0.2
"""Share of each speed change spent ramping the acceleration (the rest at constant accel)."""
KNOTS_PER_SEGMENT = 24
"""Knots of the slowness function on each segment."""
DIFFERENCE_STEP = 1e-5
"""Step of the central differences of q(t), as a fraction of the segment's span in t."""
SCALE_MARGIN = 1.0 + 1e-6
"""Factor applied on top of the exact time scaling, so the limits hold after rounding."""
MAX_SCALINGS = 4
"""Rounds of check-and-scale per segment."""
NEWTON_STEPS = 30
"""Upper bound of the Newton steps that invert sigma(t) (they stop when converged)."""
NEWTON_TOLERANCE = 1e-13
"""Step in t (unitless, t in [0, 1]) below which the inversion of sigma(t) has converged."""
MIN_SLOWNESS_SHARE = 1e-6
"""Floor of the slowness, as a share of its largest value on the segment (keeps S > 0)."""

PathFunction = Callable[[np.ndarray], np.ndarray]
"""Maps sorted conditional times t (N,) to joint values q (N, 14), rad."""


@dataclass(frozen=True)
class Samples:
    """Sampled motion: times (N,) s, positions/velocities/accelerations (N, 14), t (N,), and the
    instants (K,) s at which the motion passes (at rest) each breakpoint."""

    time: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray
    path_parameter: np.ndarray
    breakpoint_times: np.ndarray


def _derivatives(path: PathFunction, t: np.ndarray, h: float) -> tuple[np.ndarray, ...]:
    """q, dq/dt and d2q/dt2 at t (N,) by central differences of step h."""
    stacked = path(np.concatenate([t - h, t, t + h]))
    before, at, after = np.split(stacked, 3)
    return at, (after - before) / (2.0 * h), (after - 2.0 * at + before) / h**2


@dataclass(frozen=True)
class JointSpline:
    """C2 quintic Hermite interpolant of q(t) through knots with their q, q' and q''.

    ``coefficients`` has shape (K - 1, 6, 14): power-basis coefficients in ``u = (t - t_i) / h``.
    """

    knots: np.ndarray
    coefficients: np.ndarray

    @classmethod
    def through(
        cls, knots: np.ndarray, q: np.ndarray, d1: np.ndarray, d2: np.ndarray
    ) -> JointSpline:
        """Interpolate values q, first and second derivatives d1, d2 (each (K, 14)) at knots."""
        h = np.diff(knots)[:, None]
        p0, p1 = q[:-1], q[1:]
        v0, v1 = d1[:-1] * h, d1[1:] * h
        a0, a1 = d2[:-1] * h**2, d2[1:] * h**2
        c3 = 10 * (p1 - p0) - 6 * v0 - 4 * v1 - 1.5 * a0 + 0.5 * a1
        c4 = -15 * (p1 - p0) + 8 * v0 + 7 * v1 + 1.5 * a0 - a1
        c5 = 6 * (p1 - p0) - 3 * v0 - 3 * v1 - 0.5 * a0 + 0.5 * a1
        return cls(knots, np.stack([p0, v0, a0 / 2, c3, c4, c5], axis=1))

    def __call__(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q, dq/dt and d2q/dt2 (each (N, 14)) at t (N,)."""
        k = np.clip(np.searchsorted(self.knots, t, side="right") - 1, 0, len(self.knots) - 2)
        h = (self.knots[k + 1] - self.knots[k])[:, None]
        u = ((t - self.knots[k]) / h[:, 0])[:, None]
        c = self.coefficients[k]
        q = c[:, 0] + u * (c[:, 1] + u * (c[:, 2] + u * (c[:, 3] + u * (c[:, 4] + u * c[:, 5]))))
        dq = c[:, 1] + u * (2 * c[:, 2] + u * (3 * c[:, 3] + u * (4 * c[:, 4] + u * 5 * c[:, 5])))
        ddq = 2 * c[:, 2] + u * (6 * c[:, 3] + u * (12 * c[:, 4] + u * 20 * c[:, 5]))
        return q, dq / h, ddq / h**2


def _pchip_slopes(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Fritsch-Carlson monotone cubic slopes (K,) for knots x, values y (K,)."""
    h = np.diff(x)
    delta = np.diff(y) / h
    m = np.zeros_like(y)
    same_sign = delta[:-1] * delta[1:] > 0
    w1 = 2 * h[1:] + h[:-1]
    w2 = h[1:] + 2 * h[:-1]
    with np.errstate(divide="ignore", invalid="ignore"):
        harmonic = (w1 + w2) / (w1 / delta[1:] + w2 / delta[:-1])
    m[1:-1] = np.where(same_sign, harmonic, 0.0)
    m[0], m[-1] = delta[0], delta[-1]
    m[0] = (
        0.0
        if m[0] * delta[0] <= 0
        else min(m[0], 3 * delta[0])
        if delta[0] > 0
        else max(m[0], 3 * delta[0])
    )
    m[-1] = (
        0.0
        if m[-1] * delta[-1] <= 0
        else min(m[-1], 3 * delta[-1])
        if delta[-1] > 0
        else max(m[-1], 3 * delta[-1])
    )
    return m


@dataclass(frozen=True)
class Slowness:
    """The C1 slowness S(t) (s per unit t) on a segment and its integral sigma(t) (s)."""

    knots: np.ndarray
    values: np.ndarray
    slopes: np.ndarray
    integral: np.ndarray

    @classmethod
    def from_knots(cls, knots: np.ndarray, values: np.ndarray) -> Slowness:
        slopes = _pchip_slopes(knots, values)
        h = np.diff(knots)
        pieces = h * ((values[:-1] + values[1:]) / 2 + h * (slopes[:-1] - slopes[1:]) / 12)
        return cls(knots, values, slopes, np.concatenate([[0.0], np.cumsum(pieces)]))

    @property
    def total(self) -> float:
        return float(self.integral[-1])

    def _piece(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        k = np.clip(np.searchsorted(self.knots, t, side="right") - 1, 0, len(self.knots) - 2)
        h = self.knots[k + 1] - self.knots[k]
        return k, h, (t - self.knots[k]) / h

    def value(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """sigma(t), S(t) and S'(t) at t (N,)."""
        k, h, u = self._piece(t)
        y0, y1 = self.values[k], self.values[k + 1]
        m0, m1 = self.slopes[k] * h, self.slopes[k + 1] * h
        u2, u3 = u * u, u * u * u
        s = (
            (2 * u3 - 3 * u2 + 1) * y0
            + (u3 - 2 * u2 + u) * m0
            + (3 * u2 - 2 * u3) * y1
            + (u3 - u2) * m1
        )
        ds = (
            (6 * u2 - 6 * u) * y0
            + (3 * u2 - 4 * u + 1) * m0
            + (6 * u - 6 * u2) * y1
            + (3 * u2 - 2 * u) * m1
        ) / h
        u4 = u2 * u2
        integral = self.integral[k] + h * (
            (u4 / 2 - u3 + u) * y0
            + (u4 / 4 - 2 * u3 / 3 + u2 / 2) * m0
            + (u3 - u4 / 2) * y1
            + (u4 / 4 - u3 / 3) * m1
        )
        return integral, s, ds

    def invert(self, sigma: np.ndarray) -> np.ndarray:
        """t (N,) with sigma(t) = sigma, by safeguarded Newton steps inside the knot interval."""
        k = np.clip(np.searchsorted(self.integral, sigma, side="right") - 1, 0, len(self.knots) - 2)
        lo, hi = self.knots[k].copy(), self.knots[k + 1].copy()
        span = self.integral[k + 1] - self.integral[k]
        share = np.where(span > 0, (sigma - self.integral[k]) / np.where(span > 0, span, 1), 0)
        t = lo + (hi - lo) * share
        for _ in range(NEWTON_STEPS):
            value, slope, _ = self.value(t)
            error = value - sigma
            lo = np.where(error < 0, t, lo)
            hi = np.where(error > 0, t, hi)
            step = t - error / slope
            t_new = np.where((step > lo) & (step < hi), step, (lo + hi) / 2)
            if np.all(np.abs(t_new - t) <= NEWTON_TOLERANCE):
                return t_new
            t = t_new
        return t


@dataclass(frozen=True)
class Profile:
    """Rest-to-rest jerk-limited motion over ``length`` (s of path time) at speed <= ``speed``.

    ``ramp`` is the duration of each speed change, ``jerk_time`` that of each acceleration
    ramp inside it, ``accel`` the peak acceleration (1/s), ``duration`` the whole (s).
    """

    length: float
    speed: float
    accel: float
    ramp: float
    jerk_time: float
    duration: float

    @classmethod
    def fastest(cls, length: float, accel: float) -> Profile:
        """The profile reaching speed 1 if the length allows, else the highest speed."""
        speed = min(1.0, float(np.sqrt(accel * length / (1.0 + JERK_FRACTION))))
        ramp = (1.0 + JERK_FRACTION) * speed / accel
        cruise = length / speed - ramp if speed > 0 else 0.0
        return cls(
            length,
            speed,
            accel,
            ramp,
            JERK_FRACTION * speed / accel,
            2 * ramp + max(cruise, 0.0) if speed > 0 else 0.0,
        )

    def _ramp(self, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, speed and acceleration at tau in [0, ramp] of the speed-up."""
        a, tj, tr = self.accel, self.jerk_time, self.ramp
        jerk = a / tj
        t1 = np.minimum(tau, tj)
        p = jerk * t1**3 / 6
        v = jerk * t1**2 / 2
        acc = jerk * t1
        mid = np.clip(tau - tj, 0.0, tr - 2 * tj)
        p = p + v * mid + a * mid**2 / 2
        v = v + a * mid
        t3 = np.clip(tau - (tr - tj), 0.0, tj)
        p = p + v * t3 + a * t3**2 / 2 - jerk * t3**3 / 6
        v = v + a * t3 - jerk * t3**2 / 2
        acc = np.where(tau <= tj, acc, np.where(tau <= tr - tj, a, a - jerk * t3))
        return p, v, acc

    def at(self, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Path time sigma, its rate and its second derivative at times tau (N,) s."""
        tau = np.clip(tau, 0.0, self.duration)
        up = self._ramp(np.minimum(tau, self.ramp))
        down = self._ramp(np.clip(self.duration - tau, 0.0, self.ramp))
        cruise = np.clip(tau - self.ramp, 0.0, self.duration - 2 * self.ramp)
        in_down = tau > self.duration - self.ramp
        sigma = np.where(in_down, self.length - down[0], up[0] + cruise * self.speed)
        sigma = np.where(tau <= self.ramp, up[0], sigma)
        rate = np.where(in_down, down[1], np.where(tau <= self.ramp, up[1], self.speed))
        accel = np.where(in_down, -down[2], np.where(tau <= self.ramp, up[2], 0.0))
        return sigma, rate, accel


def parameterise(
    path: PathFunction,
    breakpoints: np.ndarray,
    velocity_limits: np.ndarray,
    acceleration_limits: np.ndarray,
    period: float,
) -> Samples:
    """Sample both arms' motion along ``path`` at a fixed period, plus the final sample.

    Args:
        path: q(t), see :data:`PathFunction`.
        breakpoints: shape (K,), conditional times 0 = t_0 < ... < t_K-1 = 1 of the corners.
        velocity_limits, acceleration_limits: shape (14,), rad/s and rad/s^2 (scaled).
        period: output sample period, s.
    """
    segments = [
        _segment(path, a, b, velocity_limits, acceleration_limits, period)
        for a, b in itertools.pairwise(breakpoints)
    ]
    for _ in range(MAX_SCALINGS):
        samples, owner = _concatenate([s for s in segments if s.duration > 0.0], period, path)
        ratios = _limit_ratios(samples, owner, velocity_limits, acceleration_limits)
        moving = [i for i, s in enumerate(segments) if s.duration > 0.0]
        if all(r <= 1.0 for r in ratios):
            break
        for index, ratio in zip(moving, ratios, strict=True):
            if ratio > 1.0:
                segments[index] = segments[index].scaled(ratio * SCALE_MARGIN)
    durations = np.array([s.duration for s in segments])
    return Samples(
        samples.time,
        samples.positions,
        samples.velocities,
        samples.accelerations,
        samples.path_parameter,
        np.concatenate([[0.0], np.cumsum(durations)]),
    )


def _limit_ratios(
    samples: Samples, owner: np.ndarray, vmax: np.ndarray, amax: np.ndarray
) -> list[float]:
    """Per moving segment, the time scale its output samples need to respect the limits."""
    v = np.max(np.abs(samples.velocities) / vmax, axis=1)
    a = np.sqrt(np.max(np.abs(samples.accelerations) / amax, axis=1))
    needed = np.maximum(v, a)
    count = int(owner.max()) + 1 if owner.size else 0
    return [float(needed[owner == i].max(initial=0.0)) for i in range(count)]


@dataclass(frozen=True)
class _Segment:
    start: float
    end: float
    spline: JointSpline
    slowness: Slowness
    profile: Profile
    scale: float

    @property
    def duration(self) -> float:
        return self.profile.duration * self.scale

    def scaled(self, factor: float) -> _Segment:
        return _Segment(
            self.start, self.end, self.spline, self.slowness, self.profile, self.scale * factor
        )


def _segment(
    path: PathFunction, a: float, b: float, vmax: np.ndarray, amax: np.ndarray, period: float
) -> _Segment:
    """Plan one rest-to-rest segment of the path between conditional times a and b."""
    h = DIFFERENCE_STEP * (b - a)
    knots = np.linspace(a, b, KNOTS_PER_SEGMENT)
    inner = np.clip(knots, a + h, b - h)
    q, d1, d2 = _derivatives(path, inner, h)
    q[0], q[-1] = path(np.array([a, b]))
    spline = JointSpline.through(knots, q, d1, d2)
    values = np.maximum(np.abs(d1) / vmax, np.sqrt(np.abs(d2) / amax)).max(axis=1)
    peak = float(values.max())
    values = np.maximum(values, MIN_SLOWNESS_SHARE * max(peak, 1e-12))
    slowness = Slowness.from_knots(knots, values)
    profile = Profile.fastest(slowness.total, float(np.min(amax / vmax)))
    segment = _Segment(a, b, spline, slowness, profile, 1.0)
    if profile.duration == 0.0 or peak == 0.0:
        return _Segment(a, b, spline, slowness, Profile(0.0, 0.0, 1.0, 0.0, 0.0, 0.0), 1.0)
    for _ in range(MAX_SCALINGS):
        tau = np.arange(0.0, segment.duration, period / 2)
        _, v, acc, _ = _sample(segment, tau)
        ratio = max(float(np.max(np.abs(v) / vmax)), float(np.sqrt(np.max(np.abs(acc) / amax))))
        if ratio <= 1.0:
            break
        segment = segment.scaled(ratio * SCALE_MARGIN)
    return segment


def _sample(
    segment: _Segment, tau: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """q, q_dot, q_ddot (N, 14) and t (N,) at segment-local times tau (N,) s."""
    k = segment.scale
    sigma, rate, accel = segment.profile.at(tau / k)
    rate, accel = rate / k, accel / k**2
    t = np.clip(segment.slowness.invert(sigma), segment.start, segment.end)
    _, S, dS = segment.slowness.value(t)
    t_dot = rate / S
    t_ddot = (accel - dS * t_dot**2) / S
    q, d1, d2 = segment.spline(t)
    return q, d1 * t_dot[:, None], d2 * (t_dot**2)[:, None] + d1 * t_ddot[:, None], t


def _concatenate(
    segments: list[_Segment], period: float, path: PathFunction
) -> tuple[Samples, np.ndarray]:
    """Sample all segments on one clock: every ``period`` s, plus the final instant.

    Returns the samples and, per sample, the index of its segment in ``segments``.
    """
    ends = np.cumsum([0.0] + [s.duration for s in segments])
    total = float(ends[-1])
    clock = np.arange(0.0, total, period)
    if clock.size == 0 or total - clock[-1] > 1e-12 * max(total, 1.0):
        clock = np.append(clock, total)
    else:
        clock[-1] = total
    parts = []
    owners = []
    for i, segment in enumerate(segments):
        inside = (clock >= ends[i]) & ((clock < ends[i + 1]) | (i == len(segments) - 1))
        if not np.any(inside):
            continue
        parts.append(_sample(segment, clock[inside] - ends[i]))
        owners.append(np.full(int(inside.sum()), i))
    if not parts:
        q = path(np.array([0.0]))
        zero = np.zeros_like(q)
        return Samples(np.zeros(1), q, zero, zero, np.zeros(1), np.zeros(1)), np.zeros(0, int)
    q, v, a, t = (np.concatenate(x) for x in zip(*parts, strict=True))
    return Samples(clock[: q.shape[0]], q, v, a, t, ends), np.concatenate(owners)
