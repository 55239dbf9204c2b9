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
requests before any candidate runs. Above that margin, up to the one a candidate's own motion
resolves (about 3e-5 m for the thin arms' straight line, not a bound: a motion with more
samples resolves more), each candidate is tried and runs to its own bounds.
"""

from __future__ import annotations

from weakref import WeakKeyDictionary

import numpy as np

from ._errors import WORK_LIMIT, PlanningError
from ._layout import JOINT_COUNT
from ._samples import MAX_SAMPLES
from ._scene import Geometry, Scene
from ._verification import MAX_REFINED_ROWS, SUBDIVISIONS, body_label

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
    least = np.flatnonzero(allowed == allowed.min())
    at = int(least[np.argmin(scene.pair_rank[pairs[least]])])
    u, v = (scene.ids[i] for i in scene.pair_bodies[pairs[at]])
    units = f" {scene.model.units}" if scene.model.units else ""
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


__all__ = [
    "CERTIFIED_PIECES",
    "GAP_ROUNDING",
    "RESOLUTION",
    "fixed_gap_refusal",
    "fixed_gaps",
]
