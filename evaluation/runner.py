"""Plan, check and time every scenario of a suite; the naive baseline and TOPP-RA alongside.

For each scenario (:func:`evaluate_scenario`):

1. ``plan(model, start, goal, None, obstacles=..., held=((), ()))`` (the ``pose`` family:
   ``goal_poses=`` instead of the goal, the plan's end then checked against the poses by the
   checker's own kinematics and taken as the goal of the checks below) timed with
   ``time.perf_counter`` (wall time, s), the scenario's obstacle documents read by the planner's
   ``shapes_from_documents(docs, where="obstacles", allow_planes=True)``;
2. a returned plan is checked by :func:`.checker.check_with_clearances` (independent of the
   planner) against the model's world and the same obstacles (as documents): any violation is a
   bug of the planner, kept with the scenario; the least gap of each kind is kept too;
3. the naive baseline (:mod:`.baseline`) of the same scenario under the same limits, checked by
   the same checker: ``collides`` if a clearance violation is found (at or between samples);
4. optionally, TOPP-RA's duration along the plan's own path (:mod:`.toppra_ratio`).

Scenarios run one at a time in this process (``jobs=1``: the timing figures are then the
planner's own), or spread over ``jobs`` worker processes (faster, timings perturbed by the
sharing of cores). Results come back in suite order either way.
"""

from __future__ import annotations

import multiprocessing
import sys
import time
from collections.abc import Callable, Iterator
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, field
from typing import Any, TextIO

import numpy as np
from twinarm.evaluation.scenarios import Scenario
from twinarm.planner import PlanningError, RobotModel, plan

from . import baseline, checker
from .suite import family

CLEARANCE_KINDS = ("clearance", "clearance between samples")
"""Checker message kinds that mean the arms came closer than the safety distance."""


@dataclass
class Outcome:
    """What happened to one scenario.

    Attributes:
        scenario, family: the scenario's name and family (random, crossing, uniform).
        start, goal: shape (14,) as lists, rad (so a report can show the scenario).
        code, message: the planner's error (``None``, ``""`` on success).
        wall: s, wall time of ``plan()``.
        planner_total: s, the plan's ``report.timing.total`` (``None`` on failure).
        duration: s, of the plan (``None`` on failure).
        min_clearance: least surface gap of the plan by the checker (all kinds, at and between
            the samples), model units.
        clearances: per kind (arm_arm, world, self), the checker's least gap, its bodies and
            time: ``{"kind": {"gap", "bodies", "time"}}``.
        violations: the checker's messages on the plan (non-empty = a planner bug).
        baseline_duration: s, of the naive straight-line motion.
        baseline_min_clearance: least surface gap of the naive motion, model units.
        baseline_collides: the checker found a clearance violation on the naive motion.
        baseline_other: the checker's other messages on the naive motion (e.g. hand angle).
        toppra_duration: s, TOPP-RA along the plan's path (``None``: not run or failed).
        toppra_note: why ``toppra_duration`` is missing (empty otherwise).
        method: the candidate the plan came from (``None`` on failure).
        tried: the candidates tried, in order.
        line_duration: s, the time-optimal (bang-bang) duration of the straight joint line.
    """

    scenario: str
    family: str
    start: list[float]
    goal: list[float]
    code: str | None = None
    message: str = ""
    wall: float = 0.0
    planner_total: float | None = None
    duration: float | None = None
    min_clearance: float | None = None
    clearances: dict[str, dict[str, Any]] = field(default_factory=dict)
    violations: list[str] = field(default_factory=list)
    baseline_duration: float = 0.0
    baseline_min_clearance: float = 0.0
    baseline_collides: bool = False
    baseline_other: list[str] = field(default_factory=list)
    toppra_duration: float | None = None
    toppra_note: str = ""
    method: str | None = None
    tried: list[str] = field(default_factory=list)
    line_duration: float = 0.0

    @property
    def ok(self) -> bool:
        """The planner returned a plan."""
        return self.code is None

    def to_document(self) -> dict[str, Any]:
        """A plain JSON-able dict of every field."""
        return asdict(self)


