"""The time law's phase-plane passes, compiled: the backward and the forward pass of
:mod:`twinarm.planner._phase_profile` over every segment at once, and their step bounds.

Each step ``i`` of a pass bounds the next grid point's ``y = x`` by ``y <= P + Q z`` from the
other end's ``z``: ``P`` and ``Q`` step-major, each (n, S, M) (steps, segments, constraints).
Minima and maxima propagate nan as numpy's do, and a tie takes the first constraint, as
``argmin`` does, so the passes give numpy's bits.
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import callee, kernel


@callee
def least(a, b):
    """``np.minimum(a, b)``: nan if either is."""
    if math.isnan(a) or math.isnan(b):
        return math.nan
    return a if a <= b else b


@callee
def most(a, b):
    """``np.maximum(a, b)``: nan if either is."""
    if math.isnan(a) or math.isnan(b):
        return math.nan
    return a if a >= b else b


@callee
def bound_at(p, q, i, s, z):
    """The least bound ``min over m of P[i, s, m] + Q[i, s, m] z`` and the first m that gives
    it (nan counts as least, as in ``argmin``)."""
    best = p[i, s, 0] + q[i, s, 0] * z
    active = 0
    for m in range(1, p.shape[2]):
        if math.isnan(best):
            break
        value = p[i, s, m] + q[i, s, m] * z
        if value < best or math.isnan(value):
            best, active = value, m
    return best, active


@callee
def upper_bound(c, e, limit):
    """The constraint ``|c y + e z| <= limit`` as ``y <= P + Q z``: (P, Q); without y
    (c = 0), P = inf and Q = 0 (signed as numpy's ``-sign(c) * e * 0``)."""
    if c != 0.0:
        inverse = 1.0 / abs(c)
        p = limit * inverse
    else:
        inverse = 0.0
        p = math.inf
    if math.isnan(c):
        sign = math.nan
    elif c > 0.0:
        sign = 1.0
    elif c < 0.0:
        sign = -1.0
    else:
        sign = 0.0
    return p, -sign * e * inverse


@kernel(
    "void(float64[:, :], float64[:, :, :, :], float64[:, :, :, :], float64[:], float64[:],"
    " float64[:], float64[:, :, :], float64[:, :, :], float64[:, :, :], float64[:, :, :])"
)
def step_bounds(grids, e1, e2, vmax, amax, shares, back_p, back_q, ahead_p, ahead_q):
    """Both passes' step bounds (out, each (n, S, M), M = L 2J) from the grid offsets
    (S, n + 1), q' e1 and q'' e2 (each (S, n, L, J)) at the ``shares`` (L,) along each interval
    and the limits vmax, amax (J,). Bound ``2 J l + j`` is joint j's acceleration at share l,
    ``2 J l + J + j`` its velocity; backward in ``z = x_{i+1}``, forward in ``z = x_i``."""
    segments, steps, points, joints = e1.shape
    for s in range(segments):
        for i in range(steps):
            h = 0.5 / (grids[s, i + 1] - grids[s, i])
            for point in range(points):
                lam = shares[point]
                early = 1.0 - lam
                for j in range(joints):
                    d1, d2 = e1[s, i, point, j], e2[s, i, point, j]
                    lower = early * d2 - h * d1
                    upper = h * d1 + lam * d2
                    ratio = vmax[j] / abs(d1)
                    speed = ratio * ratio
                    m = point * 2 * joints + j
                    back_p[i, s, m], back_q[i, s, m] = upper_bound(lower, upper, amax[j])
                    ahead_p[i, s, m], ahead_q[i, s, m] = upper_bound(upper, lower, amax[j])
                    m += joints
                    back_p[i, s, m], back_q[i, s, m] = upper_bound(early, lam, speed)
                    ahead_p[i, s, m], ahead_q[i, s, m] = upper_bound(lam, early, speed)


@kernel("void(float64[:, :, :], float64[:, :, :], float64[:, :], float64[:], float64[:, :])")
def backward_pass(back_p, back_q, floor, tries, reach):
    """The backward pass in place: ``reach`` (S, n + 1) holds the maximum velocity curve on
    entry and the largest x from which rest at the end can still be reached on return, above
    ``floor`` (S, n + 1); 0 at both ends. Where the active bound of some segment falls with z,
    every segment's step takes the best of z times each of ``tries`` (C,) instead."""
    segments, points = reach.shape
    y = np.empty(segments)
    for s in range(segments):
        reach[s, points - 1] = 0.0
    for i in range(points - 2, 0, -1):
        falling = False
        for s in range(segments):
            y[s], active = bound_at(back_p, back_q, i, s, reach[s, i + 1])
            if back_q[i, s, active] < 0.0:
                falling = True
        if falling:
            for s in range(segments):
                z = reach[s, i + 1]
                best = math.nan
                for c in range(tries.size):
                    value, _ = bound_at(back_p, back_q, i, s, z * tries[c])
                    best = value if c == 0 else most(best, value)
                y[s] = best
        for s in range(segments):
            reach[s, i] = least(reach[s, i], most(y[s], floor[s, i]))
    for s in range(segments):
        reach[s, 0] = 0.0


@kernel("void(float64[:, :, :], float64[:, :, :], float64[:, :], float64[:, :])")
def forward_pass(ahead_p, ahead_q, floor, x):
    """The forward pass in place: ``x`` (S, n + 1) holds the backward pass's reach on entry and
    the largest x reachable from rest at the start on return, above ``floor`` (S, n + 1)."""
    segments, points = x.shape
    for i in range(points - 2):
        for s in range(segments):
            y, _ = bound_at(ahead_p, ahead_q, i, s, x[s, i])
            x[s, i + 1] = least(x[s, i + 1], most(y, floor[s, i + 1]))


__all__ = [
    "backward_pass",
    "bound_at",
    "forward_pass",
    "least",
    "most",
    "step_bounds",
    "upper_bound",
]
