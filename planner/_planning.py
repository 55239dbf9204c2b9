"""The planner's entry point: validate the request, try the candidates, report.

The candidates (:mod:`._candidates`) are tried least intervention first; each is timed and
verified by the same checks, and a plan is never returned unverified. For ``auto``: ``direct``
when it verifies (nothing is shorter than the straight joint line); else the shorter verified of
``coordinated`` and ``paper``; else ``fallback``. A named strategy tries that candidate alone.

Every request's work is bounded: the candidates' sample counts and the verification's
subdivision by fixed limits (``WORK_LIMIT``; before any candidate where the safety distance is
one the verification could not show any motion keeps, at a gap that no joint changes, and
without the fallback after a check that ran out of work at such a gap: :mod:`._fixed_gaps`,
:data:`FALLBACK_ROUND`), the fallback's search by ``options.budget``, and all of it by the caller's
deadline (``DEADLINE_EXCEEDED``, :mod:`._work`).
"""

from __future__ import annotations

import math
import pickle
import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from ._candidates import CANDIDATES, Motion, Request, at_fixed_gap
from ._errors import (
    INVALID_INPUT,
    OUT_OF_LIMITS,
    PlanningError,
    Refusal,
)
from ._fixed_gaps import fixed_gap_refusal
from ._geometry import xyz
from ._layout import ARM_COUNT, JOINT_COUNT
from ._line_profile import bang_bang_duration
from ._model import RobotModel
from ._result import (
    PLANNER_VERSION,
    VERIFIED,
    Attempt,
    Clearance,
    Plan,
    PlanOptions,
    Report,
    Timing,
    Trajectory,
)
from ._samples import MAX_SAMPLES, too_many_samples
from ._scene import Scene, SceneCache, build_scene
from ._verification import (
    ClosestApproach,
    arm_points,
    closest_approach,
    hand_message,
    hand_violation,
    in_collision,
)
from ._work import Meter
from ._world import shapes_from_documents

MAX_OBSTACLES = 256
"""Most obstacles a request may give."""
MAX_HELD = 8
"""Most held shapes per arm."""

DEFAULT_OPTIONS = PlanOptions()
"""The options of a request that gives none (immutable, so shared)."""
FALLBACK_ROUND = ("fallback",)
"""The last round of ``auto``: the search, bounded by ``options.budget`` only. Not run after the
check between samples of an earlier candidate has run out of work at a fixed gap
(:class:`~._fixed_gaps.FixedGapLimitError`): the search would certify its edges at least half
that margin below the same gap, each near it to the deepest level, for as long as its budget
lasts (see :mod:`._fixed_gaps`); the request is refused with that check's refusal, which names the
safety distance the motion's check resolves."""
AUTO_ORDER = (("direct",), ("coordinated", "paper"), FALLBACK_ROUND)
"""The candidates of ``auto``, in rounds: the shortest verified motion of the first round that
has one is returned."""


