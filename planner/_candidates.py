"""The candidate motions of a plan, least intervention first, each timed and verified alike.

Every candidate maps a :class:`Request` to a :class:`Motion` (a time-parameterised motion that
passed :func:`verify`) or a :class:`~._errors.Refusal` saying why it has none (one of
:data:`RETRIED_CODES`, after which the next candidate is tried); a failure that ends the request
(a deadline, a bad input) is raised as a :class:`~._errors.PlanningError`:

* :func:`direct`: both arms on the straight joint-space line, closed-form time law.
* :func:`coordinated`: each arm on its own straight line, timing from the coordination diagram.
* :func:`paper`: the paper's stage 1 with the arms' own redundancy, turned towards stages 2 and 3
  where the arms come close (:class:`~._path.OwnRedundancyPath`), then shortened in
  joint space where that verifies and is faster (:func:`shortened`).
* :func:`paper_strategy`: the paper's full strategy (:class:`~._path.StrategyPath`).
* :func:`fallback`: RRT-Connect and shortcutting within the request's budget.

Joint-space polylines (coordinated, fallback) are blended at their corners (C2, no stop); where
the blended motion does not verify, the same polyline with sharp corners (a stop at each) is
tried.
"""

from __future__ import annotations

import hashlib
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from functools import partial, wraps
from typing import TypeVar

import numpy as np

from ._clearance_repair import keep_clear, toward_strategy
from ._coordination import coordinate, straight_line_durations
from ._errors import (
    NO_COLLISION_FREE_PATH,
    OUT_OF_LIMITS,
    UNREACHABLE,
    WORK_LIMIT,
    PlanningError,
    Refusal,
)
from ._fixed_gaps import FixedGapLimitError, fixed_gap_limit
from ._geometry import xyz
from ._kinematics import ELBOW, HAND, WRIST, wrist_shell
from ._limit_repair import respect_limits
from ._line_profile import line_samples
from ._model import RobotModel
from ._path import ArmPath, arm_path
from ._polyline import BLEND_SHARE, Polyline
from ._result import Waypoint
from ._rrt import shortcut
from ._samples import Samples
from ._scene import ARM_ARM, KINDS, Scene
from ._search import find_path
from ._time_law import parameterise
from ._validity import Validity
from ._verification import (
    ClosestApproach,
    arm_points,
    check_hands,
    check_limits,
    closest_approach,
)
from ._work import Meter
from ._wrists import WristPath, plan_wrists

PUSH_FACTORS = (1.0, 1.5, 2.0, 3.0)
"""Wrist separations tried in turn by the paper's candidates, as multiples of the wrist
separation (:attr:`Request.wrist_separation`, the paper's r_t): larger ones give the other links
room. An attempt whose wrist path is the same as the previous one's (no closer approach to
push) is skipped."""
PUSH_MARGIN = 0.05
"""A push restores the separation times (1 + this), which ends the paper's recursion."""
RETRIED_CODES = (NO_COLLISION_FREE_PATH, OUT_OF_LIMITS, UNREACHABLE, WORK_LIMIT)
"""Failures of one push distance (or candidate) after which the next is tried: a path that
passes near a singularity needs too many samples (``WORK_LIMIT``), another may not. They are
returned as :class:`~._errors.Refusal` values (:func:`_attempt`). So is a check between
samples out of work at a fixed gap (:class:`~._fixed_gaps.FixedGapLimitError`), which a
candidate returns before its other variants' refusals (:func:`_kept`), and after which ``auto``
does not run the fallback (:mod:`._planning`)."""
SEARCH_MARGIN = 0.05
"""The searches (coordination diagram, fallback) keep the safety distance plus this share of
the axis distance it stands for (the safety distance plus two of the thinnest link radii), so
that blending their corners and sampling their motion leave the verified gap above it."""
SHORTENING_WAYPOINTS = 48
"""Configurations taken from a verified motion, evenly spaced in time (ends included), as the
polyline that :func:`shortened` shortcuts (more follow the path more closely and cost more
validity checks)."""

Waypoints = tuple[tuple[Waypoint, ...], tuple[Waypoint, ...]]
T = TypeVar("T")


