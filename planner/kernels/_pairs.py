"""A scene's primitives and every checked pair's surface gap, compiled, at many configurations.

Layouts (coordinate first, as :class:`~twinarm.planner._scene.Geometry` holds them): capsule
ends ``cap_a`` and directions ``cap_d`` (3, C, N), box centres ``box_c`` (3, X, N) and axes
``box_r`` (3, 3, X, N). A scene's checked pairs are the rows of ``pairs`` (P, 4): the group
(:data:`CC` ... :data:`XX`), the group's first and second primitive, and the pair's row in the
gap array.
"""

from __future__ import annotations

import math

import numpy as np

from ._chains import FRAMES, arm_chain
from ._gaps import (
    BOX_EDGE_ENDS,
    SCRATCH,
    along,
    apply,
    box_box,
    box_plane,
    difference,
    segment_box,
    segment_plane,
    segment_segment,
    to_frame,
)
from ._jit import callee, kernel

CC, CP, CX, XP, XX = range(5)
"""Pair groups: capsule-capsule, capsule-plane, capsule-box, box-plane, box-box."""
EDGE_ENDS = np.ascontiguousarray(BOX_EDGE_ENDS)
"""Shape (12, 2, 3): the unit box's edges (:data:`._gaps.BOX_EDGE_ENDS`), as the kernels read
them (a global array is frozen into the compiled code)."""


@kernel(
    "void(float64[:, :], float64[:, :, :], float64[:, :, :], int64[:], int64[:, :],"
    " float64[:, :, :], int64[:], float64[:, :, :], int64, float64[:, :, :], float64[:, :, :],"
    " float64[:, :, :], float64[:, :, :, :])"
)
def primitives(
    q,
    constants,
    bases,
    cap_arm,
    cap_frames,
    cap_offsets,
    box_arm,
    box_pose,
    flange,
    cap_a,
    cap_d,
    box_c,
    box_r,
):
    """The world-frame primitives at configurations q (N, 14) rad: both chains (constants
    (2, 7, 5), bases (2, 3, 4)) frame by frame, then each capsule's ends (offsets (C, 2, 3) in
    the frames cap_frames (C, 2) of arm cap_arm (C,), -1: static, the offsets are world points)
    and each box's pose (box_pose (X, 3, 4) in the ``flange`` frame of arm box_arm, or the
    world frame)."""
    chain = np.empty((2, FRAMES, 3, 4))
    joints = constants.shape[1]
    for n in range(q.shape[0]):
        for m in range(2):
            arm_chain(q, n, m * joints, constants[m], bases[m], chain[m])
        # The arrays are indexed here, not passed to a function per body (a reference count
        # per array and call would cost more than the arithmetic).
        for c in range(cap_arm.size):
            m = cap_arm[c]
            for e in range(2):
                x, y, z = cap_offsets[c, e, 0], cap_offsets[c, e, 1], cap_offsets[c, e, 2]
                if m >= 0:
                    f = cap_frames[c, e]
                    x, y, z = (
                        (chain[m, f, 0, 0] * x + chain[m, f, 0, 1] * y + chain[m, f, 0, 2] * z)
                        + chain[m, f, 0, 3],
                        (chain[m, f, 1, 0] * x + chain[m, f, 1, 1] * y + chain[m, f, 1, 2] * z)
                        + chain[m, f, 1, 3],
                        (chain[m, f, 2, 0] * x + chain[m, f, 2, 1] * y + chain[m, f, 2, 2] * z)
                        + chain[m, f, 2, 3],
                    )
                if e == 0:
                    cap_a[0, c, n], cap_a[1, c, n], cap_a[2, c, n] = x, y, z
                else:
                    cap_d[0, c, n] = x - cap_a[0, c, n]
                    cap_d[1, c, n] = y - cap_a[1, c, n]
                    cap_d[2, c, n] = z - cap_a[2, c, n]
        for b in range(box_arm.size):
            m = box_arm[b]
            for i in range(3):
                if m < 0:
                    box_c[i, b, n] = box_pose[b, i, 3]
                    for j in range(3):
                        box_r[i, j, b, n] = box_pose[b, i, j]
                    continue
                box_c[i, b, n] = (
                    chain[m, flange, i, 0] * box_pose[b, 0, 3]
                    + chain[m, flange, i, 1] * box_pose[b, 1, 3]
                    + chain[m, flange, i, 2] * box_pose[b, 2, 3]
                ) + chain[m, flange, i, 3]
                for j in range(3):
                    box_r[i, j, b, n] = (
                        chain[m, flange, i, 0] * box_pose[b, 0, j]
                        + chain[m, flange, i, 1] * box_pose[b, 1, j]
                    ) + chain[m, flange, i, 2] * box_pose[b, 2, j]


