"""The pose-goal family: goals given as hand poses, planned and checked independently.

Each scenario is one of the ``random`` family's (start and goal drawn around the ready posture,
valid by the checker, :func:`.scenarios.random_scenarios` with the same seed); its goal becomes
the two tool-frame poses the checker's own forward kinematics
(:mod:`._forward_kinematics`, with the arm's ``tool_frame`` of the model document) gives at the
drawn goal configuration. Per scenario (:func:`evaluate`):

* the plan to the poses, timed (wall time of ``plan(model, start, goal_poses=...)``), checked by
  :func:`.checker.check_with_clearances` from the start to the plan's own last sample (the
  chosen configuration) with the scenario's obstacles;
* the pose error of that last sample, by the checker's kinematics: position (model units) and
  angle (rad) of each arm's tool frame against its goal pose;
* the plan to the drawn configuration (the joint goal), timed, for the cost and the quality:
  the pose plan's duration over the joint plan's (``ratio``; at most 1 means the chosen goal's
  motion is no longer than the motion to the configuration the poses were drawn from).

:func:`summarise` gives the figures the issue asks for: success share, the largest pose error,
checker rejections, the share of ratios at most 1 and their median, and the planning times'
median and 99th percentile with either goal.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import _forward_kinematics as fk
from . import checker
from .scenarios import Scenario, model_document, random_scenarios

NO_LONGER = 1e-9
"""Relative slack on "no longer than" for the duration ratio (rounding of two time laws)."""


def rotation_quaternion(R: np.ndarray) -> list[float]:
    """``[x, y, z, w]`` of a rotation matrix (3, 3), w >= 0 (the largest-diagonal branch)."""
    trace = float(np.trace(R))
    diagonal = [trace, R[0, 0], R[1, 1], R[2, 2]]
    k = int(np.argmax(diagonal))
    if k == 0:
        s = 2.0 * math.sqrt(1.0 + trace)
        q = [(R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s, s / 4]
    else:
        i, j, m = k - 1, k % 3, (k + 1) % 3
        s = 2.0 * math.sqrt(1.0 + R[i, i] - R[j, j] - R[m, m])
        q = [0.0, 0.0, 0.0, (R[m, j] - R[j, m]) / s]
        q[i], q[j], q[m] = s / 4, (R[j, i] + R[i, j]) / s, (R[m, i] + R[i, m]) / s
    sign = -1.0 if q[3] < 0 else 1.0
    return [sign * float(v) for v in q]


def quaternion_rotation(q: Sequence[float]) -> np.ndarray:
    """Rotation matrix (3, 3) of a unit quaternion ``[x, y, z, w]``."""
    x, y, z, w = (float(v) for v in q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def tool_frames(document: Mapping[str, Any], q: np.ndarray) -> list[np.ndarray]:
    """Per arm, the tool frame (4, 4) at q (14,) rad by the checker's kinematics."""
    out = []
    for i, arm in enumerate(document["arms"]):
        flange = fk.frames(arm, q[fk.JOINTS_PER_ARM * i : fk.JOINTS_PER_ARM * (i + 1)])[0, 7]
        offset = np.eye(4)
        if "tool_frame" in arm:
            offset[:3, :3] = fk.rpy_matrix(arm["tool_frame"]["rpy"])
            offset[:3, 3] = arm["tool_frame"]["xyz"]
        out.append(flange @ offset)
    return out


def goal_poses(document: Mapping[str, Any], q: np.ndarray) -> list[dict[str, list[float]]]:
    """The pose goals (contract form) of the tool frames at q (14,) rad."""
    return [
        {"position": T[:3, 3].tolist(), "orientation": rotation_quaternion(T[:3, :3])}
        for T in tool_frames(document, q)
    ]


def pose_errors(
    document: Mapping[str, Any], q: np.ndarray, poses: Sequence[Mapping[str, Any]]
) -> tuple[float, float]:
    """The largest position (model units) and angle (rad) error of the arms' tool frames at q
    (14,) against ``poses``; the angle from the chord ``|R - R_goal|_F = 2 sqrt(2) sin(a/2)``,
    exact near 0."""
    position, angle = 0.0, 0.0
    for T, pose in zip(tool_frames(document, q), poses, strict=True):
        position = max(position, float(np.linalg.norm(T[:3, 3] - pose["position"])))
        chord = float(np.linalg.norm(T[:3, :3] - quaternion_rotation(pose["orientation"])))
        angle = max(angle, 2.0 * math.asin(min(chord / (2.0 * math.sqrt(2.0)), 1.0)))
    return position, angle


def pose_scenarios(model: Any, count: int, seed: int) -> list[Scenario]:
    """``count`` pose-goal scenarios of ``model`` (a RobotModel or its document): the
    ``random`` family's (renamed ``-pose-``) with ``goal_poses`` of their goals."""
    document = model_document(model)
    return [
        Scenario(
            s.name.replace("-random-", "-pose-"),
            s.start,
            s.goal,
            s.obstacles,
            tuple(goal_poses(document, s.goal)),
        )
        for s in random_scenarios(document, count, seed)
    ]


@dataclass
class PoseOutcome:
    """What happened to one pose scenario (see the module docstring).

    Attributes:
        name: the scenario's name.
        code, message: the pose plan's error (``None``, ``""`` on success).
        wall, joint_wall: s, wall time of the plan to the poses and to the drawn configuration.
        cpu, joint_cpu: s, the process's CPU time of the same (steadier on a shared machine).
        choosing: s, the pose plan's ``goal_poses`` stage (IK and ranking).
        duration, joint_duration: s, of the two plans (``None`` on failure).
        position_error, angle_error: the chosen configuration's pose error by the checker's
            kinematics (model units, rad).
        violations: the checker's messages on the pose plan (non-empty: a planner bug).
    """

    name: str
    code: str | None = None
    message: str = ""
    wall: float = math.nan
    joint_wall: float = math.nan
    cpu: float = math.nan
    joint_cpu: float = math.nan
    choosing: float | None = None
    duration: float | None = None
    joint_duration: float | None = None
    position_error: float | None = None
    angle_error: float | None = None
    violations: list[str] = field(default_factory=list)

    @property
    def ratio(self) -> float | None:
        """The pose plan's duration over the joint plan's (``None`` unless both planned)."""
        if self.duration is None or not self.joint_duration:
            return None
        return self.duration / self.joint_duration