def evaluate_scenario(
    model: RobotModel, model_doc: dict[str, Any], scenario: Scenario, with_toppra: bool = False
) -> Outcome:
    """Plan, check, time one scenario and run the baseline (see the module docstring)."""
    outcome = Outcome(
        scenario=scenario.name,
        family=family(scenario),
        start=scenario.start.tolist(),
        goal=scenario.goal.tolist(),
    )
    from twinarm.planner._world import shapes_from_documents  # the world's planner API

    obstacles = list(scenario.obstacles)
    began = time.perf_counter()
    try:
        result = plan(
            model,
            scenario.start,
            None if scenario.goal_poses else scenario.goal,
            None,
            goal_poses=list(scenario.goal_poses) or None,  # the pose family's goal
            obstacles=shapes_from_documents(obstacles, where="obstacles", allow_planes=True),
            held=((), ()),
        )
    except PlanningError as error:
        outcome.wall = time.perf_counter() - began
        outcome.code, outcome.message = error.code, error.message
        result = None
    except MemoryError:
        outcome.wall = time.perf_counter() - began
        outcome.code, outcome.message = "MemoryError", "the planner ran out of memory"
        result = None
    else:
        outcome.wall = time.perf_counter() - began
    if result is not None:
        trajectory = result.trajectory
        outcome.planner_total = result.report.timing.total
        outcome.duration = trajectory.duration
        outcome.method = result.report.method
        outcome.tried = [attempt.method for attempt in result.report.tried]
        reached = trajectory.positions[-1] if scenario.goal_poses else scenario.goal
        outcome.violations, found = checker.check_with_clearances(
            model_doc,
            scenario.start,
            reached,
            trajectory.time_from_start,
            trajectory.positions,
            trajectory.velocities,
            trajectory.accelerations,
            obstacles=obstacles,
        )
        if scenario.goal_poses:
            outcome.violations += _pose_violations(model_doc, reached, scenario.goal_poses)
        outcome.clearances = {
            c.kind: {"gap": c.gap, "bodies": list(c.bodies), "time": c.time} for c in found
        }
        outcome.min_clearance = min((c.gap for c in found), default=None)
        if with_toppra:
            _toppra(outcome, model, result)
    naive = baseline.straight_line(
        scenario.start, scenario.goal, model.velocity_limits, model.acceleration_limits
    )
    outcome.baseline_duration = naive.duration
    outcome.line_duration = baseline.bang_bang_duration(
        scenario.goal - scenario.start, model.velocity_limits, model.acceleration_limits
    )
    messages, found = checker.check_with_clearances(
        model_doc,
        scenario.start,
        scenario.goal,
        naive.time_from_start,
        naive.positions,
        naive.velocities,
        naive.accelerations,
        obstacles=obstacles,
    )
    outcome.baseline_min_clearance = min(c.gap for c in found)
    kinds = [m.split(":", 1)[0] for m in messages]
    outcome.baseline_collides = any(kind in CLEARANCE_KINDS for kind in kinds)
    outcome.baseline_other = [
        m for m, k in zip(messages, kinds, strict=True) if k not in CLEARANCE_KINDS
    ]
    return outcome


POSE_TOLERANCE = 1e-9
"""Largest pose error (model units, rad) of a pose-goal plan's end, by the checker's FK."""


def _pose_violations(model_doc: dict[str, Any], end: Any, poses: Any) -> list[str]:
    """The checker's message on a pose-goal plan whose end misses its poses."""
    from ._pose_goals import pose_errors

    position, angle = pose_errors(model_doc, end, poses)
    if position <= POSE_TOLERANCE and angle <= POSE_TOLERANCE:
        return []
    return [f"pose: the end misses the goal poses by {position:.3g} and {angle:.3g} rad"]