@callee
def capsule_capsule(a1, d1, r1, a2, d2, r2):
    """Two capsules (first end, direction to the other, radius): (surface gap, the two closest
    surface points)."""
    distance, _, _, a, b = segment_segment(a1, d1, a2, d2)
    towards = _toward(a, b, distance)
    return distance - (r1 + r2), along(a, r1, towards), along(b, -r2, towards)


@callee
def capsule_plane(a1, d1, r1, normal, offset):
    """A capsule against the half-space ``n . x <= offset``: (surface gap, the capsule's point
    nearest the boundary, its projection on the boundary)."""
    distance, a, b = segment_plane(a1, d1, normal, offset)
    return distance - r1, along(a, -r1, normal), b


@callee
def capsule_box(a1, d1, r1, centre, rotation, half, scratch):
    """A capsule against a box (centre, rotation (3, 3) columns its axes, half sizes): (surface
    gap, the two closest surface points, world frame)."""
    p = to_frame(rotation, difference(a1, centre))
    d = to_frame(rotation, d1)
    distance, a, b = segment_box(p, d, half, scratch)
    a = along(apply(rotation, a), 1.0, centre)
    b = along(apply(rotation, b), 1.0, centre)
    return distance - r1, along(a, r1, _toward(a, b, distance)), b


@callee
def _toward(a, b, distance):
    """The unit vector from a to b, their distance ``distance`` apart (b - a where it is 0)."""
    size = abs(distance)
    safe = size if size > 0 else 1.0
    return ((b[0] - a[0]) / safe, (b[1] - a[1]) / safe, (b[2] - a[2]) / safe)


@kernel(
    "void(int64[:, :], float64[:, :, :], float64[:, :, :], float64[:, :, :],"
    " float64[:, :, :, :], float64[:], float64[:, :], float64[:, :], float64[:],"
    " float64[:, :], float64[:, :, :, :])"
)
def pair_gaps(
    pairs,
    cap_a,
    cap_d,
    box_c,
    box_r,
    cap_radius,
    box_half,
    plane_normal,
    plane_offset,
    out,
    points,
):
    """Every pair's surface gap at every configuration: out (P, N) at row ``pairs[k, 3]``;
    where points (K, N, 2, 3) has rows (K > 0), also the two closest surface points of pair
    k, world frame, in the group's order. The primitives are read here, in the loop, not
    passed to a function per pair (which would cost a reference count per array)."""
    scratch = np.empty(SCRATCH)
    keep = points.shape[0] > 0
    for n in range(out.shape[1]):
        for k in range(pairs.shape[0]):
            group, i, j = pairs[k, 0], pairs[k, 1], pairs[k, 2]
            a1 = d1 = (0.0, 0.0, 0.0)
            r1 = 0.0
            if group in (CC, CP, CX):
                a1 = (cap_a[0, i, n], cap_a[1, i, n], cap_a[2, i, n])
                d1 = (cap_d[0, i, n], cap_d[1, i, n], cap_d[2, i, n])
                r1 = cap_radius[i]
            if group == CC:
                a2 = (cap_a[0, j, n], cap_a[1, j, n], cap_a[2, j, n])
                d2 = (cap_d[0, j, n], cap_d[1, j, n], cap_d[2, j, n])
                gap, a, b = capsule_capsule(a1, d1, r1, a2, d2, cap_radius[j])
            elif group == CP:
                normal = (plane_normal[0, j], plane_normal[1, j], plane_normal[2, j])
                gap, a, b = capsule_plane(a1, d1, r1, normal, plane_offset[j])
            elif group == XP:
                normal = (plane_normal[0, j], plane_normal[1, j], plane_normal[2, j])
                centre = (box_c[0, i, n], box_c[1, i, n], box_c[2, i, n])
                half = (box_half[0, i], box_half[1, i], box_half[2, i])
                gap, a, b = box_plane(centre, box_r[:, :, i, n], half, normal, plane_offset[j])
            elif group == CX:
                centre = (box_c[0, j, n], box_c[1, j, n], box_c[2, j, n])
                half = (box_half[0, j], box_half[1, j], box_half[2, j])
                gap, a, b = capsule_box(a1, d1, r1, centre, box_r[:, :, j, n], half, scratch)
            else:
                gap, a, b = box_box(
                    (box_c[0, i, n], box_c[1, i, n], box_c[2, i, n]),
                    box_r[:, :, i, n],
                    (box_half[0, i], box_half[1, i], box_half[2, i]),
                    (box_c[0, j, n], box_c[1, j, n], box_c[2, j, n]),
                    box_r[:, :, j, n],
                    (box_half[0, j], box_half[1, j], box_half[2, j]),
                    EDGE_ENDS,
                    scratch,
                )
            out[pairs[k, 3], n] = gap
            if keep:
                for c in range(3):
                    points[k, n, 0, c] = a[c]
                    points[k, n, 1, c] = b[c]


