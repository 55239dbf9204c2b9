"""Straight joint-space edges certified clear, compiled: the subdivision loop of
:meth:`twinarm.planner._validity.Validity.edges` in one kernel.

An edge ``q0 -> q1`` (``q0 + lam step``, lam in [0, 1], ``step = q1 - q0``; its ends are q0
and q1 exactly) is refused if a pair is closer than the clearance at an end. It is certified
for a pair on an interval of width ``w`` where the pair keeps ``((d_start + d_end) - w B) / 2
>= clearance`` (its gaps at the interval's ends, its motion bound ``B`` over the whole edge).
An interval on which some pair is not certified is cut into ``subdivisions`` pieces: the
configurations between them are evaluated (:func:`._pairs.primitives`, then
:func:`._pairs.pair_gaps` of the pairs not certified), and the edge is refused at the first of
them with such a pair below the clearance; else each piece is certified in turn, depth first,
down to ``depth`` levels, past which an interval still uncertain refuses the edge.

Two things make this cheaper than certifying every pair at every cut point, and neither changes
an answer:

* The first failure ends the edge's work: an edge is accepted exactly when no interval of the
  whole tree fails, whatever the order they are visited in.
* A pair certified on an interval is not evaluated on its pieces: the bound says that its gap
  stays above ``max(d_start - B t, d_end - B (w - t))`` at ``t`` into the interval, so at the
  cut points too, and the pieces' bounds, from gaps above those lines, are no lower. (Were the
  pieces checked for it anyway, they would pass, to within the rounding of the gaps.)

A cut point is ``q0 + lam step`` with ``lam = start + w (c / subdivisions)``, and every sum is
taken in the order written: the same bits as the numpy expressions of the same formulas.
"""

from __future__ import annotations

import numpy as np

from ._jit import callee, kernel
from ._pairs import pair_gaps, primitives

EDGE, SPENT = range(2)
"""Entries of :func:`certify`'s ``progress``: the next edge to certify, configurations
evaluated by the call."""


@callee
def _uncertain(ends, c, width, motion, clearance, pairs, count, out):
    """The pairs of ``pairs[:count]`` (rows of a pair table) not certified on piece c of a level
    (their gaps ``ends[c, row]`` and ``ends[c + 1, row]`` at its ends, its width ``width``,
    motion bounds ``motion[row]``), written to the first rows of ``out``; their count."""
    found = 0
    for k in range(count):
        row = pairs[k, 3]
        if not ((ends[c, row] + ends[c + 1, row]) - width * motion[row]) / 2 >= clearance:
            for i in range(4):
                out[found, i] = pairs[k, i]
            found += 1
    return found


@callee
def _clear(gaps, pairs, count, clearance):
    """Whether every gap of gaps (P, K) in the rows of ``pairs[:count]`` is at least
    ``clearance``."""
    for k in range(count):
        for n in range(gaps.shape[1]):
            if not gaps[pairs[k, 3], n] >= clearance:
                return False
    return True


@callee
def _evaluate(
    q,
    constants,
    bases,
    cap_arm,
    cap_frames,
    cap_offsets,
    box_arm,
    box_pose,
    flange,
    pairs,
    cap_radius,
    box_half,
    plane_normal,
    plane_offset,
    cap_a,
    cap_d,
    box_c,
    box_r,
    out,
    no_points,
):
    """The gaps out (P, N) (at the pairs' rows) of the pairs ``pairs`` at configurations q
    (N, 14): their primitives (cap_a ... box_r, each with N columns) then their gaps
    (no_points: an empty (0, 0, 2, 3), no closest points)."""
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
    pair_gaps(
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
        no_points,
    )