def _toppra(outcome: Outcome, model: RobotModel, result: Any) -> None:
    from . import toppra_ratio

    corners = sorted({w.time for arm in result.report.intermediate_points for w in arm})
    try:
        outcome.toppra_duration = toppra_ratio.duration_along(
            result.trajectory.time_from_start,
            result.trajectory.positions,
            corners,
            model.velocity_limits,
            model.acceleration_limits,
        )
    except toppra_ratio.ToppraUnavailableError as error:
        outcome.toppra_note = str(error)
    except (toppra_ratio.ToppraError, ValueError, RuntimeError) as error:
        outcome.toppra_note = f"{type(error).__name__}: {error}"


# --- running a suite --------------------------------------------------------------------------

_WORKER: dict[str, Any] = {}


def _init_worker(model_doc: dict[str, Any], with_toppra: bool) -> None:
    _WORKER["model"] = RobotModel.from_document(model_doc)
    _WORKER["doc"] = model_doc
    _WORKER["toppra"] = with_toppra


def _work(scenario_doc: dict[str, Any]) -> Outcome:
    scenario = Scenario.from_document(scenario_doc)
    return evaluate_scenario(_WORKER["model"], _WORKER["doc"], scenario, _WORKER["toppra"])


def run(
    model: RobotModel,
    scenarios: list[Scenario],
    *,
    jobs: int = 1,
    with_toppra: bool = False,
    progress: Callable[[int, int], None] | None = None,
) -> list[Outcome]:
    """Every scenario's :class:`Outcome`, in suite order; ``progress(done, total)`` after each."""
    model_doc = model.to_document()
    return list(_outcomes(model, model_doc, scenarios, jobs, with_toppra, progress))


def _outcomes(
    model: RobotModel,
    model_doc: dict[str, Any],
    scenarios: list[Scenario],
    jobs: int,
    with_toppra: bool,
    progress: Callable[[int, int], None] | None,
) -> Iterator[Outcome]:
    total = len(scenarios)
    if jobs <= 1:
        for k, scenario in enumerate(scenarios):
            yield evaluate_scenario(model, model_doc, scenario, with_toppra)
            if progress:
                progress(k + 1, total)
        return
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(
        jobs, mp_context=context, initializer=_init_worker, initargs=(model_doc, with_toppra)
    ) as pool:
        documents = [s.to_document() for s in scenarios]
        for k, outcome in enumerate(pool.map(_work, documents, chunksize=4)):
            yield outcome
            if progress:
                progress(k + 1, total)


class ProgressBar:
    """A plain-text progress bar on a stream (stderr by default), no dependency.

    On a terminal it redraws one line (``\\r``); otherwise it prints a line every 10 %.
    """

    WIDTH = 30

    def __init__(self, label: str, stream: TextIO | None = None) -> None:
        self.label = label
        self.stream = stream or sys.stderr
        self.began = time.perf_counter()
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self._last_decile = -1

    def __call__(self, done: int, total: int) -> None:
        share = done / total if total else 1.0
        elapsed = time.perf_counter() - self.began
        eta = elapsed / done * (total - done) if done else float("nan")
        filled = round(share * self.WIDTH)
        line = (
            f"{self.label} [{'#' * filled}{'.' * (self.WIDTH - filled)}] {done}/{total} "
            f"{100 * share:5.1f} %  {elapsed:6.0f} s elapsed, eta {eta:4.0f} s"
        )
        if self.tty:
            end = "\n" if done == total else ""
            print(f"\r{line}", end=end, file=self.stream, flush=True)
        elif int(10 * share) > self._last_decile or done == total:
            self._last_decile = int(10 * share)
            print(line, file=self.stream, flush=True)


def percentile(values: list[float], q: float) -> float:
    """The q-th percentile (numpy's linear interpolation); NaN for no values."""
    return float(np.percentile(np.array(values), q)) if values else float("nan")


__all__ = [
    "CLEARANCE_KINDS",
    "Outcome",
    "ProgressBar",
    "evaluate_scenario",
    "percentile",
    "run",
]
