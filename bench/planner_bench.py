"""Benchmark (not a test): wall time, stage breakdown and success rate of ``plan()``.

    python bench/planner_bench.py [--count 60] [--crossing 60] [--uniform 60] [--seed 0]
                                  [--preset default,paper]

For each preset of ``--preset`` (comma-separated; default both), plans a seeded suite of
:mod:`twinarm.evaluation.scenarios` (``--count`` random, ``--crossing`` crossing and
``--uniform`` uniform scenarios, the last drawn over the whole joint ranges; by default a third
each, as the default evaluation splits its suite), one plan each after one warm-up plan, in this
process, and prints:

- per family (random, crossing, uniform): the wall time per plan (``time.perf_counter`` around
  ``plan()``), median and p99, over the successful plans and over all (failures included); the
  median of each ``report.timing.stages`` entry (successful plans only: an error carries no
  timing); the success rate, and the failures by code with their most frequent messages
  (numbers replaced by ``#``);
- per method returned (``report.method``: direct, coordinated, paper, fallback; and the refused
  requests): the number of plans, median and p99 of the wall time (and of this thread's CPU
  time, which leaves out what other work on a shared machine adds), against the issue's aims
  for direct plans (median <= 300 us, p99 <= 1 ms);
- over all plans of the suite (refusals included): median and p99, against the aim of a median
  <= 2 ms.

One run on a possibly shared machine: figures are printed, never asserted; the machine note
gives the load average before and after. Address space is capped (``--memory-gb``) so a plan
that would exhaust the machine's memory fails with ``MemoryError`` (counted as a failure)
instead of taking the machine down.
"""

from __future__ import annotations

import argparse
import os
import platform
import re
import resource
import statistics
import subprocess
import sys
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from twinarm.evaluation.scenarios import (
    Scenario,
    crossing_scenarios,
    random_scenarios,
    uniform_scenarios,
)
from twinarm.planner import PLANNER_VERSION, PlanningError, RobotModel, plan, preset

AIM_MEDIAN_S = 300e-6
"""The issue's aim for the median wall time per direct plan, s."""
AIM_P99_S = 1e-3
"""The issue's aim for the 99th percentile of the wall time per direct plan, s."""
AIM_SUITE_MEDIAN_S = 2e-3
"""The issue's aim for the median wall time over all plans of the default suite, s."""
METHODS = ("direct", "coordinated", "paper", "paper_strategy", "fallback")
"""Methods a plan can report, in the order printed (those with no plan are left out)."""
SHARE = 60
"""Default scenarios per family (a third each, as the default evaluation splits its suite)."""
REFUSED = "refused"
"""The row of the requests no method planned."""
MESSAGES_SHOWN = 3
"""Most frequent failure messages printed per code."""
REPO = Path(__file__).resolve().parents[1]


@dataclass
class Outcome:
    """One timed plan: wall time (s), the error code (None on success), message, stages (s)."""

    scenario: str
    wall: float
    code: str | None
    message: str = ""
    stages: dict[str, float] = field(default_factory=dict)
    total: float = 0.0
    method: str = REFUSED
    cpu: float = 0.0
    duration: float = 0.0


def machine_note() -> str:
    """CPU count, Python, numpy, platform, planner version and the checkout's commit."""
    try:
        commit = subprocess.run(
            ["git", "-C", str(REPO), "rev-parse", "--short", "HEAD"],
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "-C", str(REPO), "status", "--porcelain", "--untracked-files=no"],
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
        commit += " (with uncommitted changes)" if dirty else ""
    except (OSError, subprocess.CalledProcessError):
        commit = "unknown"
    return (
        f"machine: {os.cpu_count()} CPUs ({platform.machine()}, {platform.system()}), "
        f"Python {platform.python_version()}, numpy {np.__version__}; "
        f"planner {PLANNER_VERSION}, commit {commit}; {load_note()}"
    )


