"""Benchmark (not a test): how often timing coordination saves a straight joint line, and its cost.

    python bench/coordination_bench.py [--count 100] [--seed 0] [--grid 48] [--preset dual-iiwa14]

For each scenario family of :mod:`twinarm.evaluation.scenarios` (crossing, random and, where the
planner has it, uniform; ``--count`` scenarios each, seed ``--seed``), calls
:func:`twinarm.planner._coordination.search` once per scenario (after one warm-up call) with a
:class:`~twinarm.planner._validity.Validity` at the model's safety distance and each arm's
:func:`~twinarm.planner._coordination.straight_line_durations` under the model's limits, and
prints:

- how many straight joint lines (both arms synchronised) the checker refuses, and how many of
  those coordination solves;
- the wall time per call (``time.perf_counter`` around ``search``): median and p99 over all
  calls, and over the calls whose straight line was refused; and the same for the process's CPU
  time (``time.process_time``), which other processes on a shared machine disturb less;
- for the solved ones: the median number of waypoints, of blocked grid nodes, and the median
  ratio of the coordinated duration estimate to the slower arm's straight-line duration;
- how many solved motions the independent checker (:mod:`twinarm.evaluation.checker`) confirms
  at :data:`CHECKER_SAMPLES` points per edge (least link distance >= the safety distance).

One run on a possibly shared machine: figures are printed, never asserted.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable

import numpy as np
from twinarm.evaluation import scenarios as scenario_families
from twinarm.evaluation.checker import link_distance
from twinarm.evaluation.report import machine_note
from twinarm.evaluation.scenarios import Scenario
from twinarm.planner import RobotModel, preset
from twinarm.planner._coordination import GRID, search, straight_line_durations
from twinarm.planner._validity import Validity

CHECKER_SAMPLES = 200
"""Points per returned edge at which the independent checker measures the link distance."""
CHECKER_SLACK = 1e-9
"""Model units: rounding allowed between the planner's and the checker's distances."""
FAMILIES = ("crossing", "random", "uniform")


def families(model: RobotModel, count: int, seed: int) -> dict[str, list[Scenario]]:
    """The scenario families the planner provides, by name."""
    out = {}
    for name in FAMILIES:
        generate: Callable[..., list[Scenario]] | None = getattr(
            scenario_families, f"{name}_scenarios", None
        )
        if generate is None:
            print(f"({name}_scenarios is not in twinarm.evaluation.scenarios: skipped)")
            continue
        out[name] = generate(model, count, seed)
    return out


def confirmed(model_document: dict, waypoints: np.ndarray, safety: float) -> bool:
    """Whether the independent checker finds every edge clear at dense samples."""
    fractions = np.linspace(0.0, 1.0, CHECKER_SAMPLES)[:, None, None]
    q = (waypoints[:-1] + fractions * (waypoints[1:] - waypoints[:-1])).reshape(-1, 14)
    distance, _ = link_distance(model_document, q)
    return bool(distance.min() >= safety - CHECKER_SLACK)


def percentile(values: list[float], share: float) -> float:
    return float(np.percentile(values, share)) if values else float("nan")


def run_family(
    name: str, suite: list[Scenario], model: RobotModel, validity: Validity, grid: int
) -> None:
    document = model.to_document()
    safety = model.safety_distance
    walls, refused_walls, cpus, refused_cpus = [], [], [], []
    refused = solved = checker_ok = 0
    corners, blocked, ratios = [], [], []
    for scenario in suite:
        times = straight_line_durations(
            scenario.start, scenario.goal, model.velocity_limits, model.acceleration_limits
        )
        straight = bool(validity.edges(scenario.start[None], scenario.goal[None])[0])
        tick, cpu_tick = time.perf_counter(), time.process_time()
        result = search(scenario.start, scenario.goal, validity, times, grid)
        wall, cpu = time.perf_counter() - tick, time.process_time() - cpu_tick
        walls.append(wall)
        cpus.append(cpu)
        if straight:
            continue
        refused += 1
        refused_walls.append(wall)
        refused_cpus.append(cpu)
        if result.waypoints is None:
            continue
        solved += 1
        corners.append(len(result.waypoints))
        blocked.append(result.blocked_nodes)
        ratios.append(result.duration / float(times.max()))
        checker_ok += confirmed(document, result.waypoints, safety)
    print(f"\n{name}: {len(suite)} scenarios, grid {grid}")
    print(f"  straight line refused: {refused}; solved by coordination: {solved}")
    for clock, every, refused_only in (("wall", walls, refused_walls), ("CPU", cpus, refused_cpus)):
        print(
            f"  {clock} per call: median {percentile(every, 50) * 1e3:.2f} ms, "
            f"p99 {percentile(every, 99) * 1e3:.2f} ms (all); "
            f"median {percentile(refused_only, 50) * 1e3:.2f} ms, "
            f"p99 {percentile(refused_only, 99) * 1e3:.2f} ms (straight line refused)"
        )
    if solved:
        print(
            f"  solved: median waypoints {statistics.median(corners):g}, blocked nodes "
            f"{statistics.median(blocked):g} of {(grid + 1) ** 2}, duration / slower arm's "
            f"{statistics.median(ratios):.3f} (max {max(ratios):.3f}); "
            f"confirmed by the independent checker: {checker_ok}/{solved}"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--count", type=int, default=100)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--grid", type=int, default=GRID)
    parser.add_argument("--preset", default="dual-iiwa14")
    args = parser.parse_args()
    model = preset(args.preset)
    validity = Validity(model, model.safety_distance)
    print(f"coordination bench: {args.preset}, seed {args.seed}; {machine_note()}")
    suites = families(model, args.count, args.seed)
    warm = next(iter(suites.values()))[0]
    search(warm.start, warm.goal, validity, (1.0, 1.0), args.grid)
    for name, suite in suites.items():
        run_family(name, suite, model, validity, args.grid)


if __name__ == "__main__":
    main()