def _attempt(call: Callable[..., T], *args: object) -> T | Refusal:
    """``call(*args)``, or the :class:`~._errors.Refusal` of the planning error it raises with
    one of :data:`RETRIED_CODES` (any other is raised on): the one place where an expected
    failure becomes a value."""
    try:
        return call(*args)
    except PlanningError as error:
        if error.code not in RETRIED_CODES:
            raise
        return Refusal(error)


def at_fixed_gap(refusal: Refusal) -> bool:
    """Whether a refusal is that of a check out of work at a fixed gap
    (:class:`~._fixed_gaps.FixedGapLimitError`)."""
    return isinstance(refusal.error, FixedGapLimitError)


def _kept(kept: Refusal | None, new: Refusal, *, first: bool) -> Refusal:
    """The refusal a candidate keeps of its variants' ``kept`` so far and ``new``: the first or
    the last (``first``), but one at a fixed gap (:func:`at_fixed_gap`) before any other."""
    if kept is None:
        return new
    if at_fixed_gap(kept) != at_fixed_gap(new):
        return kept if at_fixed_gap(kept) else new
    return kept if first else new


def _candidate(
    function: Callable[[Request], Motion | Refusal],
) -> Callable[[Request], Motion | Refusal]:
    """A candidate that returns its expected failures, wherever they are raised inside it (the
    time law, the verification), as :class:`~._errors.Refusal` values."""

    @wraps(function)
    def candidate(request: Request) -> Motion | Refusal:
        return _attempt(function, request)

    return candidate


@dataclass(frozen=True, eq=False)
class Request:
    """What every candidate needs: the validated request, in the planner's units.

    Attributes:
        model: the robot.
        start, goal: shape (14,), rad.
        safety: least surface gap to keep, model units.
        velocity, acceleration: shape (14,), the scaled limits, rad/s and rad/s^2.
        period: output sample period, s.
        budget: the fallback's wall-clock budget, s.
        scene: the bodies and pairs checked (the model's and the request's obstacles and held
            objects).
        meter: the request's deadline (default: none), checked by every candidate.
    """

    model: RobotModel
    start: np.ndarray
    goal: np.ndarray
    safety: float
    velocity: np.ndarray
    acceleration: np.ndarray
    period: float
    budget: float
    scene: Scene
    meter: Meter = field(default_factory=Meter)

    @property
    def wrist_separation(self) -> float:
        """The distance between the wrist axes that keeps the wrist bodies ``safety`` apart:
        the two arms' wrist radii (the largest radius of a link with an end at the wrist,
        frame 5 or 6; the largest link radius if none) plus the safety distance. The paper's
        r_t = 2 r with a gap of 0."""
        radii = []
        for arm in self.model.arms:
            at_wrist = [
                link.radius for link in arm.links if {link.start_frame, link.end_frame} & {5, 6}
            ]
            radii.append(max(at_wrist) if at_wrist else arm.link_radius)
        return float(sum(radii)) + self.safety

    @property
    def search_clearance(self) -> float:
        """The searches' least gap: the safety distance plus :data:`SEARCH_MARGIN` of the axis
        distance it stands for."""
        thinnest = min(link.radius for arm in self.model.arms for link in arm.links)
        return self.safety + SEARCH_MARGIN * (self.safety + 2.0 * thinnest)

    @property
    def seed(self) -> int:
        """A seed derived from the request's bits (the same request, the same seed)."""
        digest = hashlib.blake2b(digest_size=8)
        for values in (self.start, self.goal, self.velocity, self.acceleration):
            digest.update(np.ascontiguousarray(values, dtype=float).tobytes())
        digest.update(np.array([self.safety, self.period]).tobytes())
        return int.from_bytes(digest.digest(), "little")

    def validity(self, scene: Scene | None = None) -> Validity:
        """The searches' validity checker (of ``scene``, default the request's): the
        :attr:`search_clearance`, or halfway between the safety distance and the start's or
        the goal's own least gap where that is less: an edge that starts exactly at the
        checker's clearance can never be certified (the bound between samples needs room), and
        both ends keep the safety distance (they were checked). Its checkpoint is the request's
        deadline."""
        scene = self.scene if scene is None else scene
        ends = Validity(self.model, self.safety, scene).distances(np.stack([self.start, self.goal]))
        room = (self.safety + float(ends.min())) / 2.0
        return Validity(
            self.model, min(self.search_clearance, room), scene, checkpoint=self.meter.check
        )


