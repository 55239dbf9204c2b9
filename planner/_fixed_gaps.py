"""Gaps that no joint changes, and the safety distances at them that no motion can be shown to
keep.

Some parts of the bodies are in the same place at every configuration: a static body, a capsule
end that no joint moves (:attr:`~._scene.Scene.fixed_ends`: a base column's ends, a shoulder on
the axes of the joints before it), the whole segment between two such ends. A checked pair whose
two bodies both have such parts has a *fixed gap* F: the surface gap between those parts. Each
body contains its fixed part wherever the joints are, so the pair's gap is at most F at every
configuration.

The check between samples (:func:`~._verification.closest_approach`) cannot keep a safety
distance ``s = F - e`` for such a pair on a motion that moves it, when ``e`` is small:

* every piece at which the check stops certifies ``g0 + g1 - B >= 2 s`` (a sample interval, a
  span of them or a part of one cut by the subdivision; ``B`` the pair's bound over it), and
  ``g0, g1 <= F``, so ``B <= 2 e``;
* the pieces' bounds add up to the pair's bound over the motion, at least
  ``R = |goal - start| . pair_reach`` (each joint moves at least from its start to its goal), so
  the check needs at least ``R / (2 e)`` pieces, and it ends with at most
  :data:`CERTIFIED_PIECES`;
* nor is the pair set aside: its bounding-box lower bound is at most ``F`` less the spreads of
  its two bodies, together at least half the pair's largest bound over one sample interval, so
  at least ``R / (2 (MAX_SAMPLES + 1))``, which exceeds ``e`` too.

So a motion from start to goal can be verified only if ``e >= R`` x :data:`RESOLUTION` for every
such pair, whichever candidate proposes it: :func:`fixed_gap_refusal` refuses the other
requests before any candidate runs.

Above that margin lies a window where some motion could be verified, but not the one proposed:
the check cuts each uncertain piece into ``SUBDIVISIONS`` equal ones, level by level, so a
sample interval whose bound for the pair is ``b`` ends as ``SUBDIVISIONS ** d`` pieces, ``d``
the least level at which ``b / SUBDIVISIONS ** d <= 2 e``, at the cost of
``(SUBDIVISIONS + 1) (SUBDIVISIONS ** d - 1) / (SUBDIVISIONS - 1)`` configurations (the thin
arms' straight line resolves 1.153e-5 m at its 10 ms samples; the gaps taken at most ``F``
plus :data:`GAP_ROUNDING` of ``F + R``). Where that count, for one
such pair alone, passes :data:`~._verification.MAX_REFINED_ROWS` before the deepest level,
:func:`fixed_gap_limit` says so once the check has ended ``WORK_LIMIT``: the pair is in the
check (it is set aside only if ``e`` exceeds half its largest bound over one sample interval,
the case where it needs no subdivision at all), so the check of that motion is out of work
because of it, whatever the other pairs do. That refusal (:class:`FixedGapLimitError`) is
a candidate's like another, kept before its other variants' refusals; but after it ``auto``
does not run the fallback (:data:`~._planning.FALLBACK_ROUND`): every motion from start to goal
moves the pair at least ``R`` through configurations where its gap is at most ``F``, and the
fallback's search, bounded by the budget only, certifies its edges at a clearance halfway
between the safety distance and the ends' least gap (``e / 2`` below ``F`` where that pair's is
the least, as on the thin arms), each edge near it to the deepest level, for as long as it
runs. The request is then refused with
the first such refusal. This bounds the work, it does not prove that no motion exists: the
configurations a check needs are about ``(SUBDIVISIONS + 1) / (SUBDIVISIONS - 1)`` per piece
whatever the number of samples, times up to ``SUBDIVISIONS`` by the rounding of each
interval's level, so another motion, cut into other sample intervals (another candidate's, or
at other scales or sample period), may resolve a smaller margin, or not; the refusal says so.
On the thin arms' sample request the straight line resolves 1.153e-5 m, ``coordinated``'s
sharp-cornered polyline plans at 1.1e-5 m, and the fallback had found a motion at 1e-5 m
(10.3 s, 1035 samples), not at six other margins of the window, after its 2 s budget each.
"""

