"""The time law's output and its check: each segment's profile smoothed and sampled on one
clock, the samples checked against the limits, and slowed where they exceed them (steps 3 and
4 of :mod:`~._time_law`).

Smoothing. A profile gives ``t(tau)`` piecewise quadratic (acceleration jumps). It is filtered
by two box filters of width ``w`` (:func:`filter_width`), i.e. a triangular moving average of
width ``2 w``: ``t_f(tau)`` is C3 at the joints' scale of interest (its acceleration is
continuous, piecewise linear in the jumps' neighbourhood, its jerk bounded), it is still on the
path, at rest with zero acceleration at both ends, and lasts ``2 w`` longer.

Check and scale. Joint velocities and accelerations at the output samples are ``q' t_dot`` and
``q'' t_dot^2 + q' t_ddot``; where any exceeds its limit the motion is slowed: locally, by
capping the next profile's speed around the samples (:func:`capped_where_needed`), or uniformly
per segment (time scaled by ``k``: velocities / k, accelerations / k^2,
:func:`scaled_uniformly`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ._errors import INVALID_INPUT, PlanningError
from ._joint_spline import JointSpline
from ._layout import JOINT_COUNT
from ._phase_profile import PhaseProfile
from ._samples import MAX_SAMPLES, Samples, too_many_samples

FILTER_PERIODS = 4.0
"""Width of each of the two box filters, in output sample periods (wider filters give smoother
accelerations between samples, narrower ones shorter motions)."""
FILTER_MIN_S = 0.03
"""Least width of each box filter, s."""
FILTER_MAX_S = 0.1
"""Largest width of each box filter, s."""
SCALE_MARGIN = 1.0 + 1e-6
"""Factor applied on top of the exact time scaling, so the limits hold after rounding."""
CONSISTENCY_SHARE = 0.01
"""Largest share of the acceleration limit by which an interval's mean acceleration may leave
the range of its two sampled accelerations (the checker allows 2 %)."""
MAX_SCALINGS = 6
"""Rounds of check-and-scale over the output samples."""
CLOCK_ROUNDING = 1e-12
"""Share of the duration (at least 1 s) within which the last clock tick is the end itself."""


def filter_width(period: float) -> float:
    """Width w (s) of each of the two box filters for output sample period ``period`` (s).

    The filtered acceleration has a bounded second derivative (about 4 A / w^2 for a bang-bang
    switch of A), so between two samples it leaves the range of its sampled values by at most
    about ``period^2 A / (2 w^2)``: :data:`FILTER_PERIODS` periods keep that near 3 % of A at
    the worst switch, far less at most.
    """
    return float(np.clip(FILTER_PERIODS * period, FILTER_MIN_S, FILTER_MAX_S))


@dataclass(frozen=True)
class Segment:
    """One segment's motion: its spline, its unsmoothed profile (None: it stands still), the
    filter width (s) and the time scale (>= 1)."""

    spline: JointSpline
    profile: PhaseProfile | None
    width: float
    scale: float

    @property
    def duration(self) -> float:
        """s."""
        if self.profile is None:
            return 0.0
        return (self.profile.duration + 2.0 * self.width) * self.scale

    def scaled(self, factor: float) -> Segment:
        """The segment slowed by ``factor`` more."""
        return replace(self, scale=self.scale * factor)

    def sample(self, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """q, q_dot, q_ddot (N, 14) and t (N,) at segment-local times tau (N,) s."""
        start = self.spline.knots[0]
        if self.profile is None:
            q, _, _ = self.spline(np.full(tau.shape, start))
            zero = np.zeros_like(q)
            return q, zero, zero, np.full(tau.shape, start)
        k, w = self.scale, self.width
        local = tau / k
        taps = (local, local - w, local - 2.0 * w)
        (p0, i0, j0), (p1, i1, j1), (p2, i2, j2) = (self.profile.integrals(x) for x in taps)
        span = self.profile.span
        over = local >= self.profile.duration + 2.0 * w
        p = np.where(over, span, np.clip((j0 - 2.0 * j1 + j2) / w**2, 0.0, span))
        rate = np.where(over, 0.0, (i0 - 2.0 * i1 + i2) / (w**2 * k))
        accel = np.where(over, 0.0, (p0 - 2.0 * p1 + p2) / (w**2 * k**2))
        t = start + p
        t = np.where(over, self.spline.knots[-1], t)
        q, d1, d2 = self.spline(t)
        return q, d1 * rate[:, None], d2 * (rate**2)[:, None] + d1 * accel[:, None], t


def concatenate(segments: list[Segment], period: float) -> tuple[Samples, np.ndarray]:
    """Sample all segments on one clock: every ``period`` s, plus the final instant.

    Returns the samples and, per sample, the index of its segment in ``segments``.
    """
    ends = np.cumsum([0.0] + [s.duration for s in segments])
    clock = _clock(float(ends[-1]), period)
    moving = [i for i, s in enumerate(segments) if s.duration > 0.0]
    if not moving:
        q, v, a, t = segments[0].sample(np.zeros(1))
        return Samples(np.zeros(1), q, v, a, t, ends), np.zeros(1, int)
    owner = np.searchsorted(ends[1:], clock, side="right")
    owner = np.minimum(owner, len(segments) - 1)
    last = moving[-1]
    owner = np.where(clock >= ends[last], last, owner)
    q = np.empty((clock.size, JOINT_COUNT))
    v, a = np.empty_like(q), np.empty_like(q)
    t = np.empty(clock.size)
    for i in moving:
        inside = owner == i
        if np.any(inside):
            q[inside], v[inside], a[inside], t[inside] = segments[i].sample(clock[inside] - ends[i])
    return Samples(clock, q, v, a, t, ends), owner


def _clock(total: float, period: float) -> np.ndarray:
    """The output instants (N,) s of a motion of ``total`` s: every ``period`` s and the end;
    refused where ``total`` is not finite or needs more than :data:`~._samples.MAX_SAMPLES`."""
    if not np.isfinite(total):
        raise PlanningError(
            INVALID_INPUT,
            f"the time law finds no finite duration ({total} s): a joint moves by a subnormal "
            f"amount, or a limit or its scale is subnormal",
            {"duration": str(total), "sample_period": period},
        )
    if total / period > MAX_SAMPLES:
        raise too_many_samples(total, period, "the path passes too close to a singularity, or ")
    clock = np.arange(0.0, total, period)
    if clock.size == 0 or total - clock[-1] > CLOCK_ROUNDING * max(total, 1.0):
        clock = np.append(clock, total)
    else:
        clock[-1] = total
    return clock


def sample_ratios(
    samples: Samples, owner: np.ndarray, vmax: np.ndarray, amax: np.ndarray
) -> np.ndarray:
    """Per sample (N,), the time scale it needs to respect the limits, and to keep its
    interval's mean acceleration (velocity change over the period) within
    :data:`CONSISTENCY_SHARE` of the acceleration limit of the two sampled accelerations: a
    deviation shrinks with the square of a uniform time scale."""
    v = np.max(np.abs(samples.velocities) / vmax, axis=1)
    a = np.sqrt(np.max(np.abs(samples.accelerations) / amax, axis=1))
    needed = np.maximum(v, a)
    if len(samples.time) > 1:
        dt = np.diff(samples.time)[:, None]
        mean = np.diff(samples.velocities, axis=0) / dt
        ends = samples.accelerations
        low, high = np.minimum(ends[:-1], ends[1:]), np.maximum(ends[:-1], ends[1:])
        deviation = np.max(np.maximum(low - mean, mean - high) / amax, axis=1)
        consistency = np.sqrt(np.maximum(deviation, 0.0) / CONSISTENCY_SHARE)
        inside = owner[:-1] == owner[1:]
        needed[:-1] = np.where(inside, np.maximum(needed[:-1], consistency), needed[:-1])
    return needed


def _limit_ratios(
    samples: Samples, owner: np.ndarray, vmax: np.ndarray, amax: np.ndarray, count: int
) -> list[float]:
    """Per segment, the largest time scale its samples need (:func:`sample_ratios`)."""
    needed = sample_ratios(samples, owner, vmax, amax)
    return [float(needed[owner == i].max(initial=0.0)) for i in range(count)]


def scaled_uniformly(
    segments: list[Segment], period: float, vmax: np.ndarray, amax: np.ndarray
) -> Samples:
    """The samples of ``segments``, each slowed uniformly (time scaled) until its samples
    respect the limits and the consistency of :func:`sample_ratios`, for at most
    :data:`MAX_SCALINGS` rounds."""
    for _ in range(MAX_SCALINGS):
        samples, owner = concatenate(segments, period)
        ratios = _limit_ratios(samples, owner, vmax, amax, len(segments))
        if all(r <= 1.0 for r in ratios):
            break
        segments = [
            s.scaled(r * SCALE_MARGIN) if r > 1.0 else s
            for s, r in zip(segments, ratios, strict=True)
        ]
    return samples


def capped_where_needed(
    caps: np.ndarray,
    segments: list[Segment],
    samples: Samples,
    owner: np.ndarray,
    needed: np.ndarray,
    period: float,
) -> np.ndarray:
    """``caps`` (S, grid points) of x = t_dot^2, lowered where samples need a slower motion (a
    new array).

    Around each sample whose ``needed`` time scale is above 1, the grid points of its segment
    whose t lies within the smoothing's reach (two filter widths each way, in time) get the
    profile's own x there divided by the scale squared (times :data:`SCALE_MARGIN`): the next
    profile slows down there only, not over the whole segment.
    """
    lowered = caps.copy()
    for k in np.flatnonzero(needed > 1.0):
        i = int(owner[k])
        found = _near_cap(segments[i], samples, owner, int(k), needed[k], period)
        if found is not None:
            rows, cap = found
            lowered[i, rows] = np.minimum(lowered[i, rows], cap)
    return lowered


def _near_cap(
    segment: Segment,
    samples: Samples,
    owner: np.ndarray,
    k: int,
    needed: float,
    period: float,
) -> tuple[slice, np.ndarray] | None:
    """The grid points (a slice) of sample k's segment within the smoothing's reach of it and
    their cap of x there; None for a segment that stands still."""
    profile = segment.profile
    if profile is None:
        return None
    reach = int(np.ceil(2.0 * segment.width / period)) + 1
    i = owner[k]
    near = slice(max(k - reach, 0), min(k + reach + 1, len(owner)))
    t = samples.path_parameter[near][owner[near] == i] - segment.spline.knots[0]
    grid = profile.offset
    j0 = max(int(np.searchsorted(grid, t.min(), side="right")) - 1, 0)
    j1 = min(int(np.searchsorted(grid, t.max(), side="left")) + 1, len(grid))
    x = profile.rate[j0:j1] ** 2
    scale = (needed * SCALE_MARGIN) ** 2
    return slice(j0, j1), x / scale


__all__ = [
    "CLOCK_ROUNDING",
    "CONSISTENCY_SHARE",
    "FILTER_MAX_S",
    "FILTER_MIN_S",
    "FILTER_PERIODS",
    "MAX_SCALINGS",
    "SCALE_MARGIN",
    "Segment",
    "capped_where_needed",
    "concatenate",
    "filter_width",
    "sample_ratios",
    "scaled_uniformly",
]
