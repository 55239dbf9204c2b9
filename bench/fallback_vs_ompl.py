"""Benchmark (not a test): the sampling fallback (planner/_rrt.py) against OMPL's RRT-Connect.

    python bench/fallback_vs_ompl.py [--count 50] [--seed 0] [--budget 1.0]
                                     [--presets dual-iiwa14 paper] [--families crossing uniform]

Both planners solve the same seeded suites (``planner.scenarios`` families of each preset) with
the SAME validator, :class:`twinarm.planner._validity.Validity` at the model's safety distance:

- ours: :func:`~twinarm.planner._rrt.connect` (metric weights 1 / velocity limits, seed from the
  scenario's start and goal bytes, as the planner derives it from the request) then
  :func:`~twinarm.planner._rrt.shortcut`;
- OMPL: ``ompl.geometric.RRTConnect`` (default range) in the joint box, an
  ``ompl.base.StateValidityChecker`` calling ``Validity.configurations`` on one state and an
  ``ompl.base.MotionValidator`` subclass calling ``Validity.edges`` on one edge, then
  ``SimpleSetup.simplifySolution()`` (to convergence). OMPL's seed is set once, at the start of
  this process (``--seed``), so its figures depend on the order of the suite.

Per suite it prints the success count, median and p99 of the solve time (search only) and of the
total time (search and shortening), over each planner's solved scenarios, and over the scenarios
both solved the median of the path's time (:func:`~twinarm.planner._rrt.path_time`: rest to rest on
each piece at the model's velocity and acceleration limits, as the shared time law moves) and of
its weighted length (sum over pieces of max_j |dq_j| / v_j, s), the vertices, and the ratios
ours / OMPL of the medians. Every returned path is checked edge by edge with the same
``Validity.edges``, and the validator calls (Python calls into ``Validity``) are counted. One
run on a possibly shared machine: figures, never assertions. At exit OMPL's bindings print
nanobind "leaked" notes on stderr; they are not errors.
"""

from __future__ import annotations

import argparse
import hashlib
import os
import platform
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from twinarm.evaluation import scenarios as scenario_families
from twinarm.evaluation.scenarios import Scenario
from twinarm.planner import PLANNER_VERSION, RobotModel, preset
from twinarm.planner._rrt import connect, path_time, shortcut
from twinarm.planner._validity import Validity

REPO = Path(__file__).resolve().parents[1]
SEED_BYTES = 8
"""Bytes of the BLAKE2b digest of a scenario's start and goal used as our planner's seed."""


@dataclass
class Run:
    """One planner on one scenario: solved, search time and total time (s), the path, and the
    validator calls (configurations and edges calls, each one Python call into Validity)."""

    scenario: str
    solved: bool
    solve_time: float
    total_time: float
    path: np.ndarray | None = None
    calls: int = 0


