"""OMPL's RRT-Connect on the same scenarios: a sampling-based reference for twinarm.

Each query: RRT-Connect (``ompl.geometric.RRTConnect``, default range) in the 14-D joint space,
bounded by the joint position limits, with :class:`WorldValidity` as the state validity checker
and, through :class:`_BatchedMotionValidator`, the motion validator: the independent
:mod:`.checker`'s collision world (the model's link capsules, tool and surroundings, the
scenario's obstacles; every pair of every kind, arm-arm, world and self, at least the model's
surface gap apart), and on each arm whose model document sets ``min_hand_forearm_angle`` a
hand-forearm angle of at least that, read as the checker reads it. An edge is checked at states
every :data:`RESOLUTION` of the space's extent, all of them in one batched call of the checker
(its closed-form capsule distances). A solution found within the time budget is simplified
(``simplifySolution()`` to convergence, not timed against the budget but included in the
planning time), densified to :data:`DENSIFY_STEP` rad and time-parameterised by TOPP-RA
(:mod:`.toppra_ratio`, rest to rest, the model's limits), sampled every 10 ms and checked with
:func:`.checker.check_trajectory` like twinarm's plans.

The queries run in a child process (``python -m twinarm.evaluation.ompl_rrt``, JSON on stdin and
stdout): OMPL's seed can be set once per process only, a crash of the native code cannot take
the evaluation down, and the bindings' exit-time messages stay out of the report. The batch is
run twice with the same seed; a query is *repeatable* when both runs return the same path.

OMPL is in the ``eval`` extra (``pip install ompl``, wheels for CPython on manylinux); without it
:func:`evaluate` returns ``{"skipped": reason}``.
"""

from __future__ import annotations

import itertools
import json
import math
import subprocess
import sys
import time
from collections.abc import Callable
from types import SimpleNamespace
from typing import Any

import numpy as np

from . import baseline, checker
from ._extras import EVAL, install_hint

RESOLUTION = 0.002
"""Edge checking step, as a fraction of the state space's maximum extent (dimensionless):
~0.04 rad for the dual-iiwa14's 14-D box."""
DENSIFY_STEP = 0.05
"""rad: the simplified path is interpolated to at most this joint-space step before TOPP-RA."""
CHILD_TIMEOUT_PER_QUERY = 20.0
"""s: wall-time allowance per query for the child process (budget, simplification, TOPP-RA)."""
PERIOD = 0.01
"""s: the sample period of the checked trajectory."""


class WorldValidity:
    """Which configurations are valid in the checker's world of a model with obstacles.

    ``safety`` (default the document's) is read in the document's meaning
    (:func:`.checker.surface_gap`): the least surface gap of version 2, the axis distance of
    version 1.
    """

    def __init__(
        self,
        model_doc: dict[str, Any],
        obstacles: list[dict[str, Any]] | tuple[dict[str, Any], ...] = (),
        safety: float | None = None,
    ) -> None:
        self.document = model_doc
        self.world = checker.World(model_doc, obstacles)
        self.gap = checker.surface_gap(model_doc, safety)
        self.world.decision_gap = self.gap

    def valid(self, q: np.ndarray) -> np.ndarray:
        """Shape (N,) bool for configurations q (N, 14) rad: every pair keeps the gap and, on
        each arm whose document sets one, the hand-forearm limit
        (:func:`.checker.hand_forearm_limit`): ``dot(forearm, hand) >= -cos(limit) |forearm|
        |hand|``."""
        q = np.atleast_2d(np.asarray(q, dtype=float))
        ok = np.ones(len(q), dtype=bool)
        for m, arm in enumerate(self.document["arms"]):
            limit = checker.hand_forearm_limit(arm)
            if limit is None:
                continue
            p = checker.arm_points(arm, q[:, 7 * m : 7 * m + 7])
            forearm, hand = p[:, 3] - p[:, 2], p[:, 4] - p[:, 3]
            lengths = np.linalg.norm(forearm, axis=1) * np.linalg.norm(hand, axis=1)
            ok &= np.einsum("nk,nk->n", forearm, hand) >= -math.cos(limit) * lengths
        if ok.any():
            kept = q[ok]
            placed = self.world.place(kept)
            fine = np.ones(len(kept), dtype=bool)
            for kind in self.world.kinds():
                least, _ = checker.least_gaps(self.world, kept, kind, placed, closed_form=True)
                fine &= least >= self.gap
            ok[ok] = fine
        return ok


