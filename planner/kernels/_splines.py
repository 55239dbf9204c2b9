"""The time law's joint splines, compiled: a piecewise quintic of every joint, and its first
two derivatives, at many times (:class:`twinarm.planner._joint_spline.JointSpline`).

Piece i, between ``knots[i]`` and ``knots[i + 1]`` (``h`` apart), is
``sum_j c[i, j] u^j`` in ``u = (t - knots[i]) / h``, by Horner's rule, in numpy's order of
operations (the same bits).
"""

from __future__ import annotations

import math

from ._jit import callee, kernel


@callee
def piece(knots, t):
    """The piece holding ``t``: ``searchsorted(knots, t, "right") - 1`` clipped to the pieces
    (nan, which numpy sorts last, takes the last piece)."""
    pieces = knots.size - 1
    if math.isnan(t):
        return pieces - 1
    lo, hi = 0, knots.size  # the first knot above t is in [lo, hi]
    while lo < hi:
        mid = (lo + hi) // 2
        if knots[mid] <= t:
            lo = mid + 1
        else:
            hi = mid
    return min(max(lo - 1, 0), pieces - 1)


@kernel(
    "void(float64[:], float64[:, :, :], float64[:], float64[:, :], float64[:, :], float64[:, :])"
)
def quintic(knots, coefficients, t, q, dq, ddq):
    """Values q, first derivatives dq and second derivatives ddq (each out (N, J)) at times t
    (N,) of the spline with knots (K,) and coefficients (K - 1, 6, J)."""
    for n in range(t.size):
        k = piece(knots, t[n])
        h = knots[k + 1] - knots[k]
        u = (t[n] - knots[k]) / h
        hh = h * h
        for j in range(coefficients.shape[2]):
            c0, c1, c2 = coefficients[k, 0, j], coefficients[k, 1, j], coefficients[k, 2, j]
            c3, c4, c5 = coefficients[k, 3, j], coefficients[k, 4, j], coefficients[k, 5, j]
            q[n, j] = c0 + u * (c1 + u * (c2 + u * (c3 + u * (c4 + u * c5))))
            d = c1 + u * (2.0 * c2 + u * (3.0 * c3 + u * (4.0 * c4 + u * 5.0 * c5)))
            dd = 2.0 * c2 + u * (6.0 * c3 + u * (12.0 * c4 + u * 20.0 * c5))
            dq[n, j] = d / h
            ddq[n, j] = dd / hh


__all__ = ["piece", "quintic"]