@dataclass(frozen=True, eq=False)
class Motion:
    """A verified candidate motion and what the report says of it.

    Attributes:
        method: the candidate's name (see :data:`~._result.STRATEGIES`).
        samples: the timed motion.
        approach: its closest approach (from the verification).
        waypoints: per arm, its intermediate points.
        pushes: pushes of stage 1 (paper candidates), else 0.
        push_distance: the separation the pushes restored, model units (0 without pushes).
        goal_transition: per arm, whether the goal needed a joint-space transition.
        arm_angle_adjusted: per arm, whether the elbow or hand left its candidate's rule.
        stages: wall-clock seconds by stage (not deterministic); a motion with other stages
            is a new one (``dataclasses.replace``).
    """

    method: str
    samples: Samples
    approach: ClosestApproach
    waypoints: Waypoints = ((), ())
    pushes: int = 0
    push_distance: float = 0.0
    goal_transition: tuple[bool, bool] = (False, False)
    arm_angle_adjusted: tuple[bool, bool] = (False, False)
    stages: Mapping[str, float] = field(default_factory=dict)

    @property
    def duration(self) -> float:
        """s."""
        return float(self.samples.time[-1])


def verify(request: Request, samples: Samples) -> ClosestApproach:
    """Check a timed motion: limits at every sample, hand-forearm angles, link distances at and
    between samples. Returns the closest approach; raises the first violation, as a
    :class:`~._fixed_gaps.FixedGapLimitError` where the check between samples ran out of work at a
    pair's fixed gap (:func:`~._fixed_gaps.fixed_gap_limit`)."""
    model = request.model
    check_limits(
        model,
        samples.time,
        samples.positions,
        samples.velocities,
        samples.accelerations,
        request.velocity,
        request.acceleration,
    )
    p = None
    if any(arm.min_hand_forearm_angle is not None for arm in model.arms):
        p = arm_points(model, samples.positions)  # computed once, for both checks
        check_hands(model, samples.time, p)
    request.meter.check()
    try:
        return closest_approach(
            request.scene, samples.positions, request.safety, p, request.meter.check
        )
    except PlanningError as error:
        if error.code == WORK_LIMIT:
            ended = fixed_gap_limit(request.scene, samples.positions, request.safety)
            if ended is not None:
                raise ended from error
        raise


def _pin_ends(request: Request, samples: Samples) -> Samples:
    """The samples with their first and last positions exactly the start and the goal."""
    return samples.pinned(request.start, request.goal)


# --- direct ---------------------------------------------------------------------------------------


@_candidate
def direct(request: Request) -> Motion | Refusal:
    """Both arms on the straight joint-space line (the least intervention of all)."""
    tick = time.perf_counter()
    samples = line_samples(
        request.start, request.goal, request.velocity, request.acceleration, request.period
    )
    approach = verify(request, samples)
    return Motion(
        method="direct",
        samples=samples,
        approach=approach,
        stages={"direct": time.perf_counter() - tick},
    )


# --- joint-space polylines ----------------------------------------------------------------------


def _polyline_motion(request: Request, method: str, points: np.ndarray) -> Motion | Refusal:
    """Time and verify the polyline through ``points`` (K, 14): blended first, then with a
    stop at each corner; the refusal of the sharp one if neither verifies (of one that ends
    the search, :func:`_kept`)."""
    error: Refusal | None = None
    for share in (None, 0.0):
        line = (
            Polyline.through(points, request.velocity)
            if share is None
            else Polyline.through(points, request.velocity, share)
        )
        if line.corners == 0 and share == 0.0:
            break
        timed = _attempt(_timed_line, request, line)
        if isinstance(timed, Refusal):
            error = _kept(error, timed, first=False)
            continue
        samples, approach = timed
        return Motion(
            method=method,
            samples=samples,
            approach=approach,
            waypoints=_joint_waypoints(request, line, samples),
        )
    assert error is not None
    return error


