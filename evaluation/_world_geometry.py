"""The checker's distance functions between segments, points, boxes and half-spaces (numpy only).

Independent of the planner by method, not only by code: where the planner solves closest-point
problems in closed form, these functions minimise a *convex* distance along a segment by
golden-section search with a certified error bound, and decide boxes against boxes by the
separating-axis test plus a search over edges.

Why golden-section search is exact enough. For a convex set C, the signed distance sd_C (the
distance outside, minus the distance to the boundary inside) is convex and 1-Lipschitz, so along
a segment P(s) = p0 + s (p1 - p0), s in [0, 1], the function f(s) = sd_C(P(s)) is convex and
Lipschitz with constant L = |p1 - p0|. Golden-section search keeps a minimiser of a convex f in
its bracket (if f(c) <= f(d) for c < d, then f >= f(d) >= f(c) right of d); after
:data:`GOLDEN_ITERATIONS` steps the bracket is :data:`GOLDEN_WIDTH` wide, so the least value found
(a real point of the segment, hence never below the true minimum) exceeds the minimum by at most
``GOLDEN_WIDTH * L``, plus rounding. The end points s = 0 and s = 1 are evaluated too, so minima at
an end point (common) come out exactly.

Shapes: points and vectors (..., 3), rotations (..., 3, 3) whose columns are the shape's axes in
the world frame, half sizes (..., 3); all broadcast against each other. Lengths in model units.
Every distance is *signed*: negative is a penetration depth.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

INVERSE_GOLDEN_RATIO = (math.sqrt(5.0) - 1.0) / 2.0
GOLDEN_ITERATIONS = 64
"""Steps of every golden-section search."""
GOLDEN_WIDTH = INVERSE_GOLDEN_RATIO**GOLDEN_ITERATIONS
"""Dimensionless (about 4e-14): final bracket width in the segment parameter, hence the bound on
(found - true) minimum as a share of the searched segment's length."""
SEGMENT_PARALLEL_TOLERANCE = 1e-12
"""Relative size (dimensionless) of the 2x2 determinant below which two segments are treated as
parallel when solving for the interior closest points (the boundary candidates are exact anyway)."""
PARALLEL_AXIS_TOLERANCE = 1e-9
"""Dimensionless: a cross product of two unit edge directions shorter than this is no separating
axis of its own (the edges are parallel; the face axes cover that case)."""