def valid(
    model_doc: dict[str, Any],
    q: np.ndarray,
    safety: float | None = None,
    obstacles: list[dict[str, Any]] | tuple[dict[str, Any], ...] = (),
) -> bool:
    """Configuration q (14,) rad is valid (:meth:`WorldValidity.valid`)."""
    return bool(WorldValidity(model_doc, obstacles, safety).valid(q)[0])


def available() -> str | None:
    """``None`` if OMPL's Python bindings import, else why not."""
    try:
        import ompl.base
        import ompl.geometric  # noqa: F401
    except ImportError as error:
        return f"OMPL is not installed ({error}); {install_hint(EVAL)}"
    return None


# --- the child process ------------------------------------------------------------------------


def solve_batch(request: dict[str, Any]) -> list[dict[str, Any]]:
    """Run every query of ``request`` (model, scenarios, budget, seed) in this process."""
    import ompl.base as ob
    import ompl.geometric as og
    import ompl.util as ou

    ou.setLogLevel(ou.LOG_NONE)
    ou.RNG.setSeed(int(request["seed"]))
    doc = request["model"]
    limits = np.vstack([np.asarray(arm["position_limits"], dtype=float) for arm in doc["arms"]])
    results = []
    for scenario in request["scenarios"]:
        space = ob.RealVectorStateSpace(14)
        bounds = ob.RealVectorBounds(14)
        for j in range(14):
            bounds.setLow(j, float(limits[j, 0]))
            bounds.setHigh(j, float(limits[j, 1]))
        space.setBounds(bounds)
        setup = og.SimpleSetup(space)
        checks = [0]
        validity = WorldValidity(doc, scenario.get("obstacles", []))

        def is_valid(
            state: Any, checks: list[int] = checks, validity: WorldValidity = validity
        ) -> bool:
            checks[0] += 1
            return bool(validity.valid(_state_array(state))[0])

        setup.setStateValidityChecker(is_valid)
        start, goal = space.allocState(), space.allocState()
        for j in range(14):
            start[j] = float(scenario["start"][j])
            goal[j] = float(scenario["goal"][j])
        setup.setStartAndGoalStates(start, goal)
        info = setup.getSpaceInformation()
        info.setStateValidityCheckingResolution(RESOLUTION)
        step = RESOLUTION * space.getMaximumExtent()
        motion = _batched_motion_validator(ob, info, validity, step, checks)
        info.setMotionValidator(motion)
        planner = og.RRTConnect(info)
        setup.setPlanner(planner)
        began = time.perf_counter()
        status = setup.solve(float(request["budget"]))
        solved = bool(status) and setup.haveExactSolutionPath()
        solve_time = time.perf_counter() - began
        result: dict[str, Any] = {
            "scenario": scenario["name"],
            "solved": solved,
            "status": str(status),
            "solve_time": solve_time,
            "checks": checks[0],
        }
        if solved:
            setup.simplifySolution()
            result["planning_time"] = time.perf_counter() - began
            path = setup.getSolutionPath()
            result["path"] = [
                [path.getState(k)[j] for j in range(14)] for k in range(path.getStateCount())
            ]
        results.append(result)
    return results


def _state_array(state: Any) -> np.ndarray:
    """A 14-D OMPL state as an array (14,), rad."""
    return np.fromiter((state[j] for j in range(14)), float, 14)


def _batched_motion_validator(
    ob: Any, info: Any, validity: WorldValidity, step: float, checks: list[int]
) -> Any:
    """An ``ompl.base.MotionValidator`` that checks an edge's states every ``step`` (rad, the
    Euclidean joint-space distance) after its start, its end included, in one call of
    :meth:`WorldValidity.valid`."""

    class _BatchedMotionValidator(ob.MotionValidator):
        def checkMotion(self, *states: Any) -> bool:  # noqa: N802 (OMPL's name)
            a, b = _state_array(states[0]), _state_array(states[1])
            pieces = max(1, math.ceil(float(np.linalg.norm(b - a)) / step))
            lam = np.arange(1, pieces + 1)[:, None] / pieces
            checks[0] += pieces
            ok = validity.valid(a + lam * (b - a))
            if len(states) == 3:  # the overload that reports the last valid state
                if ok.all():
                    return True
                first_bad = int(np.argmin(ok))
                last = a + (first_bad / pieces) * (b - a)
                for j in range(14):
                    states[2].first[j] = float(last[j])
                states[2].second = first_bad / pieces
                return False
            return bool(ok.all())

    keep = _BatchedMotionValidator(info)
    _VALIDATORS.append(keep)  # the bindings do not own Python subclasses: keep them alive
    return keep


_VALIDATORS: list[Any] = []