def _timed_line(request: Request, line: Polyline) -> tuple[Samples, ClosestApproach]:
    """The polyline's samples, timed and verified, and their closest approach."""
    samples = _pin_ends(
        request,
        parameterise(
            line,
            line.breakpoints,
            request.velocity,
            request.acceleration,
            request.period,
            line.resolution,
            request.meter.check,
        ),
    )
    return samples, verify(request, samples)


def _joint_waypoints(request: Request, line: Polyline, samples: Samples) -> Waypoints:
    """Per arm, the polyline's interior waypoints as report waypoints (FK points, and the time
    at which the motion passes each)."""
    if line.corners == 0:
        return (), ()
    interior = line.waypoints[1:-1]
    fractions = np.cumsum(
        np.linalg.norm(np.diff(line.waypoints, axis=0) / line.velocity_limits, axis=1)
    )
    t = fractions[:-1] / fractions[-1]
    when = np.interp(t, samples.path_parameter, samples.time)
    p = arm_points(request.model, interior)
    return tuple(
        tuple(
            Waypoint(
                path_parameter=float(t[k]),
                time=float(when[k]),
                wrist=xyz(p[k, i, WRIST]),
                elbow=xyz(p[k, i, ELBOW]),
                hand=xyz(p[k, i, HAND]),
            )
            for k in range(len(interior))
        )
        for i in range(2)
    )  # type: ignore[return-value]


@_candidate
def coordinated(request: Request) -> Motion | Refusal:
    """Each arm on its own straight joint line, one yielding to the other where they meet."""
    tick = time.perf_counter()
    _own_lines_clear(request)
    arm_times = straight_line_durations(
        request.start, request.goal, request.velocity, request.acceleration
    )
    points = coordinate(request.start, request.goal, request.validity(), tuple(arm_times))
    if points is None:
        raise PlanningError(
            NO_COLLISION_FREE_PATH,
            "coordinated: no timing of the two straight joint lines keeps the arms apart",
            {"method": "coordinated"},
        )
    motion = _polyline_motion(request, "coordinated", points)
    if isinstance(motion, Refusal):
        return motion
    return replace(motion, stages={**motion.stages, "coordinated": time.perf_counter() - tick})


def _own_lines_clear(request: Request) -> None:
    """Refuse a coordination whose timing cannot help: an arm whose own straight joint line
    comes too close to the surroundings, the obstacles or itself (a timing only avoids the
    other arm)."""
    scene = request.scene
    arm_arm = KINDS.index(ARM_ARM)
    arm_of = scene.body_arm[scene.pair_bodies[:, 0]] if scene.pair_count else np.zeros(0, int)
    for m, arm in enumerate(request.model.arms):
        own = scene.subset((scene.pair_kind != arm_arm) & (arm_of == m))
        if own.pair_count == 0:
            continue
        validity = request.validity(own)
        if not bool(validity.edges(request.start[None], request.goal[None])[0]):
            raise PlanningError(
                NO_COLLISION_FREE_PATH,
                f"coordinated: the own straight joint line of arm {arm.name!r} is not clear of "
                "the surroundings, the obstacles or the arm itself; no timing can help",
                {"method": "coordinated", "arm": arm.name},
            )


@_candidate
def fallback(request: Request) -> Motion | Refusal:
    """RRT-Connect in the 14-D joint space, shortcut, blended and verified, within the budget."""
    tick = time.perf_counter()
    validity = request.validity()
    limits = request.model.position_limits
    try:
        points = find_path(
            request.start,
            request.goal,
            replace(validity, checkpoint=_search_checkpoint(request)),
            limits,
            request.velocity,
            request.acceleration,
            request.seed,
            request.budget,
        )
    except _BudgetSpent:
        points = None
    if points is None:
        raise PlanningError(
            NO_COLLISION_FREE_PATH,
            f"fallback: no collision-free joint path found within the budget of "
            f"{request.budget:g} s",
            {"method": "fallback", "budget": request.budget},
        )
    points = shortcut(points, validity, request.seed, request.velocity, request.acceleration)
    motion = _polyline_motion(request, "fallback", points)
    if isinstance(motion, Refusal):
        return motion
    return replace(motion, stages={**motion.stages, "fallback": time.perf_counter() - tick})


class _BudgetSpent(Exception):  # noqa: N818 (a signal, not an error)
    """Raised inside the fallback's search when its budget has passed."""


