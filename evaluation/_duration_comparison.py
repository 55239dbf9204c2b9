"""Motion durations of twinarm and of OMPL + TOPP-RA, scenario by scenario, on the scenarios that
``twinarm evaluate`` gives OMPL (``--ompl N`` spread evenly over the suite, :func:`.suite.spread`).

    python -m twinarm.evaluation._duration_comparison [--preset default] [--count 3000]
        [--seed 0] [--ompl 50] [--ompl-budget 1.0] [--ompl-seed 1] [--ompl-cache FILE.json]

For each picked scenario: twinarm's plan (``auto``, default options; the candidate returned, its
duration, the wall time of ``plan()``), the time-optimal (bang-bang) duration of the straight
joint line, and OMPL's RRT-Connect path time-parameterised by TOPP-RA as in :mod:`.ompl_rrt`.
Prints one row per scenario and the medians over the scenarios both solved. OMPL's paths do not
depend on twinarm, so ``--ompl-cache`` stores them once (a JSON file of OMPL durations, written
when missing, read otherwise) and later runs plan twinarm only. One run; figures are printed,
never asserted.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from twinarm.planner import PlanningError, RobotModel, plan

from . import baseline, ompl_rrt, suite
from .scenarios import Scenario


@dataclass(frozen=True)
class Row:
    """One scenario compared.

    Attributes:
        scenario: its name.
        method: twinarm's candidate returned, or its error code.
        duration: s, of twinarm's plan (``None`` if it failed).
        wall: s, wall time of ``plan()``.
        line: s, bang-bang duration of the straight joint line.
        ompl: s, OMPL + TOPP-RA's duration (``None`` if OMPL did not solve it).
    """

    scenario: str
    method: str
    duration: float | None
    wall: float
    line: float
    ompl: float | None


def ompl_durations(
    model: RobotModel, scenarios: list[Scenario], budget: float, seed: int
) -> dict[str, float | None]:
    """OMPL + TOPP-RA's duration (s) of each scenario by name, ``None`` where it found no path
    (or TOPP-RA failed on it); one batch in a child process (:func:`.ompl_rrt.run_child`)."""
    from . import toppra_ratio

    results = ompl_rrt.run_child(model.to_document(), scenarios, budget, seed)
    durations: dict[str, float | None] = {}
    for result in results:
        duration = None
        if result["solved"]:
            try:
                motion = ompl_rrt.time_parameterise(
                    np.array(result["path"]), model.velocity_limits, model.acceleration_limits
                )
                duration = motion.duration
            except (toppra_ratio.ToppraError, ValueError, RuntimeError):
                duration = None
        durations[result["scenario"]] = duration
    return durations


def compare(
    model: RobotModel, scenarios: list[Scenario], ompl: dict[str, float | None]
) -> list[Row]:
    """Plan every scenario with twinarm and pair it with OMPL's duration."""
    rows = []
    for scenario in scenarios:
        began = time.perf_counter()
        try:
            result = plan(model, scenario.start, scenario.goal)
        except PlanningError as error:
            method, duration = error.code, None
        else:
            method, duration = result.report.method, result.trajectory.duration
        wall = time.perf_counter() - began
        line = baseline.bang_bang_duration(
            scenario.goal - scenario.start, model.velocity_limits, model.acceleration_limits
        )
        rows.append(Row(scenario.name, method, duration, wall, line, ompl.get(scenario.name)))
    return rows


def summary(rows: list[Row]) -> dict[str, Any]:
    """Medians over the scenarios both solved: durations (s) and their ratio; the direct plans'
    median ratio to the bang-bang line; twinarm's median planning time (s), overall and by
    candidate."""
    both = [r for r in rows if r.duration is not None and r.ompl is not None]
    mine = statistics.median([r.duration for r in both if r.duration is not None] or [np.nan])
    theirs = statistics.median([r.ompl for r in both if r.ompl is not None] or [np.nan])
    direct = [r.duration / r.line for r in rows if r.method == "direct" and r.duration]
    by_method: dict[str, list[float]] = {}
    for r in rows:
        by_method.setdefault(r.method, []).append(r.wall)
    return {
        "both_solved": len(both),
        "twinarm_median": mine,
        "ompl_median": theirs,
        "ratio": mine / theirs if both else float("nan"),
        "direct_to_line_median": statistics.median(direct) if direct else float("nan"),
        "wall_median": statistics.median(r.wall for r in rows) if rows else float("nan"),
        "wall_median_by_method": {m: statistics.median(w) for m, w in sorted(by_method.items())},
        "count_by_method": {m: len(w) for m, w in sorted(by_method.items())},
    }


def _figure(value: float | None) -> str:
    return "-" if value is None else f"{value:.3f}"


def table(rows: list[Row]) -> str:
    """The rows as aligned text, one scenario a line."""
    lines = [f"{'scenario':34s} {'method':22s} {'twinarm':>8s} {'ompl':>8s} {'line':>7s} wall"]
    for r in rows:
        lines.append(
            f"{r.scenario:34s} {r.method:22s} {_figure(r.duration):>8s} {_figure(r.ompl):>8s} "
            f"{r.line:7.3f} {1e3 * r.wall:.1f} ms"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Run the comparison described by ``argv`` and print it; returns the exit status."""
    p = argparse.ArgumentParser(prog="python -m twinarm.evaluation._duration_comparison")
    p.add_argument("--preset", default="default")
    p.add_argument("--count", type=int, default=suite.DEFAULT_COUNT)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--ompl", type=int, default=50, help="scenarios spread over the suite")
    p.add_argument("--ompl-budget", type=float, default=1.0, help="s per OMPL query")
    p.add_argument("--ompl-seed", type=int, default=1)
    p.add_argument("--ompl-cache", type=Path, help="OMPL durations: read if present, else write")
    args = p.parse_args(argv)
    reason = ompl_rrt.available()
    if reason is not None and not (args.ompl_cache and args.ompl_cache.exists()):
        print(reason, file=sys.stderr)
        return 2
    chosen = suite.generate(args.preset, args.count, args.seed)
    picked = [chosen.scenarios[i] for i in suite.spread(len(chosen.scenarios), args.ompl)]
    if args.ompl_cache and args.ompl_cache.exists():
        ompl = json.loads(args.ompl_cache.read_text(encoding="utf-8"))
    else:
        ompl = ompl_durations(chosen.model, picked, args.ompl_budget, args.ompl_seed)
        if args.ompl_cache:
            args.ompl_cache.write_text(json.dumps(ompl, indent=1) + "\n", encoding="utf-8")
    rows = compare(chosen.model, picked, ompl)
    print(table(rows))
    print(json.dumps(summary(rows), indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())

__all__ = [
    "Row",
    "compare",
    "main",
    "ompl_durations",
    "summary",
    "table",
]