def plan(
    model: RobotModel,
    start: Sequence[float] | np.ndarray,
    goal: Sequence[float] | np.ndarray | None = None,
    options: PlanOptions | None = None,
    *,
    goal_poses: Any = None,
    obstacles: Sequence[Any] = (),
    held: Sequence[Sequence[Any]] = ((), ()),
    deadline: float | None = None,
) -> Plan:
    """Plan the simultaneous motion of both arms from ``start`` to ``goal``.

    Args:
        model: the robot.
        start, goal: 14 joint positions, rad, in ``model.joint_names`` order.
        goal_poses: instead of ``goal`` (exactly one of them): one tool-frame pose per arm;
            the goal configuration is chosen by :func:`~._pose_goals.plan_to_poses`.
        options: request options (defaults: the model's safety distance, full limits, 10 ms,
            strategy ``auto``).
        obstacles: at most :data:`MAX_OBSTACLES` shapes (documents or
            :mod:`~twinarm.planner._world` shapes), world frame, ids ``obstacle.<name>``.
        held: per arm, at most :data:`MAX_HELD` shapes (no planes) held in the hand, in the
            arm's flange frame, ids ``<arm>.held.<name>``.
        deadline: absolute ``time.monotonic()`` value, s, after which planning stops with
            ``DEADLINE_EXCEEDED`` (``None``: none); ``options.timeout``, if given, sets one
            too, that long after the call, and the earlier of the two holds.

    Returns:
        A verified :class:`Plan` whose first sample is exactly ``start`` and last ``goal``.

    Raises:
        PlanningError: with a stable code, see :mod:`twinarm.planner._errors`; when every
            candidate was refused, the error of the most promising one (the last tried) with
            every attempt in ``detail["tried"]``.
    """
    if goal_poses is not None or goal is None:
        from ._pose_goals import plan_to_poses

        return plan_to_poses(
            model,
            start,
            goal_poses,
            options,
            goal=goal,
            obstacles=obstacles,
            held=held,
            deadline=deadline,
        )
    clock = time.perf_counter()
    options = options or DEFAULT_OPTIONS
    meter = Meter(_deadline(deadline, options.timeout))
    q_start = _joints(model, "start", start)
    q_goal = _joints(model, "goal", goal)
    scene = request_scene(model, obstacles, held)
    safety = model.safety_distance if options.safety_distance is None else options.safety_distance
    if _same_joints(q_start, q_goal):
        _check_endpoints(scene, q_start, q_goal, safety)
        return _rest(scene, q_start, safety, time.perf_counter() - clock)
    request = Request(
        model=model,
        start=q_start,
        goal=q_goal,
        safety=safety,
        velocity=model.velocity_limits * options.velocity_scale,
        acceleration=model.acceleration_limits * options.acceleration_scale,
        period=options.sample_period,
        budget=options.budget,
        scene=scene,
        meter=meter,
    )
    _check_samples(request)
    refusal = fixed_gap_refusal(scene, q_start, q_goal, safety)
    if refusal is not None:
        _check_endpoints(scene, q_start, q_goal, safety)  # a start or goal in collision first
        raise refusal
    rounds = AUTO_ORDER if options.strategy == "auto" else ((options.strategy,),)
    attempts: list[Attempt] = []
    stages: dict[str, float] = {}
    last_error: PlanningError | None = None
    ends_checked = False
    fixed_gap: PlanningError | None = None  # the first check out of work at a fixed gap
    for methods in rounds:
        if fixed_gap is not None and methods == FALLBACK_ROUND and len(rounds) > 1:
            break  # auto: the fallback's budget would be spent on the same gap
        if methods != ("direct",) and not ends_checked:
            _check_endpoints(scene, q_start, q_goal, safety)
            ends_checked = True
        best: Motion | None = None
        for method in methods:
            tick = time.perf_counter()
            meter.candidate = method
            meter.check()
            try:
                motion = CANDIDATES[method](request)
            except PlanningError:
                if not ends_checked:  # a refused start or goal is the better answer
                    _check_endpoints(scene, q_start, q_goal, safety)
                raise
            if isinstance(motion, Refusal):
                stages[method] = time.perf_counter() - tick
                attempts.append(Attempt(method=method, outcome=motion.code, message=motion.message))
                last_error = motion.error
                if at_fixed_gap(motion) and fixed_gap is None:
                    fixed_gap = motion.error
                continue
            stages.update(motion.stages)  # the candidate's own parts, e.g. "paper.path"
            stages[method] = time.perf_counter() - tick
            attempts.append(Attempt(method=method, outcome=VERIFIED, duration=motion.duration))
            if best is None or motion.duration < best.duration:
                best = motion
        if best is not None:
            if not (ends_checked or _ends_covered(best, q_start, q_goal)):
                _check_endpoints(scene, q_start, q_goal, safety)
            timing = Timing(total=time.perf_counter() - clock, stages=stages)
            return _plan(model, best, safety, tuple(attempts), timing)
    if not ends_checked:
        _check_endpoints(scene, q_start, q_goal, safety)
    assert last_error is not None
    raise _tried(fixed_gap or last_error, attempts)


def _tried(error: PlanningError, attempts: Sequence[Attempt]) -> PlanningError:
    """``error`` with every candidate's attempt in ``detail["tried"]``."""
    return PlanningError(
        error.code,
        error.message,
        {
            **error.detail,
            "tried": [
                {"method": a.method, "code": a.outcome, "message": a.message} for a in attempts
            ],
        },
    )


def _plan(
    model: RobotModel,
    motion: Motion,
    safety: float,
    tried: tuple[Attempt, ...],
    timing: Timing,
) -> Plan:
    """The plan of a verified candidate motion."""
    samples = motion.samples
    trajectory = Trajectory(
        joint_names=model.joint_names,
        time_from_start=samples.time,
        positions=samples.positions,
        velocities=samples.velocities,
        accelerations=samples.accelerations,
    )
    clearance, clearances = _clearances(motion.approach, samples.time)
    report = Report(
        clearance=clearance,
        clearances=clearances,
        safety_distance=safety,
        intermediate_points=motion.waypoints,
        pushes=motion.pushes,
        push_distance=motion.push_distance,
        duration=motion.duration,
        goal_transition=motion.goal_transition,
        arm_angle_adjusted=motion.arm_angle_adjusted,
        planner_version=PLANNER_VERSION,
        timing=timing,
        method=motion.method,
        tried=tried,
    )
    return Plan(trajectory=trajectory, report=report)