def load_note() -> str:
    """The machine's load average over 1, 5 and 15 minutes (other work slows every figure)."""
    try:
        loads = os.getloadavg()
    except OSError:  # pragma: no cover - platform without it
        return "load average unknown"
    return "load average " + ", ".join(f"{x:.2f}" for x in loads)


def cap_memory(gigabytes: float) -> None:
    """Cap this process's address space so a runaway allocation raises ``MemoryError``."""
    limit = int(gigabytes * 2**30)
    _, hard = resource.getrlimit(resource.RLIMIT_AS)
    if hard != resource.RLIM_INFINITY:
        limit = min(limit, hard)
    resource.setrlimit(resource.RLIMIT_AS, (limit, hard))


def timed_plan(model: RobotModel, scenario: Scenario) -> Outcome:
    """Plan one scenario; the wall time includes everything ``plan()`` does, and so does the
    CPU time of this thread (``time.thread_time``: what other work on a shared machine adds
    to the wall time, it leaves out)."""
    began, began_cpu = time.perf_counter(), time.thread_time()
    try:
        result = plan(model, scenario.start, scenario.goal)
    except PlanningError as error:
        wall, cpu = time.perf_counter() - began, time.thread_time() - began_cpu
        return Outcome(
            scenario=scenario.name, wall=wall, code=error.code, message=error.message, cpu=cpu
        )
    except MemoryError:
        wall, cpu = time.perf_counter() - began, time.thread_time() - began_cpu
        return Outcome(
            scenario=scenario.name,
            wall=wall,
            code="MemoryError",
            message="address space cap reached",
            cpu=cpu,
        )
    wall, cpu = time.perf_counter() - began, time.thread_time() - began_cpu
    timing = result.report.timing
    return Outcome(
        scenario=scenario.name,
        wall=wall,
        code=None,
        stages=dict(timing.stages),
        total=timing.total,
        method=result.report.method,
        cpu=cpu,
        duration=result.report.duration,
    )


def percentile(values: list[float], q: float) -> float:
    """The q-th percentile (numpy's default linear interpolation)."""
    return float(np.percentile(np.array(values), q))


def fmt_time(seconds: float) -> str:
    """Seconds as us below 1 ms, ms below 1 s, else s."""
    if seconds < 1e-3:
        return f"{seconds * 1e6:.0f} us"
    if seconds < 1.0:
        return f"{seconds * 1e3:.1f} ms"
    return f"{seconds:.2f} s"


def message_shape(message: str) -> str:
    """A failure message with its numbers replaced by ``#`` (so that like messages group)."""
    return re.sub(r"(?<![\w.^])-?\d+(\.\d+)?(e[-+]?\d+)?", "#", message)