def _search_checkpoint(request: Request) -> Callable[[], None]:
    """The checkpoint of the fallback's validity calls: the request's deadline, and the budget
    (from now), so that no single validity call outlasts the budget by more than one round."""
    end = time.monotonic() + request.budget

    def checkpoint() -> None:
        request.meter.check()
        if time.monotonic() >= end:
            raise _BudgetSpent

    return checkpoint


# --- the paper's method -------------------------------------------------------------------------


def _same_wrist_path(a: WristPath, b: WristPath) -> bool:
    """Whether two stage-1 results are the same path."""
    return np.array_equal(a.times, b.times) and np.array_equal(a.points, b.points)


def _paper_motion(request: Request, method: str, least_intervention: bool) -> Motion | Refusal:
    """Stage 1 at each of :data:`PUSH_FACTORS`, then the path and its repairs, timed and
    verified; the first that verifies, else the first push distance's refusal."""
    model = request.model
    ends = arm_points(model, np.stack([request.start, request.goal]))
    shoulder_line = model.arms[1].shoulder - model.arms[0].shoulder
    shells = (
        np.stack([arm.shoulder for arm in model.arms]),
        np.array([wrist_shell(arm) for arm in model.arms]),
    )
    first_error: Refusal | None = None
    tried: list[WristPath] = []
    axis = request.wrist_separation
    for factor in PUSH_FACTORS:
        separation = axis * factor
        push = separation * (1.0 + PUSH_MARGIN)
        stages: dict[str, float] = {}
        tick = time.perf_counter()
        wrists = _attempt(
            plan_wrists,
            ends[0, :, WRIST],
            ends[1, :, WRIST],
            separation,
            shoulder_line,
            push,
            shells,
        )
        if isinstance(wrists, Refusal):
            first_error = _kept(first_error, wrists, first=True)
            continue
        stages["wrists"] = time.perf_counter() - tick
        if any(_same_wrist_path(wrists, other) for other in tried):
            continue
        tried.append(wrists)
        attempt = partial(
            _paper_attempt,
            request,
            method,
            push=push,
            stages=stages,
            least_intervention=least_intervention,
        )
        motion = _blended_then_sharp(attempt, wrists)
        if isinstance(motion, Motion):
            return motion
        first_error = _kept(first_error, motion, first=True)
    assert first_error is not None
    return first_error


def _blended_then_sharp(
    attempt: Callable[[WristPath], Motion], wrists: WristPath
) -> Motion | Refusal:
    """``attempt`` along stage 1's ``wrists`` with their corners blended where they push, then
    with sharp corners; the sharp one's refusal if neither verifies (of one that ends the
    search, :func:`_kept`)."""
    blended: Refusal | None = None
    if wrists.pushes:
        tried = _attempt(attempt, replace(wrists, blend_share=BLEND_SHARE))
        if isinstance(tried, Motion):
            return tried
        blended = tried
    sharp = _attempt(attempt, wrists)
    return sharp if isinstance(sharp, Motion) else _kept(blended, sharp, first=False)


def _paper_attempt(
    request: Request,
    method: str,
    wrists: WristPath,
    *,
    push: float,
    least_intervention: bool,
    stages: dict[str, float],
) -> Motion:
    """Build, time-parameterise and verify the motion along one stage-1 result."""
    model = request.model
    tick = time.perf_counter()
    path = arm_path(model, request.start, request.goal, wrists, least_intervention)
    axis = request.wrist_separation  # the paper's method steers by axis distances
    if least_intervention:
        path = toward_strategy(path, axis)
    path = respect_limits(path, model.position_limits, axis)
    path = keep_clear(path, axis, model.position_limits)
    stages["path"] = time.perf_counter() - tick
    tick = time.perf_counter()
    samples = _pin_ends(
        request,
        parameterise(
            lambda t: path.evaluate(t)[0],
            wrists.breakpoints,
            request.velocity,
            request.acceleration,
            request.period,
            len(wrists.times) - len(wrists.breakpoints) + 1,
            request.meter.check,
        ),
    )
    stages["time_law"] = time.perf_counter() - tick
    tick = time.perf_counter()
    approach = verify(request, samples)
    stages["verification"] = time.perf_counter() - tick
    return Motion(
        method=method,
        samples=samples,
        approach=approach,
        waypoints=_wrist_waypoints(model, path, samples),
        pushes=wrists.pushes,
        push_distance=push if wrists.pushes else 0.0,
        goal_transition=path.goal_transition,
        arm_angle_adjusted=path.arm_angle_adjusted,
        stages={f"{method}.{name}": value for name, value in stages.items()},
    )