def _rest(scene: Scene, q: np.ndarray, safety: float, elapsed: float) -> Plan:
    """The plan for start == goal: one sample at rest."""
    model = scene.model
    zero = np.zeros((1, JOINT_COUNT))
    trajectory = Trajectory(
        joint_names=model.joint_names,
        time_from_start=np.zeros(1),
        positions=q[None, :].copy(),
        velocities=zero,
        accelerations=zero.copy(),
    )
    clearance, clearances = _clearances(
        closest_approach(scene, q[None, :], safety), trajectory.time_from_start
    )
    report = Report(
        clearance=clearance,
        clearances=clearances,
        safety_distance=safety,
        intermediate_points=((), ()),
        pushes=0,
        push_distance=0.0,
        duration=0.0,
        goal_transition=(False, False),
        arm_angle_adjusted=(False, False),
        planner_version=PLANNER_VERSION,
        timing=Timing(total=elapsed, stages={}),
        method="direct",
        tried=(Attempt(method="direct", outcome=VERIFIED, duration=0.0),),
    )
    return Plan(trajectory=trajectory, report=report)


def _clearances(
    approach: ClosestApproach, time: np.ndarray
) -> tuple[Clearance, tuple[Clearance, ...]]:
    """The report's least clearance and the least of each kind, from the verification's
    closest approach; ``time`` (N,) s are the sample times. The least is the first of the
    kinds' with its gap (the same clearance: it is made once)."""
    each = tuple(_clearance(kind, time) for kind in approach.by_kind)
    least = next((c for c in each if c.gap == approach.gap and c.kind == approach.kind), None)
    return (_clearance(approach, time) if least is None else least), each


def _clearance(approach: ClosestApproach, time: np.ndarray) -> Clearance:
    """A report clearance from one closest approach; ``time`` (N,) s are the sample times,
    interpolated at the approach's fractional sample index."""
    index = approach.index
    low = min(math.floor(index), len(time) - 1)
    high = min(low + 1, len(time) - 1)
    when = float(time[low] + (index - low) * (time[high] - time[low]))
    a, b = approach.points
    return Clearance(
        kind=approach.kind,
        gap=float(approach.gap),
        time=when,
        bodies=approach.bodies,
        points=(xyz(a), xyz(b)),
    )


_DOCUMENT_SCENES: SceneCache[bytes] = SceneCache()
"""The scenes of obstacle and held documents that were valid, by their pickled bytes: a request
that brings the same documents again skips their validation (about 15 us a shape) and the
scene's look-up by shape."""


def request_scene(
    model: RobotModel, obstacles: Sequence[Any], held: Sequence[Sequence[Any]]
) -> Scene:
    """The scene of a request: validated obstacles and held objects with the model's bodies
    (the same scene object for the same documents, :data:`_DOCUMENT_SCENES`).

    Raises:
        PlanningError: ``INVALID_INPUT`` naming the field path of a malformed shape.
    """
    key = _documents_key(obstacles, held)
    found = None if key is None else _DOCUMENT_SCENES.get(model, key)
    if found is not None:
        return found
    scene = _parsed_scene(model, obstacles, held)
    if key is not None:
        _DOCUMENT_SCENES.keep(model, key, scene)
    return scene


def _documents_key(obstacles: Sequence[Any], held: Sequence[Sequence[Any]]) -> bytes | None:
    """The documents' pickled bytes (equal bytes: equal documents, floats bit for bit), or
    ``None`` for documents that do not pickle (then nothing is kept)."""
    try:
        return pickle.dumps((obstacles, held), protocol=pickle.HIGHEST_PROTOCOL)
    except (pickle.PicklingError, TypeError, AttributeError, RecursionError, ValueError):
        return None


