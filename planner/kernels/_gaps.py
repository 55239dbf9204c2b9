"""Exact distances between two primitives of the collision world, compiled, one pair at a time.

Points and vectors are 3-tuples of floats (model units). Distances are between the primitives'
cores (segments, boxes, half-spaces); a caller subtracts its capsules' radii to get surface
gaps. Boxes are given in their own frame (centred at the origin, axis-aligned, half sizes
``h``) except in :func:`box_box` and :func:`box_plane`.

* :func:`segment_parameters`, :func:`segment_segment`: two segments (capsule cores).
* :func:`segment_plane`: a segment and a half-space (signed: negative inside the solid).
* :func:`segment_box`: a segment and a box, signed (negative, minus the depth, when the segment
  enters the box). The squared distance of the segment's moving point to the box is convex and
  piecewise quadratic in the segment parameter, with breakpoints where a coordinate crosses a
  slab's face; it is minimised exactly on each piece. Inside the box the signed distance is
  ``max_i(|x_i| - h_i)``, convex and piecewise linear, minimised at the segment's ends or where
  two of its pieces cross.
* :func:`box_plane`: a box and a half-space (its lowest corner's height).
* :func:`box_box`: two boxes: for disjoint convex boxes the least of the 24 edge-vs-box
  distances; when they overlap, minus the least overlap over the 15 separating-axis candidates.

The functions that need room for intermediate values take a ``scratch`` array (at least
:data:`SCRATCH` floats) from their caller, so that nothing is allocated per pair.
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import callee

DEGENERATE_LENGTH2 = 1e-24
"""Squared length (model units^2) below which a segment is a point."""
TOUCHING_SQUARED = 1e-20
"""Squared distance (model units^2) at or below which a segment may touch or enter a box (a
rounding above 0 of a segment that enters): its depth inside is then computed."""
PARALLEL_TOLERANCE = 1e-12
"""|direction component| (model units) below which a segment is parallel to a slab."""
USABLE_AXIS = 1e-9
"""Length (unitless, of a cross product of unit axes) below which a separating-axis candidate
of two boxes is dropped (parallel edges)."""
SCRATCH = 32
"""Floats of scratch room :func:`segment_box` and :func:`box_box` need."""
BOX_EDGE_ENDS = np.array(
    [
        [
            [u if k == (axis + 1) % 3 else v if k == (axis + 2) % 3 else end for k in range(3)]
            for end in (-1.0, 1.0)
        ]
        for axis in range(3)
        for u in (-1.0, 1.0)
        for v in (-1.0, 1.0)
    ]
)
"""Shape (12, 2, 3): the 12 edges of the unit box [-1, 1]^3, as end points (scaled by half
sizes to get a box's edges)."""


@callee
def dot(u, v):
    """u . v, summed ``(x0 + x2) + x1``."""
    return (u[0] * v[0] + u[2] * v[2]) + u[1] * v[1]


@callee
def along(p, s, d):
    """The point ``p + s d``."""
    return (p[0] + s * d[0], p[1] + s * d[1], p[2] + s * d[2])


@callee
def difference(u, v):
    """u - v."""
    return (u[0] - v[0], u[1] - v[1], u[2] - v[2])


@callee
def apply(r, v):
    """The rotation r (3, 3 array, columns the axes) times v: v in the enclosing frame."""
    return (
        r[0, 0] * v[0] + r[0, 1] * v[1] + r[0, 2] * v[2],
        r[1, 0] * v[0] + r[1, 1] * v[1] + r[1, 2] * v[2],
        r[2, 0] * v[0] + r[2, 1] * v[1] + r[2, 2] * v[2],
    )


@callee
def to_frame(r, v):
    """The transpose of the rotation r (3, 3 array) times v: v in r's frame."""
    return (
        r[0, 0] * v[0] + r[1, 0] * v[1] + r[2, 0] * v[2],
        r[0, 1] * v[0] + r[1, 1] * v[1] + r[2, 1] * v[2],
        r[0, 2] * v[0] + r[1, 2] * v[1] + r[2, 2] * v[2],
    )


@callee
def unit_clip(x):
    """x clipped to [0, 1]."""
    return min(max(x, 0.0), 1.0)


@callee
def segment_parameters(a, b, c, e, f):
    """The parameters s, t in [0, 1] of the closest points ``p1 + s d1`` and ``p2 + t d2`` of
    segments with directions d1, d2 and ``r = p1 - p2``, from ``a = d1.d1``, ``b = d1.d2``,
    ``c = d1.r``, ``e = d2.d2``, ``f = d2.r``."""
    point1, point2 = a <= DEGENERATE_LENGTH2, e <= DEGENERATE_LENGTH2
    if point1:
        return 0.0, (0.0 if point2 else unit_clip(f / e))
    if point2:
        return unit_clip(-c / a), 0.0
    ae = a * e
    denom = ae - b * b
    s = unit_clip((b * f - c * e) / denom) if denom > DEGENERATE_LENGTH2 * max(ae, 1.0) else 0.0
    t = (b * s + f) / e
    if t < 0.0:
        return unit_clip(-c / a), 0.0
    if t > 1.0:
        return unit_clip((b - c) / a), 1.0
    return s, t


@callee
def segment_segment(p1, d1, p2, d2):
    """Segments ``p1 + s d1`` and ``p2 + t d2``, s, t in [0, 1]: (distance, s, t, closest
    point on the first, closest point on the second)."""
    r = difference(p1, p2)
    s, t = segment_parameters(dot(d1, d1), dot(d1, d2), dot(d1, r), dot(d2, d2), dot(d2, r))
    a = along(p1, s, d1)
    b = along(p2, t, d2)
    gap = difference(a, b)
    return math.sqrt(dot(gap, gap)), s, t, a, b


@callee
def segment_plane(p, d, normal, offset):
    """Segment ``p + s d`` against the half-space ``{x : n . x <= offset}`` (``normal`` unit):
    (signed distance, negative the depth inside; the segment's end nearest the boundary; its
    projection on the boundary)."""
    h0 = dot(normal, p) - offset
    h1 = h0 + dot(normal, d)
    if h1 < h0:
        a = along(p, 1.0, d)
        return h1, a, along(a, -h1, normal)
    return h0, p, along(p, -h0, normal)


@callee
def segment_box(p, d, half, scratch):
    """Segment ``p + s d`` (box frame) against the box ``|x_i| <= half_i``: (signed distance,
    negative minus the depth of the deepest point inside; the closest point on the segment; the
    closest point on the box's surface), box frame."""
    knots = scratch[0:8]
    knots[0], knots[1] = 0.0, 1.0
    for i in range(3):
        if abs(d[i]) < PARALLEL_TOLERANCE:
            knots[2 + i], knots[5 + i] = 0.0, 0.0
        else:
            knots[2 + i] = unit_clip((half[i] - p[i]) / d[i])
            knots[5 + i] = unit_clip((-half[i] - p[i]) / d[i])
    for i in range(1, 8):  # insertion sort of the eight knots
        value, j = knots[i], i - 1
        while j >= 0 and knots[j] > value:
            knots[j + 1] = knots[j]
            j -= 1
        knots[j + 1] = value
    # On each piece, each axis's term is (x_i - h_i)^2 above, (x_i + h_i)^2 below, else 0.
    candidates = scratch[8:23]
    for k in range(8):
        candidates[k] = knots[k]
    for k in range(7):
        lo, hi = knots[k], knots[k + 1]
        middle = (lo + hi) / 2
        a2, a1 = 0.0, 0.0
        for i in range(3):
            x = p[i] + middle * d[i]
            if x > half[i]:
                a2 += d[i] * d[i]
                a1 += d[i] * (p[i] - half[i])
            elif x < -half[i]:
                a2 += d[i] * d[i]
                a1 += d[i] * (p[i] + half[i])
        vertex = -a1 / a2 if a2 > 0 else lo
        candidates[8 + k] = min(max(vertex, lo), hi)
    least, s = math.inf, 0.0
    for k in range(15):
        x = along(p, candidates[k], d)
        o0 = max(abs(x[0]) - half[0], 0.0)
        o1 = max(abs(x[1]) - half[1], 0.0)
        o2 = max(abs(x[2]) - half[2], 0.0)
        squared = (o0 * o0 + o2 * o2) + o1 * o1
        if squared < least:
            least, s = squared, candidates[k]
    inside = False
    distance = math.sqrt(least)
    if least <= TOUCHING_SQUARED:
        depth, s_in = deepest(p, d, half)
        if depth < 0.0:  # some point strictly inside (robust where ``least`` rounds)
            inside, distance, s = True, depth, s_in
    on_segment = along(p, s, d)
    return distance, on_segment, box_surface_point(on_segment, half, inside)


@callee
def deepest(p, d, half):
    """Least over the segment ``p + s d`` of ``max_i(|x_i| - h_i)``, and its parameter s: at an
    end, or where two of the six lines ``+-x_i(s) - h_i`` cross."""
    slopes = (d[0], d[1], d[2], -d[0], -d[1], -d[2])
    intercepts = (
        p[0] - half[0],
        p[1] - half[1],
        p[2] - half[2],
        -p[0] - half[0],
        -p[1] - half[1],
        -p[2] - half[2],
    )
    best, best_s = math.inf, 0.0
    for k in range(17):
        if k < 2:
            s = float(k)
        else:
            i, j = _triangle_pair(k - 2)
            cross = (intercepts[j] - intercepts[i]) / (slopes[i] - slopes[j])
            s = unit_clip(cross) if math.isfinite(cross) else 0.0
        value = -math.inf
        for line in range(6):
            value = max(value, slopes[line] * s + intercepts[line])
        if value < best:
            best, best_s = value, s
    return best, best_s


@callee
def _triangle_pair(k):
    """The k-th pair (i, j), i < j < 6, in row order (numpy's ``triu_indices(6, 1)``)."""
    i = 0
    row = 5
    while k >= row:
        k -= row
        i += 1
        row -= 1
    return i, i + 1 + k


@callee
def box_surface_point(x, half, inside):
    """The point of the box ``|x_i| <= half_i``'s surface closest to x: the clamp of x outside,
    the projection on the nearest face inside."""
    if not inside:
        return (
            min(max(x[0], -half[0]), half[0]),
            min(max(x[1], -half[1]), half[1]),
            min(max(x[2], -half[2]), half[2]),
        )
    nearest, room = 0, math.inf
    for i in range(3):
        if half[i] - abs(x[i]) < room:
            nearest, room = i, half[i] - abs(x[i])
    face0 = (-half[0] if x[0] < 0 else half[0]) if nearest == 0 else x[0]
    face1 = (-half[1] if x[1] < 0 else half[1]) if nearest == 1 else x[1]
    face2 = (-half[2] if x[2] < 0 else half[2]) if nearest == 2 else x[2]
    return (face0, face1, face2)


@callee
def box_plane(center, rotation, half, normal, offset):
    """A box (``center``, ``rotation`` (3, 3 array) columns its axes, ``half``) against the
    half-space ``n . x <= offset``: (signed distance, the lowest corner's; that corner; its
    projection on the boundary)."""
    along_n = to_frame(rotation, normal)  # n in the box frame
    signed = (
        -half[0] if along_n[0] > 0 else half[0],
        -half[1] if along_n[1] > 0 else half[1],
        -half[2] if along_n[2] > 0 else half[2],
    )
    arm = apply(rotation, signed)
    corner = (center[0] + arm[0], center[1] + arm[1], center[2] + arm[2])
    height = dot(normal, corner) - offset
    return height, corner, along(corner, -height, normal)


@callee
def box_box(c1, r1, h1, c2, r2, h2, edge_ends, scratch):
    """Two boxes (centres, rotations (3, 3 arrays) whose columns are the axes, half sizes):
    (distance, minus the least separating-axis overlap when they overlap; the closest points,
    world frame); edge_ends: :data:`BOX_EDGE_ENDS`."""
    best = math.inf
    best_a = (0.0, 0.0, 0.0)
    best_b = (0.0, 0.0, 0.0)
    for swap in range(2):
        ca, ra, ha = (c2, r2, h2) if swap else (c1, r1, h1)
        cb, rb, hb = (c1, r1, h1) if swap else (c2, r2, h2)
        least = math.inf
        pa = (0.0, 0.0, 0.0)
        pb = (0.0, 0.0, 0.0)
        for e in range(12):
            start = _edge_end(edge_ends, e, 0, ca, ra, ha, cb, rb)
            end = _edge_end(edge_ends, e, 1, ca, ra, ha, cb, rb)
            distance, on_edge, on_box = segment_box(start, difference(end, start), hb, scratch)
            if distance < least:
                least, pa, pb = distance, on_edge, on_box
        if least < best:
            a = along(apply(rb, pa), 1.0, cb)
            b = along(apply(rb, pb), 1.0, cb)
            best, best_a, best_b = least, (b if swap else a), (a if swap else b)
    overlap = least_overlap(c1, r1, h1, c2, r2, h2)
    if overlap > 0:
        return -overlap, best_a, best_b
    return max(best, 0.0), best_a, best_b


@callee
def _edge_end(edge_ends, e, end, ca, ra, ha, cb, rb):
    """End ``end`` of edge e of box a (centre ca, rotation ra, half sizes ha), in the frame of
    box b (centre cb, rotation rb)."""
    local = (
        edge_ends[e, end, 0] * ha[0],
        edge_ends[e, end, 1] * ha[1],
        edge_ends[e, end, 2] * ha[2],
    )
    return to_frame(rb, difference(along(apply(ra, local), 1.0, ca), cb))


@callee
def least_overlap(c1, r1, h1, c2, r2, h2):
    """Least overlap of the two boxes' projections over the 15 separating-axis candidates
    (the 3 + 3 face normals and the 9 edge cross products): positive when they overlap."""
    centres = difference(c2, c1)
    least = math.inf
    for k in range(15):
        if k < 3:
            axis = (r1[0, k], r1[1, k], r1[2, k])
        elif k < 6:
            axis = (r2[0, k - 3], r2[1, k - 3], r2[2, k - 3])
        else:
            i, j = (k - 6) // 3, (k - 6) % 3
            u = (r1[0, i], r1[1, i], r1[2, i])
            v = (r2[0, j], r2[1, j], r2[2, j])
            axis = (
                u[1] * v[2] - u[2] * v[1],
                u[2] * v[0] - u[0] * v[2],
                u[0] * v[1] - u[1] * v[0],
            )
        length = math.sqrt(dot(axis, axis))
        if length <= USABLE_AXIS:
            continue
        unit = (axis[0] / length, axis[1] / length, axis[2] / length)
        centre = abs(dot(unit, centres))
        reach = 0.0
        for m in range(3):
            reach += h1[m] * abs(dot(unit, (r1[0, m], r1[1, m], r1[2, m])))
        for m in range(3):
            reach += h2[m] * abs(dot(unit, (r2[0, m], r2[1, m], r2[2, m])))
        least = min(least, reach - centre)
    return least


__all__ = [
    "BOX_EDGE_ENDS",
    "DEGENERATE_LENGTH2",
    "PARALLEL_TOLERANCE",
    "SCRATCH",
    "TOUCHING_SQUARED",
    "USABLE_AXIS",
    "along",
    "apply",
    "box_box",
    "box_plane",
    "box_surface_point",
    "deepest",
    "difference",
    "dot",
    "least_overlap",
    "segment_box",
    "segment_parameters",
    "segment_plane",
    "segment_segment",
    "to_frame",
    "unit_clip",
]
