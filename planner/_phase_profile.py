"""The time law's phase-plane profile: the time-optimal bang-bang profile of each segment on a
grid, by a backward and a forward pass (step 2 of :mod:`~._time_law`).

On :data:`GRID_INTERVALS` intervals of ``t`` (placed by :func:`_grids`, dense where the path
turns fast), with ``x = t_dot^2`` and ``u = t_ddot`` constant on each interval (``x`` linear in
``t``), joint ``j`` moves at ``q'_j t_dot`` and accelerates at ``q'_j u + q''_j x``. The maximum
velocity curve (the largest ``x`` for which the velocity limits hold and some ``u`` meets every
acceleration limit, capped where the spline's knots would make the acceleration kink too
sharply, :func:`_kink_caps`) bounds a backward pass from rest at ``t_b`` (the largest ``x`` from
which rest can still be reached) and a forward pass from rest at ``t_a`` (the largest reachable
``x``), each interval checked at the points :data:`CHECK_SHARES` along it. Each step is a small
linear program in closed form; the step bounds and the passes are compiled
(:mod:`.kernels._phase_passes`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._joint_spline import JointSpline
from ._layout import JOINT_COUNT
from .kernels import compiled

GRID_INTERVALS = 96
"""Intervals of the phase-plane grid on each segment (see :func:`_grids`)."""
DENSITY_SAMPLES = 97
"""Points per segment at which the path's slowness is sampled to place the grid."""
CHECK_SHARES = (0.0, 0.25, 0.5, 0.75, 1.0)
"""Points of each grid interval (shares of the way along it) at which the passes check the
limits (x is linear in t on an interval, so each check is linear in its two ends' x)."""
CHECK_SHARE_ARRAY = np.array(CHECK_SHARES)
""":data:`CHECK_SHARES` as an array (L,)."""
BACKWARD_CANDIDATES = 9
"""Values of the next grid point's x tried in each backward step (shares of its bound)."""
BACKWARD_TRIES = np.linspace(1.0, 0.0, BACKWARD_CANDIDATES)
"""Those shares, (BACKWARD_CANDIDATES,), from 1 down to 0."""
FASTEST_SEGMENT_S = 1e-3
"""Least time, s, the unsmoothed profile may take to cross a segment (bounds the speed where
the path does not move at all)."""
SPEED_FLOOR_SHARE = 1e-6
"""Floor of x = t_dot^2 inside a segment, as a share of its maximum velocity curve (the motion
never stops between corners, even where rounding makes a pass infeasible)."""
KINK_SHARE = 0.01
"""Share of a joint's acceleration limit by which a kink of its acceleration at a spline knot
may take it outside the range of the neighbouring samples (see :func:`_kink_caps`)."""
KINK_PERIOD_S = 0.02
"""Longest sample period, s, for which :func:`_kink_caps` keeps the samples consistent (at a
coarser period the samples cannot show the acceleration's shape anyway)."""


Bounds = tuple[np.ndarray, np.ndarray]
"""Upper bounds ``y <= P + Q z`` of one pass, step-major: P and Q, each (n, S, M)."""


