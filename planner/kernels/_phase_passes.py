"""The time law's phase-plane passes, compiled: the backward and the forward pass of
:mod:`twinarm.planner._phase_profile` over every segment at once.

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


__all__ = ["backward_pass", "bound_at", "forward_pass", "least", "most"]