def _child_main() -> int:
    request = json.loads(sys.stdin.read())
    json.dump(solve_batch(request), sys.stdout)
    sys.stdout.flush()
    return 0


# --- the parent -------------------------------------------------------------------------------


def run_child(
    model_doc: dict[str, Any], scenarios: list[Any], budget: float, seed: int
) -> list[dict[str, Any]]:
    """One batch in a child process; raises ``RuntimeError`` with its stderr tail on failure."""
    request = {
        "model": model_doc,
        "budget": budget,
        "seed": seed,
        "scenarios": [s.to_document() for s in scenarios],
    }
    done = subprocess.run(
        [sys.executable, "-m", "twinarm.evaluation.ompl_rrt"],
        input=json.dumps(request),
        capture_output=True,
        text=True,
        timeout=30.0 + len(scenarios) * (budget + CHILD_TIMEOUT_PER_QUERY),
    )
    if done.returncode != 0:
        tail = "\n".join(line for line in done.stderr.splitlines() if "leaked" not in line)[-600:]
        raise RuntimeError(f"the OMPL child process exited with {done.returncode}: {tail}")
    return json.loads(done.stdout)


def time_parameterise(
    path: np.ndarray, velocity: np.ndarray, acceleration: np.ndarray
) -> baseline.Motion:
    """TOPP-RA along an OMPL path (K, 14) rad, densified to :data:`DENSIFY_STEP`, sampled every
    :data:`PERIOD` s (positions, velocities, accelerations of TOPP-RA's spline trajectory)."""
    from . import toppra_ratio

    dense = [path[0]]
    for a, b in itertools.pairwise(path):
        pieces = max(1, math.ceil(float(np.linalg.norm(b - a)) / DENSIFY_STEP))
        dense.extend(a + (b - a) * (k / pieces) for k in range(1, pieces + 1))
    points = np.array(dense)
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))]
    trajectory = toppra_ratio.parameterise(s, points, velocity, acceleration)
    times = baseline.sample_times(float(trajectory.duration), PERIOD)
    positions = np.asarray(trajectory(times))
    positions[0], positions[-1] = path[0], path[-1]
    velocities = np.asarray(trajectory(times, 1))
    accelerations = np.asarray(trajectory(times, 2))
    velocities[[0, -1]] = 0.0
    accelerations[[0, -1]] = 0.0
    return baseline.Motion(
        time_from_start=times,
        positions=positions,
        velocities=velocities,
        accelerations=accelerations,
    )


def _by_family(rows: list[dict[str, Any]]) -> dict[str, dict[str, int]]:
    """Queries, OMPL's solutions and twinarm's plans of the same queries, per scenario family
    (read from the scenario's name)."""
    from .suite import family

    counts: dict[str, dict[str, int]] = {}
    for row in rows:
        name = family(SimpleNamespace(name=row["scenario"]))
        entry = counts.setdefault(name, {"scenarios": 0, "success": 0, "twinarm": 0})
        entry["scenarios"] += 1
        entry["success"] += bool(row["solved"])
        entry["twinarm"] += bool(row["twinarm_ok"])
    return counts


def witnesses(
    model: Any, scenarios: list[Any], *, budget: float = 10.0, seed: int = 1
) -> dict[str, Any]:
    """OMPL at a long ``budget`` (s) on ``scenarios`` (twinarm's failures): a query it solves
    witnesses that a motion exists (its path is not checked further). Per family: the failures
    and how many OMPL solved."""
    reason = available()
    if reason is not None:
        return {"skipped": reason}
    from .suite import family

    results = run_child(model.to_document(), scenarios, budget, seed) if scenarios else []
    by_family: dict[str, dict[str, int]] = {}
    for scenario, result in zip(scenarios, results, strict=True):
        entry = by_family.setdefault(family(scenario), {"failures": 0, "solved": 0})
        entry["failures"] += 1
        entry["solved"] += bool(result["solved"])
    return {
        "budget": budget,
        "seed": seed,
        "failures": len(scenarios),
        "solved": sum(bool(r["solved"]) for r in results),
        "by_family": by_family,
        "solved_scenarios": [r["scenario"] for r in results if r["solved"]],
    }