def dot(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Shape (..., 3) x (..., 3) -> (...,): the dot product over the last axis."""
    return np.sum(u * v, axis=-1)


def golden_minimum(
    f: Callable[[np.ndarray], np.ndarray], shape: tuple[int, ...]
) -> tuple[np.ndarray, np.ndarray]:
    """Least value of convex functions of s in [0, 1], one per element of ``shape``.

    Args:
        f: maps parameters (shape ``shape``) to values (same shape), element by element.
        shape: the broadcast shape of the problems.

    Returns:
        ``(value, s)``, each of ``shape``: the least value found and its parameter; the value
        exceeds the true minimum by at most ``GOLDEN_WIDTH`` times f's Lipschitz constant.
    """
    low, high = np.zeros(shape), np.ones(shape)
    c = high - INVERSE_GOLDEN_RATIO
    d = low + INVERSE_GOLDEN_RATIO
    fc, fd = f(c), f(d)
    for _ in range(GOLDEN_ITERATIONS):
        left = fc <= fd  # a minimiser lies in [low, d]
        high = np.where(left, d, high)
        low = np.where(left, low, c)
        keep = np.where(left, c, d)  # the inner point that stays, with its value
        fkeep = np.where(left, fc, fd)
        new = np.where(left, high - INVERSE_GOLDEN_RATIO * (high - low), low)
        new = np.where(left, new, low + INVERSE_GOLDEN_RATIO * (high - low))
        fnew = f(new)
        c, fc = np.where(left, new, keep), np.where(left, fnew, fkeep)
        d, fd = np.where(left, keep, new), np.where(left, fkeep, fnew)
    s_all = np.stack([np.zeros(shape), np.ones(shape), c, d], -1)
    f_all = np.stack([f(np.zeros(shape)), f(np.ones(shape)), fc, fd], -1)
    best = np.argmin(f_all, axis=-1)[..., None]
    return np.take_along_axis(f_all, best, -1)[..., 0], np.take_along_axis(s_all, best, -1)[..., 0]


def _along(p0: np.ndarray, p1: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Points p0 + s (p1 - p0): (..., 3), (..., 3), (...,) -> (..., 3)."""
    return p0 + s[..., None] * (p1 - p0)


# --- points -------------------------------------------------------------------------------------


def point_segment_distance(
    x: np.ndarray, a: np.ndarray, b: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Distance from points x to segments [a, b], exactly, by the clamped projection.

    Returns ``(distance, u)`` of the broadcast leading shape, u in [0, 1] the closest point's
    parameter (0 for a zero-length segment).
    """
    x, a, b = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (x, a, b)))
    axis = b - a
    length2 = dot(axis, axis)
    safe = np.where(length2 > 0, length2, 1.0)
    u = np.where(length2 > 0, np.clip(dot(x - a, axis) / safe, 0.0, 1.0), 0.0)
    return np.linalg.norm(x - _along(a, b, u), axis=-1), u


def point_box_signed_distance(
    x: np.ndarray, center: np.ndarray, rotation: np.ndarray, half_sizes: np.ndarray
) -> np.ndarray:
    """Signed distance from points x to boxes: (..., 3), (..., 3), (..., 3, 3), (..., 3) -> (...,).

    In the box's own axes u = R^T (x - c), the excess q = |u| - h is positive along the axes where
    x is outside; outside the distance is |max(q, 0)|, inside it is max_i q_i (<= 0).
    """
    local = np.einsum("...ji,...j->...i", rotation, np.asarray(x, dtype=float) - center)
    excess = np.abs(local) - half_sizes
    outside = np.linalg.norm(np.maximum(excess, 0.0), axis=-1)
    inside = np.minimum(np.max(excess, axis=-1), 0.0)
    return outside + inside


def point_plane_signed_distance(
    x: np.ndarray, point: np.ndarray, unit_normal: np.ndarray
) -> np.ndarray:
    """Signed distance from points x to half-spaces {y : (y - point) . n <= 0}: (...,)."""
    return dot(np.asarray(x, dtype=float) - point, unit_normal)


# --- segments -----------------------------------------------------------------------------------


def segment_segment_distance(
    p0: np.ndarray, p1: np.ndarray, q0: np.ndarray, q1: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Least distance between segments [p0, p1] and [q0, q1] (golden-section search over p's
    parameter of the exact point-segment distance, a convex function of it).

    Returns ``(distance, s, t)`` of the broadcast leading shape: the distance exceeds the true
    one by at most ``GOLDEN_WIDTH * |p1 - p0|``; s, t in [0, 1] are the parameters of the
    points found.
    """
    p0, p1, q0, q1 = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (p0, p1, q0, q1)))
    u, v, w0 = p1 - p0, q1 - q0, p0 - q0
    vv = dot(v, v)
    inverse = np.where(vv > 0, 1.0 / np.where(vv > 0, vv, 1.0), 0.0)

    def parameter_on_q(w: np.ndarray) -> np.ndarray:
        return np.clip(dot(w, v) * inverse, 0.0, 1.0)

    def distance(s: np.ndarray) -> np.ndarray:
        # The exact point-segment distance (the clamped projection) from P(s) to Q.
        w = w0 + s[..., None] * u
        return np.linalg.norm(w - parameter_on_q(w)[..., None] * v, axis=-1)

    value, s = golden_minimum(distance, p0.shape[:-1])
    return value, s, parameter_on_q(w0 + s[..., None] * u)