class CountingValidity:
    """``Validity`` with its ``configurations`` and ``edges`` calls counted."""

    def __init__(self, validity: Validity) -> None:
        self.validity = validity
        self.calls = 0

    def configurations(self, q: np.ndarray) -> np.ndarray:
        self.calls += 1
        return self.validity.configurations(q)

    def edges(self, q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
        self.calls += 1
        return self.validity.edges(q0, q1)


def request_seed(scenario: Scenario) -> int:
    """A seed from the bytes of the scenario's start and goal (as a caller derives it)."""
    digest = hashlib.blake2b(
        scenario.start.tobytes() + scenario.goal.tobytes(), digest_size=SEED_BYTES
    ).digest()
    return int.from_bytes(digest, "little")


def run_ours(model: RobotModel, shared: Validity, scenario: Scenario, budget: float) -> Run:
    """connect() then shortcut(), timed."""
    velocity, acceleration = model.velocity_limits, model.acceleration_limits
    validity = CountingValidity(shared)
    seed = request_seed(scenario)
    began = time.perf_counter()
    path = connect(
        scenario.start,
        scenario.goal,
        validity,
        model.position_limits,
        seed,
        budget,
        weights=1.0 / velocity,
    )
    solved_at = time.perf_counter()
    if path is None:
        return Run(scenario.name, False, solved_at - began, solved_at - began, None, validity.calls)
    short = shortcut(path, validity, seed, velocity, acceleration)
    done = time.perf_counter()
    return Run(scenario.name, True, solved_at - began, done - began, short, validity.calls)


def ompl_runner(model: RobotModel, shared: Validity) -> Callable[[Scenario, float], Run]:
    """A function solving one scenario with OMPL's RRT-Connect and the same ``validity``."""
    import ompl.base as ob
    import ompl.geometric as og

    dimension = model.position_limits.shape[0]
    validity = CountingValidity(shared)

    def vector(state: Any) -> np.ndarray:
        return np.fromiter((state[j] for j in range(dimension)), float, dimension)

    class EdgeValidator(ob.MotionValidator):
        """OMPL's motion validator through ``Validity.edges`` (one edge per call)."""

        def checkMotion(self, a: Any, b: Any) -> bool:  # noqa: N802 (OMPL's name)
            return bool(validity.edges(vector(a)[None], vector(b)[None])[0])

    def solve(scenario: Scenario, budget: float) -> Run:
        space = ob.RealVectorStateSpace(dimension)
        bounds = ob.RealVectorBounds(dimension)
        for j, (lo, hi) in enumerate(model.position_limits):
            bounds.setLow(j, float(lo))
            bounds.setHigh(j, float(hi))
        space.setBounds(bounds)
        setup = og.SimpleSetup(space)
        setup.setStateValidityChecker(
            lambda state: bool(validity.configurations(vector(state)[None])[0])
        )
        info = setup.getSpaceInformation()
        motion = EdgeValidator(info)
        info.setMotionValidator(motion)
        start, goal = space.allocState(), space.allocState()
        for j in range(dimension):
            start[j], goal[j] = float(scenario.start[j]), float(scenario.goal[j])
        setup.setStartAndGoalStates(start, goal)
        setup.setPlanner(og.RRTConnect(info))
        validity.calls = 0
        began = time.perf_counter()
        status = setup.solve(budget)
        solved_at = time.perf_counter()
        if not (bool(status) and setup.haveExactSolutionPath()):
            return Run(
                scenario.name, False, solved_at - began, solved_at - began, None, validity.calls
            )
        setup.simplifySolution()
        done = time.perf_counter()
        found = setup.getSolutionPath()
        path = np.array([vector(found.getState(k)) for k in range(found.getStateCount())])
        return Run(scenario.name, True, solved_at - began, done - began, path, validity.calls)

    return solve


def weighted_length(path: np.ndarray, velocity: np.ndarray) -> float:
    """Sum over the pieces of max_j |dq_j| / v_j (s): the path's time at the velocity limits
    with no acceleration limit."""
    return float((np.abs(np.diff(path, axis=0)) / velocity).max(axis=1).sum())


def edges_valid(validity: Validity, path: np.ndarray, scenario: Scenario) -> bool:
    """The path joins the scenario's start to its goal by valid edges."""
    ends = np.allclose(path[0], scenario.start) and np.allclose(path[-1], scenario.goal)
    return ends and bool(validity.edges(path[:-1], path[1:]).all())


def suite(model: RobotModel, family: str, count: int, seed: int) -> list[Scenario]:
    generate = getattr(scenario_families, f"{family}_scenarios")
    return generate(model, count, seed)


def fmt(seconds: float) -> str:
    """Seconds as us below 1 ms, ms below 1 s, else s."""
    if seconds < 1e-3:
        return f"{seconds * 1e6:.0f} us"
    if seconds < 1.0:
        return f"{seconds * 1e3:.1f} ms"
    return f"{seconds:.2f} s"


def p99(values: list[float]) -> float:
    return float(np.percentile(np.array(values), 99))


def summarise(
    model: RobotModel, validity: Validity, scenarios: list[Scenario], runs: dict[str, list[Run]]
) -> list[str]:
    """Printed lines comparing the planners on one suite."""
    velocity, acceleration = model.velocity_limits, model.acceleration_limits
    by_name = {s.name: s for s in scenarios}
    lines = []
    medians: dict[str, dict[str, float]] = {}
    direct = int(
        validity.edges(
            np.array([s.start for s in scenarios]), np.array([s.goal for s in scenarios])
        ).sum()
    )
    lines.append(f"  direct edge valid: {direct}/{len(scenarios)}")
    both = {
        name
        for name in by_name
        if all(any(r.solved and r.scenario == name for r in rs) for rs in runs.values())
    }
    for planner, planner_runs in runs.items():
        solved = [r for r in planner_runs if r.solved]
        invalid = sum(1 for r in solved if not edges_valid(validity, r.path, by_name[r.scenario]))
        line = f"  {planner:5s} success {len(solved)}/{len(planner_runs)}"
        if solved:
            solve, total = [r.solve_time for r in solved], [r.total_time for r in solved]
            line += (
                f", solve median {fmt(statistics.median(solve))} p99 {fmt(p99(solve))}"
                f", total median {fmt(statistics.median(total))} p99 {fmt(p99(total))}"
                f", validator calls median {statistics.median([r.calls for r in solved]):.0f}"
                f", invalid edges in {invalid}"
            )
        lines.append(line)
        shared = [r for r in planner_runs if r.scenario in both]
        medians[planner] = {
            "solve": statistics.median([r.solve_time for r in solved]) if solved else float("nan"),
            "total": statistics.median([r.total_time for r in solved]) if solved else float("nan"),
            "time": statistics.median([path_time(r.path, velocity, acceleration) for r in shared])
            if shared
            else float("nan"),
            "length": statistics.median([weighted_length(r.path, velocity) for r in shared])
            if shared
            else float("nan"),
            "vertices": statistics.median([r.path.shape[0] for r in shared])
            if shared
            else float("nan"),
        }
    if "ompl" not in medians:
        ours = medians["ours"]
        lines.append(
            f"  path time median {ours['time']:.3f} s, weighted length {ours['length']:.3f} s, "
            f"vertices {ours['vertices']:.0f}"
        )
        return lines
    ours, ompl = medians["ours"], medians["ompl"]
    lines.append(
        f"  both solved {len(both)}: path time median ours {ours['time']:.3f} s, OMPL "
        f"{ompl['time']:.3f} s; weighted length ours {ours['length']:.3f} s, OMPL "
        f"{ompl['length']:.3f} s; vertices ours {ours['vertices']:.0f}, OMPL {ompl['vertices']:.0f}"
    )
    lines.append(
        "  ratios ours/OMPL of the medians: solve {:.3f}, total {:.3f}, path time {:.3f}, "
        "weighted length {:.3f}".format(
            ours["solve"] / ompl["solve"],
            ours["total"] / ompl["total"],
            ours["time"] / ompl["time"],
            ours["length"] / ompl["length"],
        )
    )
    return lines


def cpu_model() -> str:
    """The CPU's model name from /proc/cpuinfo (Linux), else ``platform.processor()``."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as info:
            for line in info:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def machine_note() -> str:
    """CPU count, Python, numpy, OMPL, planner version and the checkout's commit."""
    from importlib.metadata import version

    try:
        commit = subprocess.run(
            ["git", "-C", str(REPO), "rev-parse", "--short", "HEAD"],
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        commit = "unknown"
    return (
        f"machine: {os.cpu_count()} CPUs ({platform.machine()}, {cpu_model()}), "
        f"Python {platform.python_version()}, numpy {np.__version__}, ompl {version('ompl')}; "
        f"planner {PLANNER_VERSION}, commit {commit}"
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=50, help="scenarios per suite")
    parser.add_argument("--seed", type=int, default=0, help="suite seed and OMPL's seed")
    parser.add_argument("--budget", type=float, default=1.0, help="search budget per query, s")
    parser.add_argument("--presets", nargs="+", default=["dual-iiwa14", "paper"])
    parser.add_argument("--families", nargs="+", default=["crossing"])
    parser.add_argument("--skip-ompl", action="store_true", help="run our planner only")
    args = parser.parse_args(argv)
    if not args.skip_ompl:
        import ompl.util as ou

        ou.setLogLevel(ou.LOG_NONE)
        ou.RNG.setSeed(args.seed)
    print(machine_note())
    print(f"budget {args.budget:g} s per query, suite seed {args.seed}, {args.count} per suite")
    for name in args.presets:
        model = preset(name)
        validity = Validity.for_request(model)
        solve_ompl = None if args.skip_ompl else ompl_runner(model, validity)
        for family in args.families:
            scenarios = suite(model, family, args.count, args.seed)
            runs: dict[str, list[Run]] = (
                {"ours": []} if solve_ompl is None else {"ours": [], "ompl": []}
            )
            for scenario in scenarios:
                runs["ours"].append(run_ours(model, validity, scenario, args.budget))
                if solve_ompl is not None:
                    runs["ompl"].append(solve_ompl(scenario, args.budget))
            print(f"--- {name} {family} (seed {args.seed}): {len(scenarios)} scenarios")
            for line in summarise(model, validity, scenarios, runs):
                print(line)
            sys.stdout.flush()
    return 0


if __name__ == "__main__":
    sys.exit(main())