@kernel(
    "void(int64[:, :], float64[:, :, :], float64[:, :, :], float64[:, :, :],"
    " float64[:, :, :, :], float64[:], float64[:, :], float64[:, :], float64[:], float64[:],"
    " float64[:])"
)
def lower_bounds(
    pairs,
    cap_a,
    cap_d,
    box_c,
    box_r,
    cap_radius,
    box_half,
    plane_normal,
    plane_offset,
    spread,
    out,
):
    """Per pair (a row of ``pairs``; out (P,) at its row): a lower bound of its gap anywhere on
    the motion whose samples' primitives are given, each body's points straying at most
    ``spread`` (B,: capsules, boxes, planes) from some sample: the distance between the two
    bodies' bounding boxes over the samples, grown by radius and spread (-inf where they
    overlap), or a box's height above a half-space."""
    caps, boxes, count = cap_a.shape[1], box_c.shape[1], cap_a.shape[2]
    lo = np.empty((3, caps + boxes))
    hi = np.empty((3, caps + boxes))
    for c in range(caps):
        grow = cap_radius[c] + spread[c]
        for i in range(3):
            least, most = math.inf, -math.inf
            for n in range(count):
                a = cap_a[i, c, n]
                b = a + cap_d[i, c, n]
                least, most = min(least, a, b), max(most, a, b)
            lo[i, c], hi[i, c] = least - grow, most + grow
    for x in range(boxes):
        grow = spread[caps + x]
        for i in range(3):
            least, most = math.inf, -math.inf
            for n in range(count):
                extent = (
                    abs(box_r[i, 0, x, n]) * box_half[0, x]
                    + abs(box_r[i, 1, x, n]) * box_half[1, x]
                ) + abs(box_r[i, 2, x, n]) * box_half[2, x]
                least = min(least, box_c[i, x, n] - extent)
                most = max(most, box_c[i, x, n] + extent)
            lo[i, caps + x], hi[i, caps + x] = least - grow, most + grow
    for k in range(pairs.shape[0]):
        group, i, j, at = pairs[k, 0], pairs[k, 1], pairs[k, 2], pairs[k, 3]
        first = i if group in (CC, CP, CX) else caps + i
        if group in (CP, XP):
            height, reach = -plane_offset[j], 0.0
            for a in range(3):
                centre = (lo[a, first] + hi[a, first]) / 2
                height += plane_normal[a, j] * centre
                reach += abs(plane_normal[a, j]) * (hi[a, first] - lo[a, first]) / 2
            out[at] = height - reach
            continue
        second = j if group == CC else caps + j
        squared = 0.0
        for a in range(3):
            apart = max(lo[a, second] - hi[a, first], lo[a, first] - hi[a, second], 0.0)
            squared += apart * apart
        distance = math.sqrt(squared)
        out[at] = distance if distance > 0.0 else -math.inf


@kernel("void(float64[:, :, :, :], float64[:, :], float64[:, :], float64[:, :])")
def axis_distances(p, distance, s, t):
    """The paper's 16 axis pairs of characteristic points p (N, 2, 5, 3): segment i of arm 1
    against segment j of arm 2 (pair ``4 i + j``): distances and the closest points'
    parameters s, t, each out (16, N)."""
    links = p.shape[2] - 1
    for n in range(p.shape[0]):
        for i in range(links):
            p1 = (p[n, 0, i, 0], p[n, 0, i, 1], p[n, 0, i, 2])
            d1 = difference((p[n, 0, i + 1, 0], p[n, 0, i + 1, 1], p[n, 0, i + 1, 2]), p1)
            for j in range(links):
                p2 = (p[n, 1, j, 0], p[n, 1, j, 1], p[n, 1, j, 2])
                d2 = difference((p[n, 1, j + 1, 0], p[n, 1, j + 1, 1], p[n, 1, j + 1, 2]), p2)
                k = links * i + j
                distance[k, n], s[k, n], t[k, n], _, _ = segment_segment(p1, d1, p2, d2)


@kernel(
    "void(float64[:, :], float64[:, :], float64[:, :], float64[:, :], float64[:], float64[:],"
    " float64[:])"
)
def segment_distances(p1, q1, p2, q2, distance, s, t):
    """Segments p1[k]-q1[k] and p2[k]-q2[k] (each (M, 3)): distance, s, t (each out (M,))."""
    for k in range(p1.shape[0]):
        a1 = (p1[k, 0], p1[k, 1], p1[k, 2])
        a2 = (p2[k, 0], p2[k, 1], p2[k, 2])
        d1 = difference((q1[k, 0], q1[k, 1], q1[k, 2]), a1)
        d2 = difference((q2[k, 0], q2[k, 1], q2[k, 2]), a2)
        distance[k], s[k], t[k], _, _ = segment_segment(a1, d1, a2, d2)


__all__ = [
    "CC",
    "CP",
    "CX",
    "XP",
    "XX",
    "axis_distances",
    "lower_bounds",
    "pair_gaps",
    "primitives",
    "segment_distances",
]