@kernel(
    "void(float64[:, :], float64[:, :], float64[:, :], float64[:, :], float64, int64, int64,"
    " int64, int64, float64[:, :, :], float64[:, :, :], int64[:], int64[:, :],"
    " float64[:, :, :], int64[:], float64[:, :, :], int64, int64[:, :], float64[:],"
    " float64[:, :], float64[:, :], float64[:], boolean[:], int64[:])"
)
def certify(
    q0,
    q1,
    step,
    motion,
    clearance,
    subdivisions,
    depth,
    allowance,
    budget,
    constants,
    bases,
    cap_arm,
    cap_frames,
    cap_offsets,
    box_arm,
    box_pose,
    flange,
    pairs,
    cap_radius,
    box_half,
    plane_normal,
    plane_offset,
    valid,
    progress,
):
    """Clear ``valid[e]`` of the edges ``q0[e] -> q1[e]`` (each (M, 14), rad; ``step = q1 - q0``)
    with a pair closer than ``clearance`` at an end or that cannot be certified, from edge
    ``progress[EDGE]`` on; edges already invalid are skipped.

    motion (P, M): every pair's motion bound over each edge (model units). The scene: the
    chains' constants (2, 7, 5) and bases (2, 3, 4), the bodies, the pair table (P, 4) and the
    shapes as :func:`._pairs.primitives` and :func:`._pairs.pair_gaps` take them. The call stops
    after the edge during which it has evaluated ``allowance`` configurations between edge ends
    (so that its caller can check the clock); ``budget``: the configurations it may evaluate
    there at most, past which an edge that needs more is refused. On return ``progress`` holds
    the next edge to certify (M when done) and the configurations evaluated."""
    count, joints = q0.shape
    cuts = subdivisions - 1
    q = np.empty((cuts, joints))
    cap_a = np.empty((3, cap_arm.size, cuts))
    cap_d = np.empty((3, cap_arm.size, cuts))
    box_c = np.empty((3, box_arm.size, cuts))
    box_r = np.empty((3, 3, box_arm.size, cuts))
    inner = np.empty((pairs.shape[0], cuts))
    no_points = np.empty((0, 0, 2, 3))  # the closest points pair_gaps can give: not asked for
    # Level L: the pieces of the interval of level L - 1 being certified (level 0: the whole
    # edge, one piece), the gaps at their ends (by pair row) of the pairs not certified on that
    # interval, those pairs (their rows of the table), the next piece to certify.
    ends = np.empty((depth + 1, subdivisions + 1, pairs.shape[0]))
    table = np.empty((depth + 2, pairs.shape[0], 4), dtype=np.int64)
    table[0] = pairs
    active = np.zeros(depth + 2, dtype=np.int64)
    active[0] = pairs.shape[0]
    child = np.zeros(depth + 1, dtype=np.int64)
    start = np.zeros(depth + 1)
    width = np.ones(depth + 1)
    spent = 0
    e = progress[EDGE]
    while e < count and spent < allowance:
        if not valid[e]:
            e += 1
            continue
        for j in range(joints):
            q[0, j], q[1, j] = q0[e, j], q1[e, j]
        _evaluate(
            q[:2],
            constants,
            bases,
            cap_arm,
            cap_frames,
            cap_offsets,
            box_arm,
            box_pose,
            flange,
            pairs,
            cap_radius,
            box_half,
            plane_normal,
            plane_offset,
            cap_a[:, :, :2],
            cap_d[:, :, :2],
            box_c[:, :, :2],
            box_r[:, :, :, :2],
            inner[:, :2],
            no_points,
        )
        if not _clear(inner[:, :2], pairs, pairs.shape[0], clearance):
            valid[e] = False
            e += 1
            continue
        for p in range(pairs.shape[0]):
            ends[0, 0, p] = inner[p, 0]
            ends[0, 1, p] = inner[p, 1]
        level, child[0] = 0, 0
        while level >= 0 and valid[e]:
            c = child[level]
            if c == (1 if level == 0 else subdivisions):
                level -= 1
                continue
            child[level] = c + 1
            below = level + 1
            uncertain = _uncertain(
                ends[level],
                c,
                width[level],
                motion[:, e],
                clearance,
                table[level],
                active[level],
                table[below],
            )
            if uncertain == 0:
                continue
            if level == depth or spent + cuts > budget:
                valid[e] = False
                continue
            spent += cuts
            here = start[level] + width[level] * c
            for k in range(cuts):
                lam = here + width[level] * ((k + 1) / subdivisions)
                for j in range(joints):
                    q[k, j] = q0[e, j] + lam * step[e, j]
            _evaluate(
                q,
                constants,
                bases,
                cap_arm,
                cap_frames,
                cap_offsets,
                box_arm,
                box_pose,
                flange,
                table[below, :uncertain],
                cap_radius,
                box_half,
                plane_normal,
                plane_offset,
                cap_a,
                cap_d,
                box_c,
                box_r,
                inner,
                no_points,
            )
            if not _clear(inner, table[below], uncertain, clearance):
                valid[e] = False
                continue
            for k in range(uncertain):
                row = table[below, k, 3]
                ends[below, 0, row] = ends[level, c, row]
                ends[below, subdivisions, row] = ends[level, c + 1, row]
                for n in range(cuts):
                    ends[below, n + 1, row] = inner[row, n]
            active[below] = uncertain
            level, child[below] = below, 0
            start[below], width[below] = here, width[level - 1] / subdivisions
        e += 1
    progress[EDGE], progress[SPENT] = e, spent


__all__ = ["EDGE", "SPENT", "certify"]