def evaluate(model: Any, scenario: Scenario) -> PoseOutcome:
    """Plan one pose scenario, check it, compare with the joint goal."""
    from twinarm.planner import PlanningError, plan

    document = model.to_document()
    s = scenario
    outcome = PoseOutcome(name=s.name)
    began, cpu = time.perf_counter(), time.process_time()
    try:
        result = plan(model, s.start, goal_poses=list(s.goal_poses), obstacles=list(s.obstacles))
    except PlanningError as error:
        outcome.code, outcome.message = error.code, error.message
        result = None
    outcome.wall, outcome.cpu = time.perf_counter() - began, time.process_time() - cpu
    began, cpu = time.perf_counter(), time.process_time()
    try:
        joint = plan(model, s.start, s.goal, obstacles=list(s.obstacles))
        outcome.joint_duration = joint.trajectory.duration
    except PlanningError:
        pass
    outcome.joint_wall, outcome.joint_cpu = time.perf_counter() - began, time.process_time() - cpu
    if result is None:
        return outcome
    trajectory = result.trajectory
    end = trajectory.positions[-1]
    outcome.duration = trajectory.duration
    outcome.choosing = result.report.timing.stages.get("goal_poses")
    outcome.position_error, outcome.angle_error = pose_errors(document, end, s.goal_poses)
    outcome.violations, _ = checker.check_with_clearances(
        document,
        s.start,
        end,
        trajectory.time_from_start,
        trajectory.positions,
        trajectory.velocities,
        trajectory.accelerations,
        obstacles=list(s.obstacles),
    )
    return outcome


def summarise(outcomes: list[PoseOutcome]) -> dict[str, Any]:
    """The figures of a run (see the module docstring); times in ms."""
    planned = [o for o in outcomes if o.code is None]
    ratios = [o.ratio for o in planned if o.ratio is not None]

    def ms(values: list[float], q: float) -> float:
        return float(np.percentile(values, q)) * 1e3 if values else math.nan

    walls = [o.wall for o in outcomes]
    joint_walls = [o.joint_wall for o in outcomes]
    choosing = [o.choosing for o in planned if o.choosing is not None]
    return {
        "scenarios": len(outcomes),
        "planned": len(planned),
        "success": len(planned) / len(outcomes) if outcomes else math.nan,
        "codes": sorted({o.code for o in outcomes if o.code}),
        "max_position_error": max((o.position_error or 0.0 for o in planned), default=0.0),
        "max_angle_error": max((o.angle_error or 0.0 for o in planned), default=0.0),
        "rejections": sum(bool(o.violations) for o in planned),
        "no_longer": (
            sum(r <= 1.0 + NO_LONGER for r in ratios) / len(ratios) if ratios else math.nan
        ),
        "median_ratio": float(np.median(ratios)) if ratios else math.nan,
        "compared": len(ratios),
        "wall_ms": {"median": ms(walls, 50), "p99": ms(walls, 99)},
        "joint_wall_ms": {"median": ms(joint_walls, 50), "p99": ms(joint_walls, 99)},
        "cpu_ms": {"median": ms([o.cpu for o in outcomes], 50)},
        "joint_cpu_ms": {"median": ms([o.joint_cpu for o in outcomes], 50)},
        "added_cpu_ms": {"median": ms([o.cpu - o.joint_cpu for o in outcomes], 50)},
        "choosing_ms": {"median": ms(choosing, 50), "p99": ms(choosing, 99)},
    }


def format_summary(name: str, figures: Mapping[str, Any]) -> str:
    """One preset's figures as a few readable lines."""
    wall, joint, choosing = figures["wall_ms"], figures["joint_wall_ms"], figures["choosing_ms"]
    return "\n".join(
        [
            f"{name}: {figures['planned']}/{figures['scenarios']} planned "
            f"({100 * figures['success']:.1f} %), codes {figures['codes'] or 'none'}, "
            f"checker rejections {figures['rejections']}",
            f"  pose error at most {figures['max_position_error']:.2g} (position), "
            f"{figures['max_angle_error']:.2g} rad (angle)",
            f"  chosen goal no longer than the drawn one in {100 * figures['no_longer']:.1f} % "
            f"of {figures['compared']}, median duration ratio {figures['median_ratio']:.3f}",
            f"  planning time median / p99: pose goal {wall['median']:.1f} / {wall['p99']:.1f} "
            f"ms, joint goal {joint['median']:.1f} / {joint['p99']:.1f} ms; IK and ranking "
            f"{choosing['median']:.1f} / {choosing['p99']:.1f} ms",
            f"  CPU time median: pose goal {figures['cpu_ms']['median']:.1f} ms, joint goal "
            f"{figures['joint_cpu_ms']['median']:.1f} ms, added per scenario "
            f"{figures['added_cpu_ms']['median']:.1f} ms",
        ]
    )


__all__ = [
    "NO_LONGER",
    "PoseOutcome",
    "evaluate",
    "format_summary",
    "goal_poses",
    "pose_errors",
    "pose_scenarios",
    "quaternion_rotation",
    "rotation_quaternion",
    "summarise",
    "tool_frames",
]