def _parsed_scene(
    model: RobotModel, obstacles: Sequence[Any], held: Sequence[Sequence[Any]]
) -> Scene:
    """:func:`request_scene`, built: the documents validated, then the scene."""
    parsed = shapes_from_documents(list(obstacles), "$.obstacles", True, limit=MAX_OBSTACLES)
    if not isinstance(held, list | tuple) or len(held) != ARM_COUNT:
        raise PlanningError(
            INVALID_INPUT,
            f"held must be {ARM_COUNT} lists of shapes (first arm, second arm)",
            {"field": "$.held", "path": "$.held"},
        )
    first, second = (
        shapes_from_documents(list(shapes), f"$.held[{m}]", False, limit=MAX_HELD)
        for m, shapes in enumerate(held)
    )
    return build_scene(model, parsed, (first, second))


def _check_samples(request: Request) -> None:
    """Refuse, as ``WORK_LIMIT``, a request whose fastest motion, the straight joint line at its
    limits, already needs more than :data:`~._samples.MAX_SAMPLES` samples: no candidate is
    faster, so none is tried."""
    least = bang_bang_duration(request.goal - request.start, request.velocity, request.acceleration)
    if least / request.period > MAX_SAMPLES:
        raise too_many_samples(least, request.period)


def _deadline(deadline: float | None, timeout: float | None) -> float | None:
    """The earlier of ``deadline`` and ``timeout`` s from now (``time.monotonic()`` values, s);
    ``None`` when neither is given."""
    if timeout is None:
        return deadline
    own = time.monotonic() + timeout
    return own if deadline is None else min(deadline, own)


def _joints(model: RobotModel, name: str, values: Sequence[float] | np.ndarray) -> np.ndarray:
    """Validate 14 joint positions: finite and within limits."""
    try:
        q = np.array(values, dtype=float)
    except (TypeError, ValueError) as error:
        raise PlanningError(
            INVALID_INPUT, f"{name} must be {JOINT_COUNT} numbers (rad)", {"field": name}
        ) from error
    if q.shape != (JOINT_COUNT,):
        raise PlanningError(
            INVALID_INPUT,
            f"{name} must have {JOINT_COUNT} joint positions "
            f"(rad, in the model's joint_names order), got shape {list(q.shape)}",
            {"field": name},
        )
    limits = model.position_limits
    if bool((np.isfinite(q) & (q >= limits[:, 0]) & (q <= limits[:, 1])).all()):
        return q  # the common case at once; else the first bad joint, named, below
    for j, value in enumerate(q):
        joint = model.joint_names[j]
        if not math.isfinite(value):
            raise PlanningError(
                INVALID_INPUT,
                f"{name}[{j}] ({joint}) must be finite, got {value}",
                {"field": f"{name}[{j}]", "joint": joint},
            )
        lo, hi = limits[j]
        if not lo <= value <= hi:
            raise PlanningError(
                OUT_OF_LIMITS,
                f"{name}[{j}] ({joint}) = {value:.6g} rad is outside its limits "
                f"[{lo:.6g}, {hi:.6g}]",
                {
                    "field": f"{name}[{j}]",
                    "joint": joint,
                    "value": float(value),
                    "limits": [float(lo), float(hi)],
                },
            )
    return q


def _ends_covered(motion: Motion, q_start: np.ndarray, q_goal: np.ndarray) -> bool:
    """Whether the verification of ``motion`` also checked the start and the goal as
    :func:`_check_endpoints` would: its first and last samples are exactly them, and the
    verification holds every sample to the same hand limits and safety distance."""
    positions = motion.samples.positions
    return _same_joints(positions[0], q_start) and _same_joints(positions[-1], q_goal)


def _same_joints(a: np.ndarray, b: np.ndarray) -> bool:
    """Whether joint vectors a, b (each (14,), rad) are equal element by element (as
    ``np.array_equal`` of arrays of one shape, without its checks' cost)."""
    return bool((a == b).all())


def _check_endpoints(scene: Scene, q_start: np.ndarray, q_goal: np.ndarray, safety: float) -> None:
    """Refuse a start or a goal (each (14,), rad) that is itself bent (``OUT_OF_LIMITS``) or in
    collision (``IN_COLLISION``): both in one batch, the start's error first."""
    model = scene.model
    ends = np.stack([q_start, q_goal])
    p = arm_points(model, ends)
    g = scene.geometry(ends)
    gaps = scene.gaps(g)
    for k, name in enumerate(("start", "goal")):
        violation = hand_violation(model, p[k : k + 1])
        if violation is not None:
            del violation["sample"]
            raise PlanningError(
                OUT_OF_LIMITS, f"{name}: {hand_message(violation)}", {**violation, "field": name}
            )
        if gaps.shape[0] and float(gaps[:, k].min()) < safety:
            raise in_collision(scene, name, gaps[:, k], g, k, safety)


__all__ = ["plan"]