def _closest_on_segment(
    point: np.ndarray, origin: np.ndarray, direction: np.ndarray, length2: np.ndarray
) -> np.ndarray:
    """Clamped parameter in [0, 1] of the point of a segment closest to ``point``.

    Shapes (..., 3), (..., 3), (..., 3), (...,) -> (...,). A zero-length segment gives 0.
    """
    safe = np.where(length2 > 0, length2, 1.0)
    u = np.einsum("...k,...k->...", point - origin, direction) / safe
    return np.where(length2 > 0, np.clip(u, 0.0, 1.0), 0.0)


def segment_segment_distance_closed_form(
    p0: np.ndarray, p1: np.ndarray, q0: np.ndarray, q1: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact least distance between segments P = [p0, p1] and Q = [q0, q1].

    With P(s) = p0 + s (p1 - p0) and Q(t) = q0 + t (q1 - q0), the squared distance
    f(s, t) = |P(s) - Q(t)|^2 is a convex quadratic on the square [0, 1]^2. Its minimum is either
    the unconstrained stationary point (if that lies in the square) or lies on one of the four
    edges s = 0, s = 1, t = 0, t = 1. On each edge f is a convex quadratic in one variable, whose
    minimum over [0, 1] is the clamped projection of the fixed end point onto the other segment:
    exact, and well defined for zero-length segments (parameter 0). Parallel segments have no
    unique stationary point, but then the set of minimisers is a line meeting the boundary, so the
    edge candidates contain the minimum. The interior candidate (clamped into the square) is a
    real pair of points, so including it can only lower the result towards the true minimum.
    The result is the least of these five candidates, each evaluated as an actual point distance.

    Args:
        p0, p1, q0, q1: shape (..., 3), broadcastable, model units.

    Returns:
        ``(distance, s, t)``, each of the broadcast leading shape: the least distance and the
        parameters in [0, 1] of the closest points P(s), Q(t).
    """
    p0, p1, q0, q1 = (np.asarray(x, dtype=float) for x in (p0, p1, q0, q1))
    p0, p1, q0, q1 = np.broadcast_arrays(p0, p1, q0, q1)
    u = p1 - p0
    v = q1 - q0
    w = p0 - q0
    uu = np.einsum("...k,...k->...", u, u)
    vv = np.einsum("...k,...k->...", v, v)
    uv = np.einsum("...k,...k->...", u, v)
    uw = np.einsum("...k,...k->...", u, w)
    vw = np.einsum("...k,...k->...", v, w)

    # Interior stationary point: grad f = 0  <=>  [uu -uv; -uv vv] [s t]^T = [-uw vw]^T.
    det = uu * vv - uv * uv
    regular = det > SEGMENT_PARALLEL_TOLERANCE * uu * vv
    safe_det = np.where(regular, det, 1.0)
    s_in = np.where(regular, np.clip((uv * vw - vv * uw) / safe_det, 0.0, 1.0), 0.0)
    t_in = np.where(regular, np.clip((uu * vw - uv * uw) / safe_det, 0.0, 1.0), 0.0)

    zeros = np.zeros_like(uu)
    ones = np.ones_like(uu)
    candidates_s = [s_in, zeros, ones]
    candidates_t = [t_in]
    # Edges s = 0 and s = 1: project p0 and p1 onto Q.
    candidates_t.append(_closest_on_segment(p0, q0, v, vv))
    candidates_t.append(_closest_on_segment(p1, q0, v, vv))
    # Edges t = 0 and t = 1: project q0 and q1 onto P.
    candidates_s.append(_closest_on_segment(q0, p0, u, uu))
    candidates_s.append(_closest_on_segment(q1, p0, u, uu))
    candidates_t.extend([zeros, ones])

    s_all = np.stack(candidates_s, -1)
    t_all = np.stack(candidates_t, -1)
    gap = (
        p0[..., None, :]
        + s_all[..., None] * u[..., None, :]
        - q0[..., None, :]
        - t_all[..., None] * v[..., None, :]
    )
    dist = np.sqrt(np.einsum("...ck,...ck->...c", gap, gap))
    best = np.argmin(dist, axis=-1)[..., None]
    return (
        np.take_along_axis(dist, best, -1)[..., 0],
        np.take_along_axis(s_all, best, -1)[..., 0],
        np.take_along_axis(t_all, best, -1)[..., 0],
    )


def segment_box_signed_distance(
    p0: np.ndarray,
    p1: np.ndarray,
    center: np.ndarray,
    rotation: np.ndarray,
    half_sizes: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Least signed distance from the points of segments [p0, p1] to boxes (golden-section search
    of the convex signed distance along the segment); negative: the depth of the deepest point.

    Returns ``(distance, s)``; the distance exceeds the true one by at most
    ``GOLDEN_WIDTH * |p1 - p0|``.
    """
    arrays = (np.asarray(v, dtype=float) for v in (p0, p1, center, half_sizes))
    p0, p1, center, half_sizes = arrays
    shape = np.broadcast_shapes(
        p0.shape[:-1], p1.shape[:-1], center.shape[:-1], rotation.shape[:-2], half_sizes.shape[:-1]
    )
    # In the box's axes the segment is local0 + s * local_step; the box is centred, axis-aligned.
    local0 = np.einsum("...ji,...j->...i", rotation, p0 - center)
    local_step = np.einsum("...ji,...j->...i", rotation, p1 - p0)

    def signed(s: np.ndarray) -> np.ndarray:
        excess = np.abs(local0 + s[..., None] * local_step) - half_sizes
        outside = np.linalg.norm(np.maximum(excess, 0.0), axis=-1)
        return outside + np.minimum(np.max(excess, axis=-1), 0.0)

    return golden_minimum(signed, shape)


def segment_plane_signed_distance(
    p0: np.ndarray, p1: np.ndarray, point: np.ndarray, unit_normal: np.ndarray
) -> np.ndarray:
    """Least signed distance from segments to half-spaces: the signed distance is affine along a
    segment, so its least value is at an end point (exact)."""
    return np.minimum(
        point_plane_signed_distance(p0, point, unit_normal),
        point_plane_signed_distance(p1, point, unit_normal),
    )


# --- boxes --------------------------------------------------------------------------------------

_SIGNS = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)
"""The 8 corners of the unit cube [-1, 1]^3 (corner k has bit 2, 1, 0 = x, y, z positive)."""
_EDGES = np.array([(i, i | bit) for i in range(8) for bit in (4, 2, 1) if not i & bit])
"""The 12 edges of the cube as pairs of corner indices differing in one sign."""