def evaluate(
    model: Any,
    scenarios: list[Any],
    outcomes: list[Any],
    *,
    budget: float = 1.0,
    seed: int = 1,
    progress: Callable[[int, int], None] | None = None,
) -> dict[str, Any]:
    """The OMPL section of the report: ``scenarios`` planned twice with ``seed``, compared with
    twinarm's ``outcomes`` of the same scenarios (see the module docstring)."""
    reason = available()
    if reason is not None:
        return {"skipped": reason}
    from . import toppra_ratio

    try:
        toppra_ratio.load()
    except toppra_ratio.ToppraUnavailableError as error:
        return {"skipped": f"OMPL paths need TOPP-RA: {error}"}
    doc = model.to_document()
    first = run_child(doc, scenarios, budget, seed)
    if progress:
        progress(1, 2)
    second = run_child(doc, scenarios, budget, seed)
    if progress:
        progress(2, 2)
    rows = []
    notes: dict[str, int] = {}
    for scenario, a, b, mine in zip(scenarios, first, second, outcomes, strict=True):
        row = {
            "scenario": a["scenario"],
            "solved": a["solved"],
            "status": a["status"],
            "planning_time": a.get("planning_time"),
            "solve_time": a["solve_time"],
            "checks": a["checks"],
            "repeatable": a.get("path") == b.get("path") and a["solved"] == b["solved"],
            "twinarm_ok": mine.ok,
            "twinarm_wall": mine.wall,
            "twinarm_duration": mine.duration,
        }
        if a["solved"]:
            try:
                motion = time_parameterise(
                    np.array(a["path"]), model.velocity_limits, model.acceleration_limits
                )
            except (toppra_ratio.ToppraError, ValueError, RuntimeError) as error:
                key = f"TOPP-RA failed: {type(error).__name__}"
                notes[key] = notes.get(key, 0) + 1
                row["solved"] = False
            else:
                row["duration"] = motion.duration
                messages, found = checker.check_with_clearances(
                    doc,
                    scenario.start,
                    scenario.goal,
                    motion.time_from_start,
                    motion.positions,
                    motion.velocities,
                    motion.accelerations,
                    obstacles=list(scenario.obstacles),
                )
                row["min_clearance"] = min(c.gap for c in found)
                row["violations"] = messages
                for kind in {m.split(":", 1)[0] for m in messages}:
                    key = f"checker: {kind}"
                    notes[key] = notes.get(key, 0) + 1
        rows.append(row)
    solved = [r for r in rows if r["solved"]]
    both = [r for r in solved if r["twinarm_ok"]]

    def ratio(mine: list[float], theirs: list[float]) -> float | None:
        return float(np.median(mine) / np.median(theirs)) if mine and theirs else None

    from .report import distribution, package_version

    return {
        "method": "RRT-Connect in the 14-D joint space (joint limits as bounds), the checker's "
        "collision world (capsules, surroundings, obstacles, self) and hand angle as state "
        f"and motion validity, edges every {RESOLUTION:g} of the extent, simplified, TOPP-RA "
        "time law",
        "ompl_version": package_version("ompl"),
        "scenarios": len(rows),
        "budget": budget,
        "seed": seed,
        "success": len(solved),
        "by_family": _by_family(rows),
        "checker_rejections": sum(
            1
            for r in solved
            if any(
                m.split(":", 1)[0] in ("clearance", "clearance between samples")
                for m in r.get("violations", [])
            )
        ),
        "repeatable": sum(r["repeatable"] for r in solved),
        "planning_time": distribution([r["planning_time"] for r in solved]),
        "solve_time": distribution([r["solve_time"] for r in solved]),
        "duration": distribution([r["duration"] for r in solved if "duration" in r]),
        "min_clearance": distribution([r["min_clearance"] for r in solved if "min_clearance" in r]),
        "both_solved": len(both),
        "time_ratio": ratio([r["twinarm_wall"] for r in both], [r["planning_time"] for r in both]),
        "solve_time_ratio": ratio(
            [r["twinarm_wall"] for r in both], [r["solve_time"] for r in both]
        ),
        "duration_ratio": ratio(
            [r["twinarm_duration"] for r in both if "duration" in r],
            [r["duration"] for r in both if "duration" in r],
        ),
        "durations_both_solved": {
            "twinarm": distribution([r["twinarm_duration"] for r in both if "duration" in r]),
            "ompl": distribution([r["duration"] for r in both if "duration" in r]),
        },
        "notes": "; ".join(f"{n} x {why}" for why, n in sorted(notes.items())),
        "queries": rows,
    }


if __name__ == "__main__":
    sys.exit(_child_main())

__all__ = [
    "CHILD_TIMEOUT_PER_QUERY",
    "DENSIFY_STEP",
    "PERIOD",
    "RESOLUTION",
    "WorldValidity",
    "available",
    "evaluate",
    "run_child",
    "solve_batch",
    "time_parameterise",
    "valid",
]
