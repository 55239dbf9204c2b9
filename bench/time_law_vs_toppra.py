"""Benchmark (not a test): twinarm's time law against TOPP-RA's time-optimal one, same path.

    python bench/time_law_vs_toppra.py [--count 200] [--crossing 100] [--uniform 100] [--seed 0]
                                       [--preset default]

Needs the ``bench`` extra (``pip install '.[bench]'``: toppra, which brings scipy).

For every successful plan of a seeded suite of :mod:`twinarm.evaluation.scenarios`, takes twinarm's
geometric path (the sampled joint positions, as a path in joint space) and asks TOPP-RA for the
time-optimal motion along it under the same joint velocity and acceleration limits:

- twinarm stops at every intermediate point (a corner of the wrist path), so the path is split
  at the ``report.intermediate_points[..].time`` instants and each rest-to-rest piece is
  parameterised separately; the TOPP-RA duration is the sum of the pieces';
- each piece: waypoints = every :data:`WAYPOINT_STRIDE`-th sample plus its last, path parameter
  = cumulative joint-space chord length (rad), ``toppra.SplineInterpolator`` (cubic,
  not-a-knot) through them, ``JointVelocityConstraint`` and ``JointAccelerationConstraint``,
  algorithm ``TOPPRA`` on :data:`GRIDPOINTS` uniform grid points, parametrizer
  ``ParametrizeConstAccel``, rest to rest.

Prints the median, p10 and p90 of ratio = twinarm duration / TOPP-RA duration (aim: median
<= 1.2), the TOPP-RA compute time and how often TOPP-RA failed.

TOPP-RA enforces the limits at its grid points only; where the path bends sharply between two
of them its motion can exceed them. So each TOPP-RA motion is also sampled every
:data:`CHECK_STEP` s, and a second ratio is printed against the TOPP-RA motion slowed uniformly
(per piece, by ``max(1, v/v_max, sqrt(a/a_max))``) until it respects the limits everywhere: the
true time-optimal duration lies between the two TOPP-RA figures. One run; figures are printed,
never asserted.
"""

from __future__ import annotations

import logging
import statistics
import sys
import time
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from twinarm.evaluation.report import package_version
from twinarm.evaluation.toppra_ratio import (
    WAYPOINT_STRIDE,
    ToppraError,
    parameterise,
    split,
    waypoints,
)
from twinarm.planner import Plan, PlanningError, plan, preset

sys.path.insert(0, str(Path(__file__).resolve().parent))
from planner_bench import (
    cap_memory,
    describe_suites,
    fmt_time,
    machine_note,
    percentile,
    seeded_suites,
    suite_arguments,
)

try:
    import toppra  # noqa: F401 - fail early with the install hint
except ImportError:  # pragma: no cover - depends on the environment
    sys.exit("toppra is needed: python -m pip install '.[bench]'")

GRIDPOINTS = 200
"""Default TOPP-RA grid points per piece (uniform in the path parameter; ``--gridpoints``)."""
CHECK_STEP = 1e-3
"""Time step (s) at which the TOPP-RA motions are sampled for the limit sanity check."""
AIM_RATIO = 1.2
"""The issue's aim for the median of twinarm duration / TOPP-RA duration."""


@dataclass
class Comparison:
    """One plan: twinarm and TOPP-RA durations (s, TOPP-RA as returned and slowed to respect
    the limits between grid points), TOPP-RA compute time (s), pieces, and the largest
    |velocity| and |acceleration| of the returned TOPP-RA motion as shares of their limits."""

    scenario: str
    family: str
    twinarm: float
    toppra: float
    feasible: float
    compute: float
    pieces: int
    velocity_share: float
    acceleration_share: float


def pieces(result: Plan) -> list[np.ndarray]:
    """The rest-to-rest pieces (M, 14) of a plan's sampled path, split at the sample nearest to
    each intermediate point's time (the motion is at rest there)."""
    corners = [w.time for arm in result.report.intermediate_points for w in arm]
    return split(result.trajectory.time_from_start, result.trajectory.positions, corners)


def toppra_piece(
    s: np.ndarray, q: np.ndarray, v: np.ndarray, a: np.ndarray, gridpoints: int
) -> tuple[float, float, float, float]:
    """TOPP-RA on one piece (limits v, a of shape (14,)): duration (s), compute time (s), and the
    largest shares of the velocity and acceleration limits reached (sampled every
    :data:`CHECK_STEP`)."""
    began = time.perf_counter()
    trajectory = parameterise(s, q, v, a, gridpoints)
    compute = time.perf_counter() - began
    duration = float(trajectory.duration)
    ts = np.linspace(0.0, duration, max(int(duration / CHECK_STEP), 2) + 1)
    v_share = float(np.max(np.abs(trajectory(ts, 1)) / v))
    a_share = float(np.max(np.abs(trajectory(ts, 2)) / a))
    return duration, compute, v_share, a_share