def box_corners(center: np.ndarray, rotation: np.ndarray, half_sizes: np.ndarray) -> np.ndarray:
    """Shape (..., 8, 3): the corners of boxes, c + R (sign * h)."""
    local = _SIGNS * np.asarray(half_sizes, dtype=float)[..., None, :]
    return np.asarray(center, dtype=float)[..., None, :] + np.einsum(
        "...ij,...kj->...ki", rotation, local
    )


def box_plane_signed_distance(
    center: np.ndarray,
    rotation: np.ndarray,
    half_sizes: np.ndarray,
    point: np.ndarray,
    unit_normal: np.ndarray,
) -> np.ndarray:
    """Least signed distance from boxes to half-spaces: the least over the 8 corners (an affine
    function is least at a vertex of a polytope; exact)."""
    corners = box_corners(center, rotation, half_sizes)
    return np.min(
        point_plane_signed_distance(corners, point[..., None, :], unit_normal[..., None, :]),
        axis=-1,
    )


def _separating_axes(rotation_a: np.ndarray, rotation_b: np.ndarray) -> np.ndarray:
    """Shape (..., 15, 3): the separating-axis candidates of two boxes (3 + 3 face normals, 9
    edge-edge cross products), unit length; near-zero cross products become zero vectors."""
    faces = np.concatenate([np.swapaxes(rotation_a, -1, -2), np.swapaxes(rotation_b, -1, -2)], -2)
    ea = np.swapaxes(rotation_a, -1, -2)[..., :, None, :]
    eb = np.swapaxes(rotation_b, -1, -2)[..., None, :, :]
    cross = np.cross(ea, eb)
    cross = cross.reshape(*cross.shape[:-3], 9, 3)
    length = np.linalg.norm(cross, axis=-1, keepdims=True)
    usable = length > PARALLEL_AXIS_TOLERANCE
    cross = np.where(usable, cross / np.where(usable, length, 1.0), 0.0)
    return np.concatenate([faces, cross], -2)


