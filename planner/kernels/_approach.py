"""The verification's closest approach, compiled: one call per level of the check.

:func:`check` at depth 0 checks a motion's samples
(:func:`twinarm.planner._verification.closest_approach` says what is checked and why it is
sound): the ends, the pairs set aside by their bounding boxes, the knots of a long motion, the
least gap of each kind, and each sample interval's certificate; at depth 1, 2, ... one level
of subdivision of the intervals left uncertain. Between two calls the caller checks its
deadline. Each returns a status (:data:`OK`, :data:`END_COLLISION`, :data:`COLLISION`,
:data:`UNCERTAIN`). One entry point for both: the callees are compiled once.

Arguments, in order (``scene``: :attr:`twinarm.planner._scene.Scene.approach_arrays`, whose last
ones are the bodies of :func:`._pairs.primitives` and the shapes of :func:`._pairs.pair_gaps`):

* the pair table (P, 4) in row order (group, first, second, row), each pair's kind (P,) and
  the rank of its body ids (P,), whether it is cheap (capsule-capsule, -plane) (P,), the
  bodies' and the pairs' motion bounds per joint (14, B) and (14, P);
* the least found so far, per kind (K,): ``value``, its sample position ``where``, its pair
  ``row`` (-1: none yet), the configuration ``config`` (K, 14), and the two closest points
  ``witness`` (K, 2, 3) in the group's order, written before each return; the pairs checked,
  ``active`` (P,), written at depth 0;
* the level's rows ``level_q`` (M, 14) and sample positions ``level_index`` (M,), its
  uncertain intervals ``uncertain`` (M,) (each the first row's number), ``counts``
  (rows M, uncertain U), and ``worst``: the first uncertain interval's lower bound of its
  least gap and its sample position.

Every array is C-ordered (one compiled variant of each callee). The arithmetic is that of the
numpy check this replaced, operation for operation (no fused multiply-adds): the same gaps,
sample positions and closest points, bit for bit; only a motion bound over joint steps is
summed joint by joint in joint order, where a BLAS matrix product summed in its own order (the
bounds decide which pairs are set aside and which intervals are certified).
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import callee, inlined, kernel
from ._pairs import lower_bounds, pair_gaps, primitives

OK, END_COLLISION, COLLISION, UNCERTAIN = range(4)
"""What a check found: every interval certified; a pair closer than the safety distance at
the first or last sample; at another sample (or piece); intervals left to subdivide."""
KINDS = 3
"""Kinds of pairs (:data:`twinarm.planner._scene.KINDS`)."""

_SCENE = (
    " int64[:, ::1], int64[::1], int64[::1], boolean[::1], float64[:, ::1], float64[:, ::1],"
    " float64[:, :, ::1], float64[:, :, ::1], int64[::1], int64[:, ::1], float64[:, :, ::1],"
    " int64[::1],"
    " float64[:, :, ::1], int64, float64[::1], float64[:, ::1], float64[:, ::1], float64[::1],"
)
_STATE = (
    " float64[::1], float64[::1], int64[::1], float64[:, ::1], float64[:, :, ::1], boolean[::1],"
    " float64[:, ::1], float64[::1], int64[::1], int64[::1], float64[::1]"
)


@inlined
def _primitives(q, constants, bases, bodies, flange):
    """The primitives (:func:`._pairs.primitives`) at configurations q (N, 14): cap_a, cap_d
    (3, C, N), box_c (3, X, N), box_r (3, 3, X, N)."""
    cap_arm, cap_frames, cap_offsets, box_arm, box_pose = bodies
    count = q.shape[0]
    cap_a = np.empty((3, cap_arm.size, count))
    cap_d = np.empty((3, cap_arm.size, count))
    box_c = np.empty((3, box_arm.size, count))
    box_r = np.empty((3, 3, box_arm.size, count))
    primitives(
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
    )
    return cap_a, cap_d, box_c, box_r


@callee
def _subtable(table, keep):
    """The rows of ``table`` (P, 4) that ``keep`` (P,) marks, renumbered 0, 1, ... in order."""
    count = 0
    for p in range(keep.size):
        if keep[p]:
            count += 1
    out = np.empty((count, 4), dtype=np.int64)
    k = 0
    for p in range(keep.size):
        if keep[p]:
            out[k, 0], out[k, 1], out[k, 2], out[k, 3] = table[p, 0], table[p, 1], table[p, 2], k
            k += 1
    return out


@inlined
def _gaps(table, keep, primitive, shapes):
    """Shape (S, N): the gaps of the pairs ``keep`` marks, in row order, at every column of the
    primitives (cap_a, cap_d, box_c, box_r); and their scene rows (S,)."""
    cap_a, cap_d, box_c, box_r = primitive
    cap_radius, box_half, normal, offset = shapes
    sub = _subtable(table, keep)
    out = np.empty((sub.shape[0], cap_a.shape[2]))
    pair_gaps(
        sub,
        cap_a,
        cap_d,
        box_c,
        box_r,
        cap_radius,
        box_half,
        normal,
        offset,
        out,
        np.empty((0, 0, 2, 3)),
    )
    rows = np.empty(sub.shape[0], dtype=np.int64)
    k = 0
    for p in range(keep.size):
        if keep[p]:
            rows[k] = p
            k += 1
    return out, rows


@callee
def _take_least(gaps, rows, index, q, kinds, rank, value, where, row, config):
    """Take in the gaps (S, N) of the pairs ``rows`` (S,) at configurations q (N, 14), sample
    positions index (N,): per kind, the least gap; of equal gaps the earliest sample position,
    then the pair whose body ids come first (lowest rank), then the first seen."""
    for s in range(gaps.shape[0]):
        p = rows[s]
        k = kinds[p]
        for n in range(gaps.shape[1]):
            gap = gaps[s, n]
            best = row[k]
            if (
                best < 0
                or gap < value[k]
                or (
                    gap == value[k]
                    and (index[n] < where[k] or (index[n] == where[k] and rank[p] < rank[best]))
                )
            ):
                value[k], where[k], row[k] = gap, index[n], p
                for j in range(q.shape[1]):
                    config[k, j] = q[n, j]


@callee
def _least_of_all(value, row):
    """The least gap found over every kind (inf if none)."""
    least = math.inf
    for k in range(value.size):
        if row[k] >= 0:
            least = min(least, value[k])
    return least


@callee
def _seeds(kinds, cheap, lower, seed_count):
    """Shape (P,) bool: per kind, the ``seed_count`` pairs with the lowest ``lower`` (ties: the
    first row), among its cheap pairs where it has any."""
    keep = np.zeros(kinds.size, dtype=np.bool_)
    for k in range(KINDS):
        rows, any_cheap = 0, False
        for p in range(kinds.size):
            if kinds[p] == k:
                rows += 1
                any_cheap = any_cheap or cheap[p]
        for _ in range(min(seed_count, rows)):
            best = -1
            for p in range(kinds.size):
                if kinds[p] != k or keep[p] or (any_cheap and not cheap[p]):
                    continue
                if best < 0 or lower[p] < lower[best]:
                    best = p
            if best < 0:
                break
            keep[best] = True
    return keep


@callee
def _body_spread(q, knots, long_motion, body_reach):
    """Shape (B,): half the largest motion bound of each body over one interval (between two
    knots of a long motion; 0 for one sample): per step ``sum_j |dq_j| reach_jb``, summed over
    the steps of a knot span."""
    bodies = body_reach.shape[1]
    spread = np.zeros(bodies)
    count = q.shape[0]
    if count < 2:
        return spread
    steps = np.empty((count - 1, bodies))
    for n in range(count - 1):
        for b in range(bodies):
            bound = 0.0
            for j in range(q.shape[1]):
                bound += abs(q[n + 1, j] - q[n, j]) * body_reach[j, b]
            steps[n, b] = bound
    spans = knots.size - 1 if long_motion else count - 1
    for b in range(bodies):
        most = -math.inf
        for s in range(spans):
            if long_motion:
                total = steps[knots[s], b]
                for n in range(knots[s] + 1, knots[s + 1]):
                    total += steps[n, b]
            else:
                total = steps[s, b]
            most = max(most, total)
        spread[b] = most / 2.0
    return spread


@callee
def _knots(count, spacing):
    """Every ``spacing``-th sample of ``count``, and the last."""
    last = (count - 1) % spacing != 0
    knots = np.empty((count - 1) // spacing + 1 + (1 if last else 0), dtype=np.int64)
    for k in range((count - 1) // spacing + 1):
        knots[k] = k * spacing
    if last:
        knots[-1] = count - 1
    return knots


@callee
def _rows(q, knots, gaps, reach, rows, value, kinds):
    """The samples (sorted) of a long motion's open spans, knots included: spans between two
    knots where some pair, under its motion bound over the span (the span's joint steps, summed
    sample by sample, times its reach), could come closer than the least gap of its kind found
    at the knots. gaps (S, knots) of the pairs ``rows`` (S,); reach (14, P)."""
    spans = knots.size - 1
    joints = q.shape[1]
    open_span = np.zeros(spans, dtype=np.bool_)
    span_steps = np.empty(joints)
    for s in range(spans):
        for j in range(joints):
            total = abs(q[knots[s] + 1, j] - q[knots[s], j])
            for n in range(knots[s] + 1, knots[s + 1]):
                total += abs(q[n + 1, j] - q[n, j])
            span_steps[j] = total
        for a in range(rows.size):
            bound = 0.0
            for j in range(joints):
                bound += span_steps[j] * reach[j, rows[a]]
            if gaps[a, s] + gaps[a, s + 1] - bound < 2.0 * value[kinds[rows[a]]]:
                open_span[s] = True
                break
    taken = np.zeros(q.shape[0], dtype=np.bool_)
    for s in range(spans):
        if open_span[s]:
            for n in range(knots[s], knots[s + 1] + 1):
                taken[n] = True
    return np.flatnonzero(taken)


@callee
def _certify(q, index, interval, gaps, rows, reach, safety, uncertain, worst):
    """Write the intervals (a row's number) of rows q (M, 14) at sample positions index (M,)
    that ``interval`` (M - 1,) marks and that no certificate keeps ``safety`` apart: some pair
    (gaps (S, M) of the pairs ``rows``) has ``g0 + g1 - bound < 2 safety``, its bound
    ``sum_j |dq_j| reach_jp``. Returns how many; ``worst``: the first's least ``(g0 + g1 -
    bound) / 2`` and its sample position.

    A pair whose ``g0 + g1`` keeps ``2 safety`` under the largest reach of the pairs checked,
    joint by joint, keeps it under its own (rounding is monotonic: its bound is no larger), so
    its own bound is summed only where that does not hold."""
    joints = q.shape[1]
    most = np.zeros(joints)
    for a in range(rows.size):
        for j in range(joints):
            most[j] = max(most[j], reach[j, rows[a]])
    steps = np.empty(joints)
    found = 0
    for i in range(q.shape[0] - 1):
        if not interval[i]:
            continue
        largest = 0.0
        for j in range(joints):
            steps[j] = abs(q[i + 1, j] - q[i, j])
            largest += steps[j] * most[j]
        kept = True
        for a in range(rows.size):
            ends = gaps[a, i] + gaps[a, i + 1]
            if (
                ends - largest < 2.0 * safety
                and ends - _bound(steps, reach, rows[a]) < 2.0 * safety
            ):
                kept = False
                break
        if kept:
            continue
        if found == 0:
            lower = math.inf
            for a in range(rows.size):
                lower = min(lower, gaps[a, i] + gaps[a, i + 1] - _bound(steps, reach, rows[a]))
            worst[0], worst[1] = lower / 2, index[i]
        uncertain[found] = i
        found += 1
    return found


@callee
def _bound(steps, reach, pair):
    """A pair's motion bound over joint steps (14,): ``sum_j steps_j reach_j,pair`` in joint
    order."""
    bound = 0.0
    for j in range(steps.size):
        bound += steps[j] * reach[j, pair]
    return bound


@inlined
def _witness(scene_table, row, config, constants, bases, bodies, flange, shapes, witness):
    """The closest points (in the group's order) of each kind's least pair ``row`` (K,) at its
    configuration ``config`` (K, 14), into witness (K, 2, 3)."""
    cap_radius, box_half, normal, offset = shapes
    for k in range(row.size):
        if row[k] < 0:
            continue
        cap_a, cap_d, box_c, box_r = _primitives(
            config[k : k + 1], constants, bases, bodies, flange
        )
        one = np.empty((1, 4), dtype=np.int64)
        for c in range(3):
            one[0, c] = scene_table[row[k], c]
        one[0, 3] = 0
        points = np.empty((1, 1, 2, 3))
        pair_gaps(
            one,
            cap_a,
            cap_d,
            box_c,
            box_r,
            cap_radius,
            box_half,
            normal,
            offset,
            np.empty((1, 1)),
            points,
        )
        for e in range(2):
            for c in range(3):
                witness[k, e, c] = points[0, 0, e, c]


@inlined
def _gaps_between(q, knots, at_knots, samples, table, active, chains, bodies, flange, shapes):
    """Shape (S, M): the gaps of the pairs ``active`` at the samples ``samples`` (M,) of q,
    those at knots taken from their gaps there (S, knots), the others computed."""
    constants, bases = chains
    knot_of = np.full(q.shape[0], -1)
    for k in range(knots.size):
        knot_of[knots[k]] = k
    others = np.empty(samples.size, dtype=np.int64)
    count = 0
    for n in samples:
        if knot_of[n] < 0:
            others[count] = n
            count += 1
    fresh, _ = _gaps(
        table, active, _primitives(q[others[:count]], constants, bases, bodies, flange), shapes
    )
    out = np.empty((at_knots.shape[0], samples.size))
    count = 0
    for m in range(samples.size):
        k = knot_of[samples[m]]
        for a in range(out.shape[0]):
            out[a, m] = at_knots[a, k] if k >= 0 else fresh[a, count]
        if k < 0:
            count += 1
    return out


@inlined
def _check_level(
    q, index, interval, gaps, rows, kinds, rank, reach, safety, least, uncertain, counts, worst
):
    """Take in a level's gaps (S, M) of the pairs ``rows`` at its rows q (M, 14), sample
    positions index (M,), and certify its intervals (``interval`` (M - 1,): which rows follow
    each other on the path); ``least``: (value, where, row, config). Returns the status."""
    value, where, row, config = least
    _take_least(gaps, rows, index, q, kinds, rank, value, where, row, config)
    counts[0], counts[1] = q.shape[0], 0
    if _least_of_all(value, row) < safety:
        return COLLISION
    if q.shape[0] < 2:
        return OK
    counts[1] = _certify(q, index, interval, gaps, rows, reach, safety, uncertain, worst)
    return UNCERTAIN if counts[1] > 0 else OK


@callee
def _below(gaps, columns, safety):
    """Whether a gap (S, N) in one of ``columns`` is below ``safety``."""
    for s in range(gaps.shape[0]):
        for c in columns:
            if gaps[s, c] < safety:
                return True
    return False


@inlined
def _start(q, long_motion, spacing, seed_count, safety, scene, least, level):
    """:func:`check` at depth 0, its arguments grouped (``scene``: table, kinds, rank, cheap,
    body_reach, pair_reach, the chains, bodies and shapes; ``least``; ``level``)."""
    table, kinds, rank, cheap, body_reach, pair_reach, chains, bodies, flange, shapes = scene
    constants, bases = chains
    value, _, row, _ = least
    active, level_q, level_index, uncertain, counts, worst = level
    count = q.shape[0]
    knots = _knots(count, spacing) if long_motion else np.arange(count)
    at_knots = q[knots]
    primitive = _primitives(at_knots, constants, bases, bodies, flange)
    spread = _body_spread(q, knots, long_motion, body_reach)
    lower = np.empty(kinds.size)
    lower_bounds(table, *primitive, *shapes, spread, lower)
    ends = np.zeros(1 if count == 1 else 2, dtype=np.int64)
    ends[-1] = knots.size - 1
    at_ends = at_knots[ends]
    seeds, seed_rows = _gaps(
        table,
        _seeds(kinds, cheap, lower, seed_count),
        _primitives(at_ends, constants, bases, bodies, flange),
        shapes,
    )
    _take_least(seeds, seed_rows, knots[ends].astype(np.float64), at_ends, kinds, rank, *least)
    if _below(seeds, np.arange(ends.size), safety):
        return END_COLLISION
    for p in range(kinds.size):
        active[p] = lower[p] <= value[kinds[p]]  # inf: a kind without pairs
    if not active.any():
        return OK
    gaps, rows = _gaps(table, active, primitive, shapes)
    if _below(gaps, ends, safety):
        return END_COLLISION
    index = knots.astype(np.float64)
    if count == 1:
        _take_least(gaps, rows, index, at_knots, kinds, rank, *least)
        return OK
    interval = np.ones(count - 1, dtype=np.bool_)
    if long_motion:
        _take_least(gaps, rows, index, at_knots, kinds, rank, *least)
        samples = np.arange(count)
        if _least_of_all(value, row) >= safety:
            samples = _rows(q, knots, gaps, pair_reach, rows, value, kinds)
            if samples.size == 0:
                return OK
            interval = samples[1:] - samples[:-1] == 1
        gaps = _gaps_between(q, knots, gaps, samples, table, active, chains, bodies, flange, shapes)
        at_knots = q[samples]
        index = samples.astype(np.float64)
    m = at_knots.shape[0]
    level_q[:m] = at_knots
    level_index[:m] = index
    return _check_level(
        level_q[:m],
        level_index[:m],
        interval,
        gaps,
        rows,
        kinds,
        rank,
        pair_reach,
        safety,
        least,
        uncertain,
        counts,
        worst,
    )


@inlined
def _refine(q, index, uncertain, pieces, safety, scene, least, level):
    """:func:`check` at depth 1, 2, ..., its arguments grouped as :func:`_start`'s."""
    table, kinds, rank, _, _, pair_reach, chains, bodies, flange, shapes = scene
    constants, bases = chains
    active, level_q, level_index, out_uncertain, counts, worst = level
    per = pieces.size
    m = uncertain.size * per
    joints = q.shape[1]
    for u in range(uncertain.size):
        i = uncertain[u]
        for k in range(per):
            for j in range(joints):
                level_q[u * per + k, j] = q[i, j] + pieces[k] * (q[i + 1, j] - q[i, j])
            level_index[u * per + k] = index[i] + pieces[k] * (index[i + 1] - index[i])
    interval = np.empty(max(m - 1, 0), dtype=np.bool_)
    for i in range(m - 1):
        interval[i] = i % per != per - 1
    at = level_q[:m]
    gaps, rows = _gaps(table, active, _primitives(at, constants, bases, bodies, flange), shapes)
    return _check_level(
        at,
        level_index[:m],
        interval,
        gaps,
        rows,
        kinds,
        rank,
        pair_reach,
        safety,
        least,
        out_uncertain,
        counts,
        worst,
    )


@kernel(
    "int64(int64, float64[:, ::1], float64[::1], int64[::1], float64[::1], boolean, int64, int64,"
    " float64," + _SCENE + _STATE + ")"
)
def check(
    depth,
    q,
    index,
    uncertain,
    pieces,
    long_motion,
    spacing,
    seed_count,
    safety,
    table,
    kinds,
    rank,
    cheap,
    body_reach,
    pair_reach,
    constants,
    bases,
    cap_arm,
    cap_frames,
    cap_offsets,
    box_arm,
    box_pose,
    flange,
    cap_radius,
    box_half,
    plane_normal,
    plane_offset,
    value,
    where,
    row,
    config,
    witness,
    active,
    level_q,
    level_index,
    out_uncertain,
    counts,
    worst,
):
    """One level of a motion's check against ``safety`` (model units); returns the status.

    ``depth`` 0: the samples q (N, 14) rad (a long one, ``long_motion``, first at every
    ``spacing``-th sample and the last), the least gaps of ``seed_count`` pairs of each kind at
    its ends giving the threshold above which pairs are set aside (``active`` (P,), out); the
    level's rows are the samples checked one by one (``index``, ``uncertain`` and ``pieces``
    are not read).

    ``depth`` > 0: each interval ``uncertain`` (U,) of the previous level's rows q (M, 14) at
    sample positions index (M,) is cut at the fractions ``pieces`` (S + 1,) (ends included)
    and the pieces (the level's rows, U (S + 1) of them) are checked as the samples are, with
    the pairs ``active`` and the least found so far (``long_motion``, ``spacing`` and
    ``seed_count`` are not read)."""
    bodies = (cap_arm, cap_frames, cap_offsets, box_arm, box_pose)
    shapes = (cap_radius, box_half, plane_normal, plane_offset)
    scene = (
        table,
        kinds,
        rank,
        cheap,
        body_reach,
        pair_reach,
        (constants, bases),
        bodies,
        flange,
        shapes,
    )
    least = (value, where, row, config)
    level = (active, level_q, level_index, out_uncertain, counts, worst)
    if depth == 0:
        for k in range(value.size):
            value[k], where[k], row[k] = math.inf, 0.0, -1
        counts[0], counts[1] = 0, 0
        status = _start(q, long_motion, spacing, seed_count, safety, scene, least, level)
    else:
        status = _refine(q, index, uncertain, pieces, safety, scene, least, level)
    _witness(table, row, config, constants, bases, bodies, flange, shapes, witness)
    return status


__all__ = ["COLLISION", "END_COLLISION", "KINDS", "OK", "UNCERTAIN", "check"]