def _wrist_waypoints(model: RobotModel, path: ArmPath, samples: Samples) -> Waypoints:
    """Per arm, stage 1's intermediate points with the path's elbow and hand there."""
    interior = path.wrists.times[1:-1]
    wrists, elbows, hands = path.geometry(interior)
    when = np.interp(interior, samples.path_parameter, samples.time)
    return tuple(
        tuple(
            Waypoint(
                path_parameter=float(t),
                time=float(when[k]),
                wrist=xyz(wrists[k, i]),
                elbow=xyz(elbows[k, i]),
                hand=xyz(wrists[k, i] + arm.hand * hands[k, i]),
            )
            for k, t in enumerate(interior)
        )
        for i, arm in enumerate(model.arms)
    )  # type: ignore[return-value]


@_candidate
def paper(request: Request) -> Motion | Refusal:
    """The paper's method with least intervention (see :mod:`._path`), shortened where that
    verifies and is faster (:func:`shortened`)."""
    motion = _paper_motion(request, "paper", least_intervention=True)
    return motion if isinstance(motion, Refusal) else shortened(request, motion)


def shortened(request: Request, motion: Motion) -> Motion:
    """``motion``, or a faster verified motion through shortcuts of its path.

    :data:`SHORTENING_WAYPOINTS` configurations of ``motion`` (evenly in time) form a polyline
    that :func:`~._rrt.shortcut` shortens with the searches' validity (seeded from the request);
    when that drops waypoints, the shorter polyline is blended, timed and verified like the
    other polylines (:func:`_polyline_motion`). The result is returned only if it verifies and
    takes less time; its waypoints are then the polyline's corners, and pushes, goal
    transitions and arm-angle adjustments stay those of the motion it was made from (also
    when the check of the shorter one runs out of work at a fixed gap: ``motion`` is verified).
    """
    tick = time.perf_counter()
    positions = motion.samples.positions
    picked = np.unique(np.round(np.linspace(0, len(positions) - 1, SHORTENING_WAYPOINTS)))
    points = positions[picked.astype(int)]
    shorter_points = shortcut(
        points, request.validity(), request.seed, request.velocity, request.acceleration
    )
    stages = {**motion.stages}
    key = f"{motion.method}.shortcut"
    if len(shorter_points) >= len(points):
        stages[key] = time.perf_counter() - tick
        return replace(motion, stages=stages)
    shorter = _polyline_motion(request, motion.method, shorter_points)
    stages[key] = time.perf_counter() - tick
    if isinstance(shorter, Refusal) or shorter.duration >= motion.duration:
        return replace(motion, stages=stages)
    return replace(
        shorter,
        pushes=motion.pushes,
        push_distance=motion.push_distance,
        goal_transition=motion.goal_transition,
        arm_angle_adjusted=motion.arm_angle_adjusted,
        stages=stages,
    )


@_candidate
def paper_strategy(request: Request) -> Motion | Refusal:
    """The paper's full strategy: the motion passes through the strategy's posture."""
    return _paper_motion(request, "paper_strategy", least_intervention=False)


CANDIDATES: dict[str, Callable[[Request], Motion | Refusal]] = {
    "direct": direct,
    "coordinated": coordinated,
    "paper": paper,
    "paper_strategy": paper_strategy,
    "fallback": fallback,
}
"""Each candidate by its name in :data:`~._result.STRATEGIES`."""

__all__ = [
    "CANDIDATES",
    "PUSH_FACTORS",
    "PUSH_MARGIN",
    "RETRIED_CODES",
    "SEARCH_MARGIN",
    "SHORTENING_WAYPOINTS",
    "Motion",
    "Request",
    "T",
    "Waypoints",
    "at_fixed_gap",
    "coordinated",
    "direct",
    "fallback",
    "paper",
    "paper_strategy",
    "shortened",
    "verify",
]
