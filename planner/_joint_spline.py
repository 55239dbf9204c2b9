"""The time law's path: a C2 quintic spline of ``q(t)`` on each segment, from one call of the
path (it is expensive), which is all the time law uses of the path afterwards."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ._layout import JOINT_COUNT
from .kernels import compiled, writable

KNOTS_PER_SEGMENT = 24
"""Knots of the path spline on each segment."""
DIFFERENCE_STEP = 1e-5
"""Step of the central differences of q(t), as a fraction of the segment's span in t."""

PathFunction = Callable[[np.ndarray], np.ndarray]
"""Maps sorted conditional times t (N,) to joint values q (N, 14), rad."""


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
        t = np.asarray(t, dtype=float)
        shape = (t.shape[0], self.coefficients.shape[2])
        q, dq, ddq = np.empty(shape), np.empty(shape), np.empty(shape)
        compiled("splines").quintic(
            writable(self.knots), writable(self.coefficients), writable(t), q, dq, ddq
        )
        return q, dq, ddq


def path_splines(path: PathFunction, breakpoints: np.ndarray, resolution: int) -> list[JointSpline]:
    """The C2 quintic spline of the path on each segment between ``breakpoints`` (K,), from one
    call of ``path``.

    Knots: :data:`KNOTS_PER_SEGMENT` (times ``resolution``) uniform per segment; q' and q'' by
    central differences of step :data:`DIFFERENCE_STEP` times the span, taken just inside the
    segment at its ends (the path has corners there); q at the ends is the path's own value.
    """
    a, b = breakpoints[:-1, None], breakpoints[1:, None]  # (S, 1)
    fraction = np.linspace(0.0, 1.0, (KNOTS_PER_SEGMENT - 1) * resolution + 1)
    knots = a + (b - a) * fraction  # (S, K)
    h = DIFFERENCE_STEP * (b - a)
    inner = np.clip(knots, a + h, b - h)
    times = np.concatenate([(inner - h).ravel(), inner.ravel(), (inner + h).ravel(), breakpoints])
    order = np.argsort(times, kind="stable")
    values = np.empty((times.size, JOINT_COUNT))
    values[order] = path(times[order])
    count = knots.size
    shape = (*knots.shape, JOINT_COUNT)
    before = values[:count].reshape(shape)
    at = values[count : 2 * count].reshape(shape).copy()
    after = values[2 * count : 3 * count].reshape(shape)
    ends = values[3 * count :]
    at[:, 0], at[:, -1] = ends[:-1], ends[1:]
    hh = h[:, :, None]
    d1 = (after - before) / (2.0 * hh)
    d2 = (after - 2.0 * values[count : 2 * count].reshape(shape) + before) / hh**2
    return [JointSpline.through(knots[s], at[s], d1[s], d2[s]) for s in range(knots.shape[0])]


__all__ = [
    "DIFFERENCE_STEP",
    "KNOTS_PER_SEGMENT",
    "JointSpline",
    "PathFunction",
    "path_splines",
]