from __future__ import annotations

from weakref import WeakKeyDictionary

import numpy as np

from ._errors import WORK_LIMIT, PlanningError
from ._layout import JOINT_COUNT
from ._samples import MAX_SAMPLES
from ._scene import Geometry, Scene
from ._verification import (
    MAX_REFINED_ROWS,
    MAX_SUBDIVISION_DEPTH,
    SUBDIVISIONS,
    body_label,
    pair_ids,
    unit_suffix,
)

CERTIFIED_PIECES = (MAX_SAMPLES + 1) + (SUBDIVISIONS - 1) * (MAX_REFINED_ROWS // (SUBDIVISIONS + 1))
"""Most pieces a motion's check between samples can end with (141 942): at most
``MAX_SAMPLES + 1`` sample intervals (a plan has at most ``MAX_SAMPLES + 1`` samples; one more
for the rounding of its clock), and each subdivision, which adds ``SUBDIVISIONS + 1`` of the at
most ``MAX_REFINED_ROWS`` configurations, cuts one piece into ``SUBDIVISIONS``."""
RESOLUTION = 1.0 / (2 * CERTIFIED_PIECES)
"""Dimensionless: the least margin below a fixed gap that the check between samples can keep
certifiably, per model unit of the pair's least motion bound ``R`` from start to goal (model
units per model unit; 3.52e-6). On the thin arms' sample motion: 0.99 um for a column against
the other arm's upper arm (R = 0.282 m), 1.99 um for the two upper arms (R = 0.564 m)."""
GAP_ROUNDING = 1e-9
"""Dimensionless: the rounding allowed for, relative to ``F + R``, between a fixed gap and the
kernels' gaps at the samples (float64: about 1e-16 of the coordinates, the pair's gap and
reach, a few orders more through square roots); taken off the margin, so that rounding never
makes a request refused that the check could verify."""

_FIXED_GAPS: WeakKeyDictionary[Scene, np.ndarray] = WeakKeyDictionary()


def fixed_gaps(scene: Scene) -> np.ndarray:
    """Shape (P,), model units, read-only: each checked pair's fixed gap, +inf where one of its
    bodies has no fixed part (a moving box, a capsule with no fixed end). Computed once per
    scene, by the kernels' gaps between the fixed parts (a capsule with one fixed end reduced
    to a sphere there)."""
    found = _FIXED_GAPS.get(scene)
    if found is None:
        found = _fixed_gaps(scene)
        found.setflags(write=False)
        _FIXED_GAPS[scene] = found
    return found


def _fixed_gaps(scene: Scene) -> np.ndarray:
    """:func:`fixed_gaps`, computed."""
    if scene.pair_count == 0:
        return np.zeros(0)
    g = scene.geometry(np.zeros((1, JOINT_COUNT)))  # any configuration: the parts do not move
    ends = scene.fixed_ends  # (C, 2)
    first, second = ends[:, 0], ends[:, 1]
    a, d = g.cap_a.copy(), g.cap_d.copy()  # (3, C, 1)
    a[:, second & ~first] += d[:, second & ~first]
    d[:, first != second] = 0.0
    parts = Geometry(cap_a=a, cap_d=d, box_c=g.box_c, box_r=g.box_r, q=g.q)
    has_part = np.concatenate(
        [first | second, scene.box_arm < 0, np.ones(scene.plane_offset.size, dtype=bool)]
    )
    u, v = scene.pair_bodies.T
    return np.where(has_part[u] & has_part[v], scene.gaps(parts)[:, 0], np.inf)


def fixed_gap_refusal(
    scene: Scene, start: np.ndarray, goal: np.ndarray, safety: float
) -> PlanningError | None:
    """The ``WORK_LIMIT`` refusal of a motion from ``start`` to ``goal`` (each (14,), rad) at
    ``safety`` (model units) that no candidate's motion could pass the check between samples
    with (see the module docstring), or ``None``. Each pair with a fixed gap that the motion
    moves allows safety distances up to its gap less the margin the check can resolve; the
    refusal names the pair that allows the least (of equal ones, that whose ids come first),
    the least safety distance refused."""
    gaps = fixed_gaps(scene)
    reach = np.abs(goal - start) @ scene.pair_reach  # (P,)
    pairs = np.flatnonzero(np.isfinite(gaps) & (reach > 0.0))
    if pairs.size == 0:
        return None
    gap, moved = gaps[pairs], reach[pairs]
    allowed = gap - (moved * RESOLUTION - GAP_ROUNDING * (np.abs(gap) + moved))
    if not safety > allowed.min():
        return None
    at = _first_named(scene, pairs, np.flatnonzero(allowed == allowed.min()))
    u, v = pair_ids(scene, int(pairs[at]))
    units = unit_suffix(scene)
    return PlanningError(
        WORK_LIMIT,
        f"options.safety_distance = {safety:.9g}{units} is too close to the fixed gap "
        f"{gap[at]:.9g}{units} between {body_label(u)} and {body_label(v)} (the gap of their "
        f"parts that no joint moves, which they never exceed): the check between samples "
        f"cannot show that a motion from start to goal, which moves them, keeps it; choose a "
        f"safety distance below {allowed[at]:.9g}{units} (the farther below, the less the "
        f"check subdivides)",
        {
            "field": "options.safety_distance",
            "safety_distance": safety,
            "bodies": [u, v],
            "fixed_gap": float(gap[at]),
            "below": float(allowed[at]),
        },
    )


class FixedGapLimitError(PlanningError):
    """The ``WORK_LIMIT`` of a check between samples that a pair at its fixed gap ran out of
    work (:func:`fixed_gap_limit`): after it, ``auto`` does not run the fallback, and refuses
    the request with it if no other candidate verifies (see the module docstring)."""


def fixed_gap_limit(scene: Scene, q: np.ndarray, safety: float) -> FixedGapLimitError | None:
    """The refusal of a check out of work at a fixed gap, or ``None``, once the check between
    samples of the motion through samples ``q`` (N, 14), rad, at ``safety`` (model units) has
    ended ``WORK_LIMIT``: when a pair with a fixed gap that the motion moves would, alone, make the
    check add more than :data:`~._verification.MAX_REFINED_ROWS` configurations before its
    deepest level (see the module docstring: a count the check cannot do with less, its gaps
    at every configuration being at most the fixed gap). Of several such pairs, it names the
    one whose margin the check of this motion could resolve is the largest (of equal ones,
    that whose ids come first), and the safety distance above which it cannot."""
    gaps = fixed_gaps(scene)
    if q.shape[0] < 2:
        return None
    steps = np.abs(np.diff(q, axis=0))  # (N - 1, 14)
    moved = steps.sum(axis=0) @ scene.pair_reach  # (P,)
    pairs = np.flatnonzero(np.isfinite(gaps) & (moved > 0.0))
    bounds = steps @ scene.pair_reach[:, pairs]  # (N - 1, K): each pair's bound per interval
    rounding = GAP_ROUNDING * (np.abs(gaps[pairs]) + moved[pairs])  # (K,)
    slack = gaps[pairs] - safety + rounding  # (K,): e, with the gaps' rounding
    out = np.flatnonzero(
        [
            _configurations(_levels(bounds[:, k], slack[k])) > MAX_REFINED_ROWS
            for k in range(len(pairs))
        ]
    )
    if out.size == 0:
        return None
    below = np.array([gaps[pairs[k]] - _least_resolved(bounds[:, k]) + rounding[k] for k in out])
    at = _first_named(scene, pairs, out[below == below.min()])
    gap, allowed = float(gaps[pairs[at]]), float(below.min())
    u, v = pair_ids(scene, int(pairs[at]))
    units = unit_suffix(scene)
    return FixedGapLimitError(
        WORK_LIMIT,
        f"options.safety_distance = {safety:.9g}{units} is too close to the fixed gap "
        f"{gap:.9g}{units} between {body_label(u)} and {body_label(v)} (the gap of their parts "
        f"that no joint moves, which they never exceed) for the motion proposed: its check "
        f"between samples would need more than {MAX_REFINED_ROWS} configurations for that pair "
        f"alone, and every other motion from start to goal moves it as far; choose a safety "
        f"distance below {allowed:.9g}{units} (above it, this motion's check cannot resolve "
        f"that pair); a motion cut into other sample intervals (another strategy's, other "
        f"scales or sample period) may resolve a smaller margin",
        {
            "field": "options.safety_distance",
            "safety_distance": safety,
            "bodies": [u, v],
            "fixed_gap": gap,
            "below": allowed,
        },
    )


def _levels(bounds: np.ndarray, slack: float) -> np.ndarray:
    """Shape (M,) int: for sample intervals whose bounds for a pair are ``bounds`` (M,), model
    units, the level of subdivision at which the check can certify the pair at its fixed gap
    less ``slack`` (model units; pieces of bound at most ``2 slack``), from 0 (none) to
    ``MAX_SUBDIVISION_DEPTH + 1`` (beyond the deepest)."""
    levels = np.zeros(bounds.shape, dtype=np.int64)
    for level in range(MAX_SUBDIVISION_DEPTH + 1):
        levels += bounds > 2.0 * slack * SUBDIVISIONS**level
    return levels


def _configurations(levels: np.ndarray) -> int:
    """The configurations the check adds before its deepest level to cut sample intervals to
    ``levels`` (M,) (:func:`_levels`): ``SUBDIVISIONS + 1`` per piece cut, at every level."""
    cuts = np.minimum(levels, MAX_SUBDIVISION_DEPTH)
    pieces = (SUBDIVISIONS**cuts - 1) // (SUBDIVISIONS - 1)  # pieces cut per interval
    return int(pieces.sum()) * (SUBDIVISIONS + 1)


def _least_resolved(bounds: np.ndarray) -> float:
    """Model units: the least ``slack`` of :func:`_levels` at which the check can certify a
    pair at its fixed gap over sample intervals of ``bounds`` (M,), within its configurations
    and levels: one of the margins ``b / (2 SUBDIVISIONS ** level)`` where a level changes."""
    margins = np.unique(
        (bounds[:, None] / (2.0 * SUBDIVISIONS ** np.arange(MAX_SUBDIVISION_DEPTH + 1))).ravel()
    )
    low, high = 0, margins.size - 1  # the largest margin needs no subdivision at all
    while low < high:
        middle = (low + high) // 2
        levels = _levels(bounds, float(margins[middle]))
        if levels.max() <= MAX_SUBDIVISION_DEPTH and _configurations(levels) <= MAX_REFINED_ROWS:
            high = middle
        else:
            low = middle + 1
    return float(margins[low])


def _first_named(scene: Scene, pairs: np.ndarray, tied: np.ndarray) -> int:
    """Of the positions ``tied`` in ``pairs`` (pair rows of ``scene``), equal in what a refusal
    says, the one whose pair's ids come first (the refusal names it)."""
    return int(tied[np.argmin(scene.pair_rank[pairs[tied]])])


__all__ = [
    "CERTIFIED_PIECES",
    "GAP_ROUNDING",
    "RESOLUTION",
    "FixedGapLimitError",
    "fixed_gap_limit",
    "fixed_gap_refusal",
    "fixed_gaps",
]
