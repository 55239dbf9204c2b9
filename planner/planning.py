"""The planner's entry point: validate, run the three stages, time-parameterise, verify."""

from __future__ import annotations

import math
import time
from collections.abc import Sequence

import numpy as np

from .errors import (
    INVALID_INPUT,
    NO_COLLISION_FREE_PATH,
    OUT_OF_LIMITS,
    UNREACHABLE,
    PlanningError,
)
from .kinematics import WRIST
from .model import RobotModel
from .path import ArmPath
from .result import (
    LINK_NAMES,
    PLANNER_VERSION,
    Clearance,
    Plan,
    PlanOptions,
    Report,
    Timing,
    Trajectory,
    Waypoint,
)
from .time_law import Samples, parameterise
from .verification import (
    ClosestApproach,
    arm_points,
    check_hands,
    check_limits,
    closest_approach,
    link_distances,
)
from .wrists import WristPath, plan_wrists

PUSH_FACTORS = (1.0, 1.5, 2.0, 3.0)
"""Wrist separations tried in turn, as multiples of the safety distance: the first is the
paper's r_t; larger ones give the other links room. An attempt whose wrist path is the same
as the previous one's (no closer approach to push) is skipped."""
PUSH_MARGIN = 0.05
"""A push restores the separation times (1 + this), which ends the paper's recursion."""
RETRIED_CODES = (NO_COLLISION_FREE_PATH, OUT_OF_LIMITS, UNREACHABLE)
"""Failures of one push distance after which the next is tried."""
JOINT_COUNT = 14


def plan(
    model: RobotModel,
    start: Sequence[float] | np.ndarray,
    goal: Sequence[float] | np.ndarray,
    options: PlanOptions | None = None,
) -> Plan:
    """Plan the simultaneous motion of both arms from ``start`` to ``goal``.

    Args:
        model: the robot.
        start, goal: 14 joint positions, rad, in ``model.joint_names`` order.
        options: request options (defaults: the model's safety distance, full limits, 10 ms).

    Returns:
        A verified :class:`Plan` whose first sample is exactly ``start`` and last ``goal``.

    Raises:
        PlanningError: with a stable code, see :mod:`twinarm.planner.errors`.
    """
    clock = time.perf_counter()
    options = options or PlanOptions()
    _check_options(options)
    q_start = _joints(model, "start", start)
    q_goal = _joints(model, "goal", goal)
    safety = model.safety_distance if options.safety_distance is None else options.safety_distance
    velocity = model.velocity_limits * options.velocity_scale
    acceleration = model.acceleration_limits * options.acceleration_scale
    ends = arm_points(model, np.stack([q_start, q_goal]))
    for name, k in (("start", 0), ("goal", 1)):
        _check_endpoint(model, name, ends[k : k + 1], safety)
    if np.array_equal(q_start, q_goal):
        return _rest(model, q_start, safety, time.perf_counter() - clock)
    first_error: PlanningError | None = None
    tried: list[WristPath] = []
    shoulder_line = model.arms[1].shoulder - model.arms[0].shoulder
    for factor in PUSH_FACTORS:
        stages: dict[str, float] = {}
        separation = safety * factor
        push = separation * (1.0 + PUSH_MARGIN)
        try:
            tick = time.perf_counter()
            wrists = plan_wrists(
                ends[0, :, WRIST], ends[1, :, WRIST], separation, shoulder_line, push
            )
            stages["wrists"] = time.perf_counter() - tick
            if any(_same(wrists, other) for other in tried):
                continue
            tried.append(wrists)
            result = _attempt(
                model,
                q_start,
                q_goal,
                wrists,
                safety,
                velocity,
                acceleration,
                options.sample_period,
                stages,
            )
        except PlanningError as error:
            if error.code not in RETRIED_CODES:
                raise
            first_error = first_error or error
            continue
        trajectory, path, samples, approach = result
        elapsed = time.perf_counter() - clock
        report = _report(model, path, samples, approach, safety, push, Timing(elapsed, stages))
        return Plan(trajectory, report)
    assert first_error is not None
    raise first_error


def _rest(model: RobotModel, q: np.ndarray, safety: float, elapsed: float) -> Plan:
    """The plan for start == goal: one sample at rest."""
    zero = np.zeros((1, JOINT_COUNT))
    trajectory = Trajectory(model.joint_names, np.zeros(1), q[None, :].copy(), zero, zero.copy())
    clearance = _clearance(closest_approach(model, q[None, :], safety), trajectory.time_from_start)
    report = Report(
        clearance,
        safety,
        ((), ()),
        0,
        0.0,
        0.0,
        (False, False),
        (False, False),
        PLANNER_VERSION,
        Timing(elapsed, {}),
    )
    return Plan(trajectory, report)


def _clearance(approach: ClosestApproach, time: np.ndarray) -> Clearance:
    """The report's clearance from the verification's closest approach; ``time`` (N,) s are the
    sample times, interpolated at the approach's fractional sample index."""
    index = approach.index
    low = min(math.floor(index), len(time) - 1)
    high = min(low + 1, len(time) - 1)
    when = float(time[low] + (index - low) * (time[high] - time[low]))
    return Clearance(
        approach.distance,
        when,
        (LINK_NAMES[approach.links[0]], LINK_NAMES[approach.links[1]]),
        (_xyz(approach.points[0]), _xyz(approach.points[1])),
    )