@dataclass(frozen=True)
class PhaseProfile:
    """The unsmoothed time-optimal profile on one segment's grid, as ``p(tau) = t(tau) - t_a``.

    On grid interval i (of ``GRID_INTERVALS``, plus a last one that stays at rest at the end),
    from time ``start[i]`` (s): ``p = offset[i] + rate[i] s + accel[i] s^2 / 2`` with
    ``s = tau - start[i]``; ``first[i]`` and ``second[i]`` are the first and second integrals
    of ``p`` from 0 to ``start[i]`` (s and s^2 times units of t). All arrays have shape
    (GRID_INTERVALS + 1,).
    ``duration`` (s) is the time to cross the segment, ``span`` its extent in t.
    """

    start: np.ndarray
    offset: np.ndarray
    rate: np.ndarray
    accel: np.ndarray
    first: np.ndarray
    second: np.ndarray
    duration: float
    span: float

    @classmethod
    def from_grid(cls, x: np.ndarray, offset: np.ndarray) -> PhaseProfile:
        """From x = t_dot^2 (1/s^2 in units of t^2) at the grid points ``offset`` = t - t_a,
        both (GRID_INTERVALS + 1,)."""
        step = np.diff(offset)
        span = float(offset[-1])
        rate = np.sqrt(x)
        dtau = 2.0 * step / (rate[:-1] + rate[1:])
        accel = (x[1:] - x[:-1]) / (2.0 * step)
        d1 = offset[:-1] * dtau + rate[:-1] * dtau**2 / 2 + accel * dtau**3 / 6
        first = np.concatenate([[0.0], np.cumsum(d1)])
        d2 = (
            first[:-1] * dtau
            + offset[:-1] * dtau**2 / 2
            + rate[:-1] * dtau**3 / 6
            + accel * dtau**4 / 24
        )
        second = np.concatenate([[0.0], np.cumsum(d2)])
        start = np.concatenate([[0.0], np.cumsum(dtau)])
        return cls(
            start,
            offset,
            np.append(rate[:-1], 0.0),
            np.append(accel, 0.0),
            first,
            second,
            float(start[-1]),
            span,
        )

    def integrals(self, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """p, its first and its second integral from 0, at tau (N,) s (p = 0 before 0)."""
        k = np.maximum(np.searchsorted(self.start, tau, side="right") - 1, 0)
        s = np.maximum(tau - self.start[k], 0.0)
        p0, r, a = self.offset[k], self.rate[k], self.accel[k]
        p = p0 + s * (r + s * a / 2)
        first = self.first[k] + s * (p0 + s * (r / 2 + s * a / 6))
        second = self.second[k] + s * (self.first[k] + s * (p0 / 2 + s * (r / 6 + s * a / 24)))
        before = tau <= 0.0
        return (
            np.where(before, 0.0, p),
            np.where(before, 0.0, first),
            np.where(before, 0.0, second),
        )


@dataclass(frozen=True)
class PhasePlane:
    """What every round of profiles on the same segments shares (:func:`phase_plane`): the grid
    offsets ``grids`` (S, n + 1), the maximum velocity curve before any caps ``mvc``
    (S, n + 1; already capped by :data:`FASTEST_SEGMENT_S`), the knots' kink caps ``kinks``
    (S, n + 1), the passes' step bounds ``back`` and ``ahead`` and which segments move
    ``moving`` (S,)."""

    grids: np.ndarray
    mvc: np.ndarray
    kinks: np.ndarray
    back: Bounds
    ahead: Bounds
    moving: np.ndarray

    def profiles(self, caps: np.ndarray) -> list[PhaseProfile | None]:
        """The bang-bang profile of every segment (None for one that stands still) with
        x = t_dot^2 at most ``caps`` (S, grid points) as well."""
        mvc = np.minimum(np.minimum(self.mvc, caps), self.kinks)
        floor = SPEED_FLOOR_SHARE * mvc
        x = _forward_pass(self.ahead, _backward_pass(self.back, mvc, floor), floor)
        return [
            PhaseProfile.from_grid(x[i], self.grids[i]) if self.moving[i] else None
            for i in range(len(self.moving))
        ]


def phase_plane(
    splines: list[JointSpline], vmax: np.ndarray, amax: np.ndarray, period: float, resolution: int
) -> PhasePlane:
    """The :class:`PhasePlane` of the segments' ``splines`` on :data:`GRID_INTERVALS` times
    ``resolution`` intervals, under the limits ``vmax`` rad/s and ``amax`` rad/s^2 (14,), for
    samples ``period`` s apart."""
    n = GRID_INTERVALS * resolution
    grids = _grids(splines, vmax, amax, n)
    d1, d2, e1, e2 = _derivatives(splines, grids)
    mvc, kinks = _speed_bounds(splines, grids, d1, d2, vmax, amax, period)
    back, ahead = _step_bounds(grids, e1, e2, vmax, amax)
    moving = np.abs(d1).max(axis=(1, 2)) > 0.0
    return PhasePlane(grids, mvc, kinks, back, ahead, moving)


def profiles(
    splines: list[JointSpline],
    vmax: np.ndarray,
    amax: np.ndarray,
    period: float,
    resolution: int,
    caps: np.ndarray,
) -> list[PhaseProfile | None]:
    """The bang-bang phase-plane profile of every segment (None for a segment that stands
    still), by a backward and a forward pass over all segments at once, on
    :data:`GRID_INTERVALS` times ``resolution`` intervals, with x = t_dot^2 at most ``caps``
    (S, grid points) as well as the limits ``vmax`` rad/s and ``amax`` rad/s^2 (14,): one
    round of :meth:`PhasePlane.profiles`."""
    return phase_plane(splines, vmax, amax, period, resolution).profiles(caps)


def _derivatives(
    splines: list[JointSpline], grids: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """q' and q'' at the grid points (each (S, n + 1, 14)) and at the points
    :data:`CHECK_SHARES` along each interval (each (S, n, shares, 14)), one spline call per
    segment."""
    n = grids.shape[1] - 1
    shares = np.asarray(CHECK_SHARES)
    inside = grids[:, :-1, None] + np.diff(grids, axis=1)[:, :, None] * shares  # (S, n, L)
    d1 = np.empty((len(splines), n + 1, JOINT_COUNT))
    d2 = np.empty_like(d1)
    e1 = np.empty((*inside.shape, JOINT_COUNT))
    e2 = np.empty_like(e1)
    for i, spline in enumerate(splines):
        at = spline.knots[0] + np.concatenate([grids[i], inside[i].ravel()])
        _, first, second = spline(at)
        d1[i], d2[i] = first[: n + 1], second[: n + 1]
        e1[i] = first[n + 1 :].reshape(n, shares.size, JOINT_COUNT)
        e2[i] = second[n + 1 :].reshape(n, shares.size, JOINT_COUNT)
    return d1, d2, e1, e2


def _speed_bounds(
    splines: list[JointSpline],
    grids: np.ndarray,
    d1: np.ndarray,
    d2: np.ndarray,
    vmax: np.ndarray,
    amax: np.ndarray,
    period: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Bounds of x = t_dot^2 (each (S, n + 1)) at the grid points: the maximum velocity curve
    capped by :data:`FASTEST_SEGMENT_S`, and the knots' kinks' caps."""
    spans = np.array([s.knots[-1] - s.knots[0] for s in splines])
    cap = (spans / FASTEST_SEGMENT_S) ** 2
    mvc = np.minimum(_max_velocity_curve(d1, d2, vmax, amax), cap[:, None])
    kinks = np.stack(
        [_kink_caps(spline, grids[i], amax, period) for i, spline in enumerate(splines)]
    )
    return mvc, kinks


def _step_bounds(
    grids: np.ndarray, e1: np.ndarray, e2: np.ndarray, vmax: np.ndarray, amax: np.ndarray
) -> tuple[Bounds, Bounds]:
    """The limits on every interval as bounds of each pass's step: backward, of y = x_i in
    z = x_{i+1}; forward, of y = x_{i+1} in z = x_i.

    On interval i, x is linear in t and u = (x_{i+1} - x_i) h; at the point a share lam of the
    way along it, |q' u + q'' ((1 - lam) x_i + lam x_{i+1})| <= a and
    ((1 - lam) x_i + lam x_{i+1}) q'^2 <= v^2."""
    segments, steps = e1.shape[:2]
    shape = (steps, segments, 2 * e1.shape[2] * e1.shape[3])  # step-major: contiguous rows
    back_p, back_q, ahead_p, ahead_q = (np.empty(shape) for _ in range(4))
    compiled("phase_passes").step_bounds(
        grids, e1, e2, vmax, amax, CHECK_SHARE_ARRAY, back_p, back_q, ahead_p, ahead_q
    )
    return (back_p, back_q), (ahead_p, ahead_q)


def _backward_pass(back: Bounds, mvc: np.ndarray, floor: np.ndarray) -> np.ndarray:
    """The largest x (S, n + 1) at each grid point from which rest at the end can still be
    reached, under ``mvc`` and above ``floor`` (both (S, n + 1)); 0 at both ends.

    The bound of each step is concave in z: if its active piece rises at z = reach_{i+1}, that
    is the maximum; otherwise the maximum is sought on :data:`BACKWARD_CANDIDATES` values of z.
    """
    reach = mvc.copy()
    compiled("phase_passes").backward_pass(*back, floor, BACKWARD_TRIES, reach)
    return reach


def _forward_pass(ahead: Bounds, reach: np.ndarray, floor: np.ndarray) -> np.ndarray:
    """The largest x (S, n + 1) reachable from rest at the start under the backward pass's
    ``reach`` and above ``floor`` (both (S, n + 1)): the bang-bang profile."""
    x = reach.copy()
    compiled("phase_passes").forward_pass(*ahead, floor, x)
    return x


def _max_velocity_curve(
    d1: np.ndarray, d2: np.ndarray, vmax: np.ndarray, amax: np.ndarray
) -> np.ndarray:
    """Largest x = t_dot^2 (...,) at path points with q' d1 and q'' d2 (..., 14).

    Velocity: ``|q'_j| t_dot <= v_j``. Acceleration: some u has ``|q'_j u + q''_j x| <= a_j``
    for all j, i.e. for every pair of joints the lower bound of u from one stays under the
    upper bound from the other: ``(B_j - B_k) x <= A_j + A_k`` with ``A = a / |q'|`` and
    ``B = -q'' / q'``; a joint with ``q' = 0`` needs ``|q''| x <= a``.
    """
    speed = np.abs(d1)
    moving = speed > 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        velocity = np.where(moving, (vmax / np.where(moving, speed, 1.0)) ** 2, np.inf).min(-1)
        A = np.where(moving, amax / np.where(moving, speed, 1.0), 0.0)
        B = np.where(moving, -d2 / np.where(moving, d1, 1.0), 0.0)
        gap = B[..., :, None] - B[..., None, :]
        pair = np.where(
            (gap > 0.0) & moving[..., :, None] & moving[..., None, :],
            (A[..., :, None] + A[..., None, :]) / np.where(gap > 0.0, gap, 1.0),
            np.inf,
        ).min(axis=(-1, -2))
        curvature = np.abs(d2)
        still = np.where(
            ~moving & (curvature > 0.0), amax / np.where(curvature > 0.0, curvature, 1.0), np.inf
        ).min(-1)
    return np.minimum(np.minimum(velocity, pair), still)


def _grids(
    splines: list[JointSpline], vmax: np.ndarray, amax: np.ndarray, intervals: int
) -> np.ndarray:
    """Phase-plane grid offsets ``t - t_a`` (S, intervals + 1) of every segment.

    The grid is uniform in ``integral of (S(t) + mean S)``, with the slowness
    ``S = max_j(|q'_j| / v_j, sqrt(|q''_j| / a_j))`` (s per unit t, the least time the limits
    allow) sampled at :data:`DENSITY_SAMPLES` points: intervals take comparable times, so the grid
    is dense where the path turns fast, and at least half as dense as a uniform one elsewhere.
    """
    fraction = np.linspace(0.0, 1.0, (DENSITY_SAMPLES - 1) * intervals // GRID_INTERVALS + 1)
    levels = np.linspace(0.0, 1.0, intervals + 1)
    grids = np.empty((len(splines), intervals + 1))
    for i, spline in enumerate(splines):
        span = spline.knots[-1] - spline.knots[0]
        _, d1, d2 = spline(spline.knots[0] + span * fraction)
        slowness = np.maximum(np.abs(d1) / vmax, np.sqrt(np.abs(d2) / amax)).max(axis=1)
        density = slowness + slowness.mean()
        if not density.max() > 0.0:
            density = np.ones_like(density)
        mass = np.concatenate([[0.0], np.cumsum((density[:-1] + density[1:]) / 2)])
        grids[i] = span * np.interp(levels * mass[-1], mass, fraction)
        grids[i, 0], grids[i, -1] = 0.0, span
    return grids


def _kink_caps(
    spline: JointSpline, grid: np.ndarray, amax: np.ndarray, period: float
) -> np.ndarray:
    """Cap (GRID_INTERVALS + 1,) of x = t_dot^2 at the grid points next to the spline's knots.

    The spline is C2, so its third derivative jumps at a knot by some d_j (rad per unit t^3),
    and the joint's jerk by ``d_j t_dot^3``: a kink of the acceleration. With the kink at ``c``
    between two samples ``h`` apart, the interval's mean acceleration differs from the mean of
    its two sampled accelerations by ``|d_j| t_dot^3 c (h - c) / (2 h)``, so it leaves their
    range by at most ``|d_j| t_dot^3 h / 8`` (kink halfway). Keeping that under
    :data:`KINK_SHARE` of ``a_j`` gives ``t_dot^3 <= 8 KINK_SHARE a_j / (h |d_j|)``, with
    ``h = min(period, KINK_PERIOD_S)``.
    """
    c = spline.coefficients
    h = np.diff(spline.knots)[:, None]
    left = (6 * c[:-1, 3] + 24 * c[:-1, 4] + 60 * c[:-1, 5]) / h[:-1] ** 3
    right = 6 * c[1:, 3] / h[1:] ** 3
    jump = np.abs(right - left)  # (K - 2, 14)
    step = min(period, KINK_PERIOD_S)
    with np.errstate(divide="ignore"):
        cap = ((8.0 * KINK_SHARE * amax / (step * jump)) ** (2.0 / 3.0)).min(axis=1)
    where = np.searchsorted(grid, spline.knots[1:-1] - spline.knots[0])
    caps = np.full(grid.shape, np.inf)
    np.minimum.at(caps, where, cap)
    np.minimum.at(caps, np.maximum(where - 1, 0), cap)
    return caps


__all__ = [
    "BACKWARD_CANDIDATES",
    "CHECK_SHARES",
    "CHECK_SHARE_ARRAY",
    "DENSITY_SAMPLES",
    "FASTEST_SEGMENT_S",
    "GRID_INTERVALS",
    "KINK_PERIOD_S",
    "KINK_SHARE",
    "SPEED_FLOOR_SHARE",
    "Bounds",
    "PhasePlane",
    "PhaseProfile",
    "phase_plane",
    "profiles",
]