def summarise(family: str, outcomes: list[Outcome]) -> list[str]:
    """Printed lines of one family's figures."""
    lines = [f"--- {family}: {len(outcomes)} scenarios"]
    if not outcomes:
        return lines
    ok = [o for o in outcomes if o.code is None]
    walls_all = [o.wall for o in outcomes]
    lines.append(f"success: {len(ok)}/{len(outcomes)} ({100.0 * len(ok) / len(outcomes):.1f} %)")
    rows = [("all", walls_all)]
    if ok:
        rows.insert(0, ("successful", [o.wall for o in ok]))
    for label, walls in rows:
        median = statistics.median(walls)
        lines.append(
            f"wall per plan, {label:>10} (n={len(walls)}): median {fmt_time(median)}, p99 "
            f"{fmt_time(percentile(walls, 99))}, min {fmt_time(min(walls))}, "
            f"max {fmt_time(max(walls))}"
        )
    if ok:
        med = statistics.median(o.wall for o in ok)
        p99 = percentile([o.wall for o in ok], 99)
        lines.append(
            f"aims (successful plans): median {fmt_time(med)} vs <= {fmt_time(AIM_MEDIAN_S)}"
            f" ({med / AIM_MEDIAN_S:.0f}x), p99 {fmt_time(p99)} vs <= {fmt_time(AIM_P99_S)}"
            f" ({p99 / AIM_P99_S:.0f}x)"
        )
        stage_names = list(dict.fromkeys(name for o in ok for name in o.stages))
        median_total = statistics.median(o.total for o in ok)
        lines.append(
            f"stages (median over successful plans; report total {fmt_time(median_total)}):"
        )
        for name in stage_names:
            values = [o.stages[name] for o in ok if name in o.stages]
            value = statistics.median(values)
            lines.append(
                f"  {name:<14} {fmt_time(value):>10}  ({100.0 * value / median_total:5.1f} % of "
                f"the median total; p99 {fmt_time(percentile(values, 99))})"
            )
        # top-level stages only: "paper.path" and the like are parts of "paper"
        rest = [o.total - sum(v for k, v in o.stages.items() if "." not in k) for o in ok]
        lines.append(
            f"  {'rest':<14} {fmt_time(statistics.median(rest)):>10}  (total minus the stages: "
            f"input checks, the report, and earlier push distances that failed; p99 "
            f"{fmt_time(percentile(rest, 99))})"
        )
    lines.extend(duration_lines(ok))
    slowest = max(outcomes, key=lambda o: o.wall)
    lines.append(
        f"slowest: {slowest.scenario} in {fmt_time(slowest.wall)}: {slowest.code or 'OK'} "
        f"{slowest.message}".rstrip()
    )
    codes = Counter(o.code for o in outcomes if o.code is not None)
    if codes:
        lines.append("failures by code:")
        for code, n in codes.most_common():
            failed = [o for o in outcomes if o.code == code]
            walls = [o.wall for o in failed]
            lines.append(
                f"  {code}: {n} ({100.0 * n / len(outcomes):.1f} %), wall median "
                f"{fmt_time(statistics.median(walls))}"
            )
            shapes = Counter(message_shape(o.message) for o in failed)
            for shape, m in shapes.most_common(MESSAGES_SHOWN):
                lines.append(f"      {m:4d} x {shape}")
    return lines


def duration_lines(ok: list[Outcome]) -> list[str]:
    """Printed lines of the successful plans per method: count, wall time (median, p99) and
    motion duration (median, max)."""
    lines = ["methods (successful plans): count, wall median / p99, motion duration median / max:"]
    for method, n in Counter(o.method for o in ok).most_common():
        walls = [o.wall for o in ok if o.method == method]
        durations = [o.duration for o in ok if o.method == method]
        lines.append(
            f"  {method:<12} {n:4d}  wall {fmt_time(statistics.median(walls))} / "
            f"{fmt_time(percentile(walls, 99))}  duration {statistics.median(durations):.3f} s / "
            f"{max(durations):.3f} s"
        )
    return lines