def _same(a: WristPath, b: WristPath) -> bool:
    """Whether two stage-1 results are the same path."""
    return np.array_equal(a.times, b.times) and np.array_equal(a.points, b.points)


def _attempt(
    model: RobotModel,
    start: np.ndarray,
    goal: np.ndarray,
    wrists: WristPath,
    safety: float,
    velocity: np.ndarray,
    acceleration: np.ndarray,
    period: float,
    stages: dict[str, float],
) -> tuple[Trajectory, ArmPath, Samples, ClosestApproach]:
    """Build, time-parameterise and verify the motion along one stage-1 result."""
    tick = time.perf_counter()
    path = ArmPath(model, start, goal, wrists)
    path.respect_limits(model.position_limits)
    path.keep_clear(safety, model.position_limits)
    stages["path"] = time.perf_counter() - tick
    tick = time.perf_counter()
    samples = parameterise(
        lambda t: path.evaluate(t)[0], wrists.times, velocity, acceleration, period
    )
    samples.positions[0], samples.positions[-1] = start, goal
    stages["time_law"] = time.perf_counter() - tick
    tick = time.perf_counter()
    check_limits(
        model,
        samples.time,
        samples.positions,
        samples.velocities,
        samples.accelerations,
        velocity,
        acceleration,
    )
    check_hands(model, samples.time, arm_points(model, samples.positions))
    approach = closest_approach(model, samples.positions, safety)
    stages["verification"] = time.perf_counter() - tick
    trajectory = Trajectory(
        model.joint_names,
        samples.time,
        samples.positions,
        samples.velocities,
        samples.accelerations,
    )
    return trajectory, path, samples, approach


def _report(
    model: RobotModel,
    path: ArmPath,
    samples: Samples,
    approach: ClosestApproach,
    safety: float,
    push: float,
    timing: Timing,
) -> Report:
    times = path.wrists.times
    interior = times[1:-1]
    wrists, elbows, hands = path.geometry(interior)
    waypoints = []
    for i, arm in enumerate(model.arms):
        waypoints.append(
            tuple(
                Waypoint(
                    float(t),
                    float(samples.breakpoint_times[k + 1]),
                    _xyz(wrists[k, i]),
                    _xyz(elbows[k, i]),
                    _xyz(wrists[k, i] + arm.hand * hands[k, i]),
                )
                for k, t in enumerate(interior)
            )
        )
    clearance = _clearance(approach, samples.time)
    return Report(
        clearance,
        safety,
        (waypoints[0], waypoints[1]),
        path.wrists.pushes,
        push,
        float(samples.time[-1]),
        path.goal_transition,
        path.arm_angle_adjusted,
        PLANNER_VERSION,
        timing,
    )


def _xyz(v: np.ndarray) -> tuple[float, float, float]:
    return float(v[0]), float(v[1]), float(v[2])


def _check_options(options: PlanOptions) -> None:
    bounded = (
        ("velocity_scale", options.velocity_scale, 1.0),
        ("acceleration_scale", options.acceleration_scale, 1.0),
        ("sample_period", options.sample_period, 1.0),
    )
    for name, value, upper in bounded:
        if not (isinstance(value, int | float) and math.isfinite(value) and 0 < value <= upper):
            raise PlanningError(
                INVALID_INPUT,
                f"options.{name} must be in (0, {upper:g}], got {value!r}",
                {"field": f"options.{name}"},
            )
    distance = options.safety_distance
    if distance is not None and not (
        isinstance(distance, int | float) and math.isfinite(distance) and distance > 0
    ):
        raise PlanningError(
            INVALID_INPUT,
            f"options.safety_distance must be positive, got {distance!r}",
            {"field": "options.safety_distance"},
        )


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
                    "limits": [lo, hi],
                },
            )
    return q


def _check_endpoint(model: RobotModel, name: str, p: np.ndarray, safety: float) -> None:
    """Refuse a start or goal (points (1, 2, 5, 3)) that is itself in collision or bent."""
    try:
        check_hands(model, np.zeros(1), p)
    except PlanningError as error:
        raise PlanningError(
            OUT_OF_LIMITS,
            f"{name}: {error.message.replace(' at t = 0.000 s', '')}",
            {**error.detail, "field": name},
        ) from None
    distances = link_distances(p)[0][0]
    i, j = divmod(int(distances.argmin()), 4)
    if distances[i, j] < safety:
        arm1, arm2 = (arm.name for arm in model.arms)
        raise PlanningError(
            NO_COLLISION_FREE_PATH,
            f"{name}: links {arm1}.{LINK_NAMES[i]} and {arm2}.{LINK_NAMES[j]} are "
            f"{distances[i, j]:.6g} apart, below the safety distance {safety:.6g}",
            {
                "field": name,
                "links": [f"{arm1}.{LINK_NAMES[i]}", f"{arm2}.{LINK_NAMES[j]}"],
                "distance": float(distances[i, j]),
            },
        )


__all__ = ["plan"]