def box_box_signed_distance(
    center_a: np.ndarray,
    rotation_a: np.ndarray,
    half_a: np.ndarray,
    center_b: np.ndarray,
    rotation_b: np.ndarray,
    half_b: np.ndarray,
) -> np.ndarray:
    """Signed distance between boxes, shape (...,).

    Overlap is decided by the separating-axis test over the 15 candidate axes, which is exact for
    boxes. Overlapping boxes: the least translation that separates two convex polyhedra is along
    one of those axes, so the signed distance is the largest (least negative) projected gap.
    Disjoint boxes: a closest pair can be chosen with one point on an edge of one box (the set of
    closest pairs is a polygon whose corners lie on edges of A or of B), so the distance is the
    least of the 24 edge-box distances (:func:`segment_box_signed_distance`).
    """
    center_a, half_a, center_b, half_b = (
        np.asarray(v, dtype=float) for v in (center_a, half_a, center_b, half_b)
    )
    axes = _separating_axes(rotation_a, rotation_b)  # (..., 15, 3)
    offset = dot(axes, (center_b - center_a)[..., None, :])
    radius_a = np.sum(
        half_a[..., None, :] * np.abs(np.einsum("...ki,...ij->...kj", axes, rotation_a)), -1
    )
    radius_b = np.sum(
        half_b[..., None, :] * np.abs(np.einsum("...ki,...ij->...kj", axes, rotation_b)), -1
    )
    usable = np.linalg.norm(axes, axis=-1) > 0
    projected = np.where(usable, np.abs(offset) - radius_a - radius_b, -np.inf)
    sat = np.max(projected, axis=-1)

    def edges_against(c1, r1, h1, c2, r2, h2) -> np.ndarray:
        corners = box_corners(c1, r1, h1)
        ends0, ends1 = corners[..., _EDGES[:, 0], :], corners[..., _EDGES[:, 1], :]
        d, _ = segment_box_signed_distance(
            ends0, ends1, c2[..., None, :], r2[..., None, :, :], h2[..., None, :]
        )
        return np.min(d, axis=-1)

    edges = np.minimum(
        edges_against(center_a, rotation_a, half_a, center_b, rotation_b, half_b),
        edges_against(center_b, rotation_b, half_b, center_a, rotation_a, half_a),
    )
    return np.where(sat > 0, edges, sat)


__all__ = [
    "GOLDEN_ITERATIONS",
    "GOLDEN_WIDTH",
    "INVERSE_GOLDEN_RATIO",
    "PARALLEL_AXIS_TOLERANCE",
    "SEGMENT_PARALLEL_TOLERANCE",
    "box_box_signed_distance",
    "box_corners",
    "box_plane_signed_distance",
    "dot",
    "golden_minimum",
    "point_box_signed_distance",
    "point_plane_signed_distance",
    "point_segment_distance",
    "segment_box_signed_distance",
    "segment_plane_signed_distance",
    "segment_segment_distance",
    "segment_segment_distance_closed_form",
]
