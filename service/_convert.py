"""Conversion between the planner's types and the contract's messages (the only bridge).

numpy arrays become lists here (msgspec cannot encode numpy values); nothing is computed.
"""

from __future__ import annotations

from typing import Any, cast

import msgspec
import numpy as np
from twinarm.planner._result import Attempt, Clearance, Plan, PlanOptions, PoseGoalChoice, Waypoint
from twinarm.schemas import messages
from twinarm.schemas._arrays import encode_msgpack_floats
from twinarm.schemas._codec import JSON, MSGPACK


def plan_options(options: messages.PlanOptions | None) -> PlanOptions:
    """The planner's options from a request's; an absent option keeps the planner's default."""
    if options is None:
        return PlanOptions()
    given: dict[str, Any] = {
        name: getattr(options, name)
        for name in options.__struct_fields__
        if getattr(options, name) is not None
    }
    return PlanOptions(**given)


def request_world(request: messages.PlanRequest) -> dict[str, Any]:
    """The planner's ``obstacles`` and ``held`` keywords of a request, as shape documents (the
    planner validates them: names, normals); only those the request gives, so that a planner
    function without them serves requests without them."""
    world: dict[str, Any] = {}
    if request.goal_poses:
        world["goal_poses"] = msgspec.to_builtins(request.goal_poses)
    if request.obstacles:
        world["obstacles"] = msgspec.to_builtins(request.obstacles)
    if request.held is not None:
        world["held"] = [msgspec.to_builtins(shapes) for shapes in request.held]
    return world


def _clearance(clearance: Clearance) -> messages.Clearance:
    return messages.Clearance(
        kind=cast(messages.ClearanceKind, clearance.kind),  # the planner names the same kinds
        gap=float(clearance.gap),
        time=float(clearance.time),
        bodies=list(clearance.bodies),
        points=[_vector(point) for point in clearance.points],
    )


def plan_reply(plan: Plan, request_id: str | None, encoding: str = JSON) -> messages.PlanReply:
    """The reply message of a plan (shapes as in :class:`twinarm.schemas.messages.Trajectory`).

    For :data:`MSGPACK` the trajectory's arrays are put in pre-encoded (``msgspec.Raw``, the
    same bytes msgspec would write from lists, 10x faster): such a reply encodes only to
    MessagePack.
    """
    trajectory = plan.trajectory
    report = plan.report
    values = _raw_msgpack if encoding == MSGPACK else _lists
    return messages.PlanReply(
        id=request_id,
        trajectory=messages.Trajectory(
            joint_names=list(trajectory.joint_names),
            time_from_start=values(trajectory.time_from_start),
            positions=values(trajectory.positions),
            velocities=values(trajectory.velocities),
            accelerations=values(trajectory.accelerations),
        ),
        report=messages.Report(
            clearance=_clearance(report.clearance),
            clearances=[_clearance(each) for each in report.clearances],
            safety_distance=float(report.safety_distance),
            intermediate_points=[[_waypoint(w) for w in arm] for arm in report.intermediate_points],
            pushes=int(report.pushes),
            push_distance=float(report.push_distance),
            duration=float(report.duration),
            goal_transition=[bool(flag) for flag in report.goal_transition],
            arm_angle_adjusted=[bool(flag) for flag in report.arm_angle_adjusted],
            planner_version=str(report.planner_version),
            timing=messages.Timing(
                total=float(report.timing.total),
                stages={str(k): float(v) for k, v in report.timing.stages.items()},
            ),
            method=report.method,
            tried=[_attempt(attempt) for attempt in report.tried],
            goal_poses=(
                msgspec.UNSET
                if report.goal_poses is None
                else [_pose_goal_choice(choice) for choice in report.goal_poses]
            ),
        ),
    )


def _pose_goal_choice(choice: PoseGoalChoice) -> messages.PoseGoalChoice:
    return messages.PoseGoalChoice(
        arm_angle=float(choice.arm_angle),
        branch=[int(b) for b in choice.branch],
        position_error=float(choice.position_error),
        angle_error=float(choice.angle_error),
        solutions=int(choice.solutions),
        checked=int(choice.checked),
    )


def _attempt(attempt: Attempt) -> messages.Attempt:
    return messages.Attempt(
        method=attempt.method,
        outcome=attempt.outcome,
        message=attempt.message,
        duration=None if attempt.duration is None else float(attempt.duration),
    )


def _lists(values: np.ndarray) -> Any:
    return values.tolist()


def _raw_msgpack(values: np.ndarray) -> Any:
    return msgspec.Raw(encode_msgpack_floats(values))


def _vector(values: Any) -> list[float]:
    return [float(v) for v in values]


def _waypoint(waypoint: Waypoint) -> messages.Waypoint:
    return messages.Waypoint(
        path_parameter=float(waypoint.path_parameter),
        time=float(waypoint.time),
        wrist=_vector(waypoint.wrist),
        elbow=_vector(waypoint.elbow),
        hand=_vector(waypoint.hand),
    )


__all__ = [
    "plan_options",
    "plan_reply",
    "request_world",
]
