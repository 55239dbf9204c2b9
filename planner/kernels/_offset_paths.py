"""The joint-limit repair's shortest path over arm-angle offsets, compiled (the per-sample
correction of :func:`twinarm.planner._limit_repair.limit_arm_angles`).

At each reference sample the arm angle is the planned one plus an offset from a grid of M
values; a path takes one offset per sample, from the offset 0 at the first sample to it at the
last, changing by a bounded number of grid steps between samples and swinging no joint by more
than a given angle; it costs each offset's size plus each change.
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import kernel


@kernel(
    "boolean(float64[:, :, :], boolean[:, :], float64[:], int64, int64[:], int64[:], float64,"
    " float64, int64[:, :])"
)
def cheapest_offsets(q, allowed, offsets, zero, lo, hi, step, swing, came_from):
    """The cheapest path; returns whether the last sample is reached at offset ``zero``.

    Args:
        q: joints at each sample and offset, (N, M, 7) rad.
        allowed: whether each offset is feasible at each sample, (N, M).
        offsets: the offsets (M,) rad; ``zero`` the index of 0 among them.
        lo, hi: the least and the most grid steps (N,) by which the offset may change into
            each sample (entry 0 unused).
        step: the grid step (rad), the cost of a change of one step.
        swing: the largest change (rad) of any joint between two samples.
        came_from: out (N, M): the offset each sample's offset is reached from (row 0: 0).
    """
    n, m = allowed.shape
    joints = q.shape[2]
    cost = np.full(m, math.inf)
    cost[zero] = 0.0
    best = np.empty(m)
    for j in range(m):
        came_from[0, j] = 0
    for k in range(1, n):
        for j in range(m):
            best[j] = math.inf
            came_from[k, j] = 0
        for shift in range(lo[k], hi[k] + 1):
            price = abs(shift) * step
            for j in range(m):
                source = j - shift
                if source < 0 or source >= m or not allowed[k, j]:
                    continue
                if not cost[source] + price < best[j]:
                    continue  # not better, whatever the joints (the test below, first)
                steady = True
                for joint in range(joints):
                    if not abs(q[k, j, joint] - q[k - 1, source, joint]) <= swing:
                        steady = False
                        break
                if not steady:
                    continue
                total = cost[source] + price
                if total < best[j]:
                    best[j] = total
                    came_from[k, j] = source
        finite = False
        for j in range(m):
            cost[j] = best[j] + abs(offsets[j])
            finite = finite or math.isfinite(cost[j])
        if not finite:
            return False
    return math.isfinite(cost[zero])


__all__ = ["cheapest_offsets"]