def compare(
    result: Plan, name: str, family: str, v: np.ndarray, a: np.ndarray, gridpoints: int
) -> Comparison:
    """TOPP-RA over all pieces of a plan; raises :class:`ToppraError`."""
    total = feasible = compute = v_share = a_share = 0.0
    parts = pieces(result)
    for piece in parts:
        path = waypoints(piece)
        if path is None:
            continue
        duration, seconds, vs, acs = toppra_piece(*path, v, a, gridpoints)
        total += duration
        feasible += duration * max(1.0, vs, float(np.sqrt(acs)))
        compute += seconds
        v_share, a_share = max(v_share, vs), max(a_share, acs)
    return Comparison(
        name,
        family,
        result.trajectory.duration,
        total,
        feasible,
        compute,
        len(parts),
        v_share,
        a_share,
    )


def summarise(label: str, rows: list[Comparison]) -> list[str]:
    """Printed lines of the ratio figures of some comparisons."""
    if not rows:
        return [f"--- {label}: no comparisons"]
    lines = [f"--- {label}: {len(rows)} plans"]
    for what, ratios in (
        ("TOPP-RA as returned", [r.twinarm / r.toppra for r in rows]),
        ("TOPP-RA slowed to the limits", [r.twinarm / r.feasible for r in rows]),
    ):
        lines.append(
            f"ratio twinarm / {what}: median {statistics.median(ratios):.2f} "
            f"(aim <= {AIM_RATIO}), p10 {percentile(ratios, 10):.2f}, "
            f"p90 {percentile(ratios, 90):.2f}, min {min(ratios):.2f}, max {max(ratios):.2f}"
        )
    over = [max(r.velocity_share, float(np.sqrt(r.acceleration_share))) for r in rows]
    return [
        *lines,
        f"durations: twinarm median {statistics.median(r.twinarm for r in rows):.2f} s, "
        f"TOPP-RA median {statistics.median(r.toppra for r in rows):.2f} s (slowed "
        f"{statistics.median(r.feasible for r in rows):.2f} s); rest-to-rest pieces per plan: "
        f"median {statistics.median(r.pieces for r in rows):g}, max {max(r.pieces for r in rows)}",
        f"TOPP-RA motions over a limit between grid points: {sum(x > 1.01 for x in over)} of "
        f"{len(rows)} by > 1 % (largest v/v_max {max(r.velocity_share for r in rows):.3f}, "
        f"a/a_max {max(r.acceleration_share for r in rows):.3f}, median a/a_max "
        f"{statistics.median(r.acceleration_share for r in rows):.3f})",
        f"TOPP-RA compute time per plan (all pieces): median "
        f"{fmt_time(statistics.median(r.compute for r in rows))}, p90 "
        f"{fmt_time(percentile([r.compute for r in rows], 90))}",
    ]


def main(argv: list[str] | None = None) -> int:
    parser = suite_arguments(__doc__.split("\n\n")[0])
    parser.add_argument(
        "--gridpoints",
        type=int,
        default=GRIDPOINTS,
        help=f"TOPP-RA grid points per piece (default {GRIDPOINTS})",
    )
    args = parser.parse_args(argv)
    logging.getLogger("toppra").setLevel(logging.ERROR)
    warnings.filterwarnings("ignore", module="toppra")
    cap_memory(args.memory_gb)
    model = preset(args.preset)
    print(machine_note())
    print(
        f"toppra {package_version('toppra')}, scipy {package_version('scipy')}; waypoints every "
        f"{WAYPOINT_STRIDE}th sample, {args.gridpoints} grid points per piece, "
        "ParametrizeConstAccel"
    )
    suites = seeded_suites(model, args)
    print(
        f"suite: model {model.name!r}, seed {args.seed}, {describe_suites(suites)}; limits: "
        "the model's (scale 1)"
    )
    began = time.perf_counter()
    rows: list[Comparison] = []
    planned = failed_plans = 0
    toppra_failures: list[str] = []
    for family, scenarios in suites.items():
        for scenario in scenarios:
            try:
                result = plan(model, scenario.start, scenario.goal)
            except (PlanningError, MemoryError):
                failed_plans += 1
                continue
            planned += 1
            try:
                rows.append(
                    compare(
                        result,
                        scenario.name,
                        family,
                        model.velocity_limits,
                        model.acceleration_limits,
                        args.gridpoints,
                    )
                )
            except (ToppraError, ValueError, RuntimeError) as error:
                toppra_failures.append(f"{scenario.name}: {type(error).__name__}: {error}")
    print(
        f"plans: {planned} successful, {failed_plans} failed (not compared); TOPP-RA failed on "
        f"{len(toppra_failures)} of the {planned} successful plans"
    )
    for line in toppra_failures[:5]:
        print(f"  {line}")
    for line in summarise("all", rows):
        print(line)
    for family in suites:
        for line in summarise(family, [r for r in rows if r.family == family]):
            print(line)
    print(f"benchmark wall time: {fmt_time(time.perf_counter() - began)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