def suite_arguments(
    description: str, count: int = 200, others: int | None = None, presets: str = "default"
) -> argparse.ArgumentParser:
    """The command-line options that choose a seeded suite, shared by the planner benchmarks:
    ``count`` random scenarios by default, ``others`` crossing and uniform ones (``None``:
    ``--count`` / 2), model ``presets``."""
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument(
        "--count", type=int, default=count, help=f"random scenarios (default {count})"
    )
    others_help = "count / 2" if others is None else str(others)
    parser.add_argument(
        "--crossing",
        type=int,
        default=others,
        help=f"crossing scenarios (default {others_help})",
    )
    parser.add_argument(
        "--uniform",
        type=int,
        default=others,
        help=f"scenarios drawn over the whole joint ranges (default {others_help})",
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the suite (default 0)")
    parser.add_argument("--preset", default=presets, help=f"model preset (default {presets!r})")
    parser.add_argument(
        "--memory-gb", type=float, default=4.0, help="address-space cap, GiB (default 4)"
    )
    return parser


def seeded_suites(model: RobotModel, args: argparse.Namespace) -> dict[str, list[Scenario]]:
    """The scenarios of each family that :func:`suite_arguments`' options ask for (families
    asked for 0 scenarios are left out)."""
    half = args.count // 2
    counts = {
        "random": (random_scenarios, args.count),
        "crossing": (crossing_scenarios, half if args.crossing is None else args.crossing),
        "uniform": (uniform_scenarios, half if args.uniform is None else args.uniform),
    }
    return {
        family: make(model, count, args.seed)
        for family, (make, count) in counts.items()
        if count > 0
    }


def describe_suites(suites: dict[str, list[Scenario]]) -> str:
    """E.g. ``"200 random + 100 crossing + 100 uniform scenarios"``."""
    return " + ".join(f"{len(s)} {family}" for family, s in suites.items()) + " scenarios"


def method_lines(outcomes: list[Outcome]) -> list[str]:
    """Printed lines of the per-method and whole-suite figures of one preset."""
    lines = [
        "per method (wall time per plan, and this thread's CPU time; refused: the requests no "
        "method planned):"
    ]
    for method in (*METHODS, REFUSED):
        walls = [o.wall for o in outcomes if o.method == method]
        if not walls:
            continue
        cpus = [o.cpu for o in outcomes if o.method == method]
        aim = ""
        if method == "direct":
            median, p99 = statistics.median(walls), percentile(walls, 99)
            aim = (
                f"  (aims: median <= {fmt_time(AIM_MEDIAN_S)} "
                f"{'met' if median <= AIM_MEDIAN_S else 'missed'}, p99 <= "
                f"{fmt_time(AIM_P99_S)} {'met' if p99 <= AIM_P99_S else 'missed'})"
            )
        lines.append(
            f"  {method:<14} n={len(walls):<4d} median {fmt_time(statistics.median(walls)):>9}"
            f"  p99 {fmt_time(percentile(walls, 99)):>9}  | cpu median "
            f"{fmt_time(statistics.median(cpus)):>9}  p99 {fmt_time(percentile(cpus, 99)):>9}"
            f"{aim}"
        )
    walls = [o.wall for o in outcomes]
    median = statistics.median(walls)
    cpus = [o.cpu for o in outcomes]
    lines.append(
        f"all plans (n={len(walls)}, refusals included): median {fmt_time(median)}, p99 "
        f"{fmt_time(percentile(walls, 99))} | cpu median {fmt_time(statistics.median(cpus))}, "
        f"p99 {fmt_time(percentile(cpus, 99))} (aim: median <= {fmt_time(AIM_SUITE_MEDIAN_S)} "
        f"{'met' if median <= AIM_SUITE_MEDIAN_S else 'missed'})"
    )
    return lines


def bench_preset(name: str, args: argparse.Namespace) -> None:
    """Plan and print the figures of one preset's suite."""
    model = preset(name)
    began = time.perf_counter()
    suites = seeded_suites(model, args)
    print(
        f"=== suite: model {model.name!r} (preset {name!r}), seed {args.seed}, "
        f"{describe_suites(suites)}, generated in "
        f"{fmt_time(time.perf_counter() - began)} (not timed below)"
    )
    warm = next((s for family in suites.values() for s in family), None)
    if warm is not None:
        outcome = timed_plan(model, warm)
        print(f"warm-up: {warm.name}: {outcome.code or 'OK'} in {fmt_time(outcome.wall)}")
    print("one run, one plan at a time, time.perf_counter around plan(); p99 = numpy percentile")
    everything: list[Outcome] = []
    for family, scenarios in suites.items():
        outcomes = [timed_plan(model, s) for s in scenarios]
        everything += outcomes
        print("\n".join(summarise(family, outcomes)), flush=True)
    if everything:
        print("\n".join(method_lines(everything)), flush=True)


def main(argv: list[str] | None = None) -> int:
    parser = suite_arguments(
        __doc__.split("\n\n")[0], count=SHARE, others=SHARE, presets="default,paper"
    )
    args = parser.parse_args(argv)
    cap_memory(args.memory_gb)
    print(machine_note())
    began = time.perf_counter()
    for name in args.preset.split(","):
        bench_preset(name.strip(), args)
    print(f"benchmark wall time: {fmt_time(time.perf_counter() - began)}; {load_note()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
