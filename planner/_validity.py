"""Batched validity of configurations and straight joint-space edges, for search.

Search (sampling planners, coordination diagrams) asks "is this configuration valid?" and "is
the straight joint-space edge between these two valid everywhere?" for many at once. A
:class:`Validity` answers for whole arrays with no per-configuration Python loop. It is a filter
for search, not the judge: :mod:`twinarm.planner._verification` still checks every returned plan.

Valid means, as in the verification:

* every joint within its position limits (:data:`~twinarm.planner._verification.POSITION_TOLERANCE`
  of slack);
* on each arm whose model sets ``min_hand_forearm_angle``, a hand-forearm angle of at least that
  (:func:`~twinarm.planner._verification.least_hand_cosines`);
* every checked pair of bodies of the scene (:class:`~twinarm.planner._scene.Scene`: arm against
  arm, against the surroundings and obstacles, against itself) at least ``clearance`` apart
  (surface gap).

An edge ``q0 -> q1`` is the joint-space line ``q0 + lam (q1 - q0)``, lam in [0, 1]:

* within limits everywhere if both ends are (the limits are a box, a convex set);
* the hand-forearm angle is exact, not sampled: on an S-R-S arm the forearm direction is frame
  4's z axis and the hand direction frame 6's, so the cosine of their angle is
  ``-sin(alpha_5) sin(alpha_6) cos(theta_6) + cos(alpha_5) cos(alpha_6)``, a function of joint 6
  alone, which moves linearly along the edge. Between its minima (theta_6 at a multiple of 2 pi
  or an odd multiple of pi, by the sign) that function is unimodal, so an edge whose ends are
  valid is valid everywhere unless joint 6 passes such a minimum;
* the gaps are certified with the pairs' motion bounds of
  :func:`~twinarm.planner._verification.closest_approach`: a pair whose gap is ``d0, d1`` at the
  ends of an interval of width ``w`` of an edge with the pair's bound ``B`` over the whole edge
  (:meth:`~twinarm.planner._scene.Scene.bounds`) keeps ``(d0 + d1 - w B) / 2``; the interval is
  safe if every pair keeps ``clearance``. An uncertain interval is cut into
  :data:`SUBDIVISIONS` pieces, down to :data:`MAX_SUBDIVISION_DEPTH` levels, after which an
  edge still uncertain is refused; an edge with a cut point below ``clearance`` is refused at
  once. One compiled kernel does it edge by edge (:func:`.kernels._edges.certify`: depth first,
  the first failure ends the edge, a pair certified on an interval is not evaluated on its
  pieces).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from ._errors import INVALID_INPUT, PlanningError
from ._kinematics import pair_constants, pair_points
from ._layout import JOINT_COUNT, JOINTS_PER_ARM
from ._model import FLANGE_FRAME, RobotModel
from ._scene import Scene, build_scene
from ._verification import (
    POSITION_TOLERANCE,
    hand_direction_cosines,
    least_hand_cosines,
)
from .kernels import compiled, writable

SUBDIVISIONS = 8
"""Pieces each uncertified interval of an edge is cut into."""
MAX_SUBDIVISION_DEPTH = 4
"""Levels of subdivision before an edge still uncertified counts as invalid: the finest interval
is 8^-4 = 1/4096 of the edge."""
MAX_CERTIFY_ROWS = 1 << 19
"""Configurations one checker may evaluate between the ends of edges over its life (each with
the pairs not certified there yet; 1 << 17 cut a seeded wide crossing search of the collision
world short, which 1 << 19 plans; the request's budget and deadline bound its time; an edge
refused at its first failure counts no more): once they are
spent, an edge still uncertain counts as invalid. A clearance that the links keep only just,
over many edges, then ends the search instead of subdividing every edge to the deepest level
(a search is a filter: refusing an edge it could not certify is never unsafe)."""
CHECKPOINT_ROWS = 4096
"""Configurations certified between two calls of the checkpoint: a call ends with the edge
during which it reached them (one edge needs at most 7 (1 + 8 + 64 + 512) = 4095; at about
0.7 us a configuration, the checkpoint is called every 3-6 ms)."""
HAND_JOINT = 5
"""Index within an arm of joint 6, the only joint that changes the hand-forearm angle."""
TWO_PI = 2.0 * math.pi


@dataclass(frozen=True, eq=False)
class Validity:
    """Validity of configurations and straight edges of ``model`` at a least surface gap.

    Attributes:
        model: the robot.
        clearance: least surface gap of every checked pair, model units (>= 0).
        scene: the bodies and pairs checked; ``None``: the model's own (its arms, tools and
            surroundings, no obstacles).
        checkpoint: called at the start of every batched question and before each round of
            subdivision; it stops the work by raising (e.g. when the request's deadline has
            passed). ``None``: never stops.
    """

    model: RobotModel
    clearance: float
    scene: Scene | None = None
    checkpoint: Callable[[], None] | None = field(default=None, compare=False)
    _spent: list[int] = field(default_factory=lambda: [0], init=False, repr=False, compare=False)
    """Configurations evaluated between edge ends so far (one mutable count)."""

    def __post_init__(self) -> None:
        if not (isinstance(self.clearance, int | float) and math.isfinite(self.clearance)):
            raise PlanningError(
                INVALID_INPUT, f"clearance must be a finite number, got {self.clearance!r}"
            )
        if not self.clearance >= 0:
            raise PlanningError(INVALID_INPUT, f"clearance must be >= 0, got {self.clearance!r}")
        if self.scene is None:
            object.__setattr__(self, "scene", build_scene(self.model))

    @property
    def _scene(self) -> Scene:
        assert self.scene is not None
        return self.scene

    @classmethod
    def for_request(
        cls,
        model: RobotModel,
        safety_distance: float | None = None,
        margin: float = 0.0,
        scene: Scene | None = None,
    ) -> Validity:
        """The validity of a request: ``clearance = safety * (1 + margin)``, where ``safety`` is
        ``safety_distance`` or, if ``None``, the model's; ``margin`` is dimensionless (e.g. 0.05
        keeps search 5 % clear of what the verification will demand)."""
        safety = model.safety_distance if safety_distance is None else safety_distance
        return cls(model, float(safety) * (1.0 + margin), scene)

    def _check(self) -> None:
        """Call the checkpoint, if any."""
        if self.checkpoint is not None:
            self.checkpoint()

    def _points(self, q: np.ndarray) -> np.ndarray:
        """Characteristic points (N, 2, 5, 3) of q (N, 14), both arms in one batch
        (:func:`~twinarm.planner._kinematics.pair_points`)."""
        return pair_points(self.model, q)

    @cached_property
    def _limits(self) -> tuple[np.ndarray, np.ndarray]:
        """Shapes (14,), (14,), rad: position limits widened by the verification's slack."""
        limits = self.model.position_limits
        return limits[:, 0] - POSITION_TOLERANCE, limits[:, 1] + POSITION_TOLERANCE

    @cached_property
    def _least_hand_cosines(self) -> np.ndarray:
        """Shape (2,): least allowed forearm-hand direction cosine per arm (-inf: no limit)."""
        return least_hand_cosines(self.model)

    @cached_property
    def _hands_limited(self) -> bool:
        """Whether an arm has a hand-forearm limit."""
        return not bool(np.all(np.isneginf(self._least_hand_cosines)))

    @cached_property
    def _hand_dips(self) -> tuple[tuple[int, float], ...]:
        """Per arm with a hand limit that joint 6 can break: (column of joint 6 in q, theta_6 of
        the cosine's minima modulo 2 pi, rad)."""
        dips = []
        for i, arm in enumerate(self.model.arms):
            alpha5, alpha6 = arm.dh[HAND_JOINT - 1, 1], arm.dh[HAND_JOINT, 1]
            gain = -math.sin(alpha5) * math.sin(alpha6)
            lowest = math.cos(alpha5) * math.cos(alpha6) - abs(gain)
            if lowest < self._least_hand_cosines[i]:
                minimum = math.pi if gain > 0 else 0.0
                column = JOINTS_PER_ARM * i + HAND_JOINT
                dips.append((column, minimum - float(arm.dh[HAND_JOINT, 3])))
        return tuple(dips)

    def distances(self, q: np.ndarray) -> np.ndarray:
        """Least surface gap of the checked pairs, shape (N,), model units, of configurations
        q (N, 14), rad (+inf without pairs)."""
        q = _configurations(q, "q")
        return self._scene.least(self._scene.geometry(q))

    def configurations(self, q: np.ndarray) -> np.ndarray:
        """Shape (N,) bool: configurations q (N, 14), rad, within limits, hand-forearm limits
        and every pair at least ``clearance`` apart."""
        q = _configurations(q, "q")
        self._check()
        p = self._points(q)
        return self._in_limits(q) & self._hands_ok(p) & (self._least(q) >= self.clearance)

    def edges(self, q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
        """Shape (M,) bool: the straight joint-space edge from q0[k] to q1[k] (each (M, 14),
        rad) is valid everywhere (see the module docstring)."""
        q0, q1 = _configurations(q0, "q0"), _configurations(q1, "q1")
        if q0.shape != q1.shape:
            raise PlanningError(
                INVALID_INPUT,
                f"q0 and q1 must have the same shape, got {list(q0.shape)} and {list(q1.shape)}",
            )
        self._check()
        valid = self._in_limits(q0) & self._in_limits(q1) & self._hand_path_ok(q0, q1)
        if self._hands_limited:
            valid &= self._hands_ok(self._points(q0)) & self._hands_ok(self._points(q1))
        self._certify(q0, q1, valid)
        return valid

    def _certify(self, q0: np.ndarray, q1: np.ndarray, valid: np.ndarray) -> None:
        """Clear ``valid`` (M,) of the edges q0 -> q1 (each (M, 14), rad) with an end closer
        than ``clearance`` or gaps that cannot be certified to stay >= ``clearance``
        (compiled: :func:`.kernels._edges.certify`, in calls of about :data:`CHECKPOINT_ROWS`
        configurations, the checkpoint called between them)."""
        scene = self._scene
        q0, q1 = writable(q0), writable(q1)
        step = q1 - q0
        motion = scene.bounds(np.abs(step))  # (P, M)
        rows, bases = pair_constants(self.model)
        edges = compiled("edges")
        progress = np.zeros(2, dtype=np.int64)
        while True:
            edges.certify(
                q0,
                q1,
                step,
                motion,
                self.clearance,
                SUBDIVISIONS,
                MAX_SUBDIVISION_DEPTH,
                CHECKPOINT_ROWS,
                MAX_CERTIFY_ROWS - self._spent[0],
                rows,
                bases,
                *scene.kernel_bodies,
                FLANGE_FRAME,
                scene.pair_table,
                *scene.kernel_shapes,
                valid,
                progress,
            )
            self._spent[0] += int(progress[edges.SPENT])
            if progress[edges.EDGE] == valid.size:
                return
            self._check()

    def _gaps(self, q: np.ndarray) -> np.ndarray:
        """Shape (P, N): every pair's gap at configurations q (N, 14)."""
        return self._scene.gaps(self._scene.geometry(q))

    def _least(self, q: np.ndarray) -> np.ndarray:
        """Shape (N,): the least gap of configurations q (N, 14)."""
        return self._scene.least(self._scene.geometry(q))

    def _in_limits(self, q: np.ndarray) -> np.ndarray:
        """Shape (N,) bool: q (N, 14) within the position limits."""
        lower, upper = self._limits
        return np.asarray(((q >= lower) & (q <= upper)).all(axis=1))

    def _hands_ok(self, p: np.ndarray) -> np.ndarray:
        """Shape (N,) bool: both hand-forearm angles of points p (N, 2, 5, 3) within limits."""
        if not self._hands_limited:
            return np.ones(p.shape[0], dtype=bool)
        return np.asarray((hand_direction_cosines(p) >= self._least_hand_cosines).all(axis=1))

    def _hand_path_ok(self, q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
        """Shape (M,) bool: no limited arm's joint 6 passes a minimum of its hand cosine."""
        ok = np.ones(q0.shape[0], dtype=bool)
        for column, minimum in self._hand_dips:
            lo = np.minimum(q0[:, column], q1[:, column]) - minimum
            hi = np.maximum(q0[:, column], q1[:, column]) - minimum
            ok &= np.floor(hi / TWO_PI) < np.ceil(lo / TWO_PI)
        return ok


def _configurations(q: np.ndarray, name: str) -> np.ndarray:
    """q as a float array of shape (N, 14); ``INVALID_INPUT`` naming it otherwise."""
    q = np.asarray(q, dtype=float)
    if q.ndim != 2 or q.shape[1] != JOINT_COUNT:
        raise PlanningError(
            INVALID_INPUT, f"{name} must have shape (N, {JOINT_COUNT}), got {list(q.shape)}"
        )
    return q


__all__ = [
    "CHECKPOINT_ROWS",
    "HAND_JOINT",
    "MAX_CERTIFY_ROWS",
    "MAX_SUBDIVISION_DEPTH",
    "SUBDIVISIONS",
    "TWO_PI",
    "Validity",
]
