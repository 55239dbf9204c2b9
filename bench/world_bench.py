"""The cost of the collision world: a ``direct`` plan with the table and 8 obstacles against the
same plan with the arms alone (no table, no obstacles) and with the table alone.

Requests: seeded draws within +-0.3 rad of the sample request (both arms bent forward over the
table), kept where ``direct`` plans in all three worlds; each is planned REPEATS times per world
and the fastest is kept (the least disturbed by the machine), then the median over the requests
is printed, with the ratio to the arms alone. The 8 obstacles are boxes and spheres around the
shared workspace (on the table in front, beside and behind the arms, overhead), none on the
direct lines' way, so that every pair is checked and none refuses. They are timed twice: the
same documents at every request (a static world, whose scene the planner keeps by its
documents) and new documents at every request (each moved by a nanometre more, as a world
that changes would be: validated and its scene built each time).

    python bench/world_bench.py [--requests 300] [--repeats 3]
"""

from __future__ import annotations

import argparse
import itertools
import statistics
import time

import numpy as np
from twinarm.planner import PlanningError, PlanOptions, RobotModel, plan, preset

SAMPLE_START = np.array([0.0, 0.4, 0.0, -1.6, 0.0, 1.0, 0.0] * 2)
SAMPLE_GOAL = np.array([0.3, 0.6, 0.0, -1.4, 0.0, 1.0, 0.0, -0.3, 0.6, 0.0, -1.4, 0.0, 1.0, 0.0])
OBSTACLES = [
    {"type": "box", "name": "crate", "center": [1.05, 0.0, 0.15], "half_sizes": [0.1, 0.25, 0.15]},
    {"type": "box", "name": "bin_left", "center": [0.3, 1.0, 0.1], "half_sizes": [0.15, 0.1, 0.1]},
    {
        "type": "box",
        "name": "bin_right",
        "center": [0.3, -1.0, 0.1],
        "half_sizes": [0.15, 0.1, 0.1],
        "rpy": [0.0, 0.0, 0.4],
    },
    {"type": "box", "name": "wall", "center": [-0.6, 0.0, 0.5], "half_sizes": [0.05, 1.0, 0.5]},
    {"type": "sphere", "name": "lamp", "center": [0.4, 0.0, 1.6], "radius": 0.1},
    {"type": "sphere", "name": "ball", "center": [1.0, 0.7, 0.1], "radius": 0.1},
    {"type": "sphere", "name": "cup", "center": [1.0, -0.7, 0.1], "radius": 0.06},
    {"type": "box", "name": "shelf", "center": [0.2, 0.0, 1.45], "half_sizes": [0.3, 0.6, 0.02]},
]
"""The 8 obstacles of the loaded world (world frame, m)."""


def arms_alone() -> RobotModel:
    """dual-iiwa14 without its table."""
    document = preset("dual-iiwa14").to_document()
    document["world"], document["allowed_contacts"] = [], []
    return RobotModel.from_document(document)


_MOVES = itertools.count(1)
"""How many nanometres the next new obstacle documents are moved by."""


def moved_obstacles() -> list[dict]:
    """The 8 obstacles as new documents, each moved up by a nanometre more than the last."""
    shift = next(_MOVES) * 1e-9
    return [
        {**shape, "center": [*shape["center"][:2], shape["center"][2] + shift]}
        for shape in OBSTACLES
    ]


def fastest(model: RobotModel, start, goal, obstacles, repeats: int) -> float | None:
    """The least wall time (s) of ``repeats`` direct plans, or ``None`` if refused;
    ``obstacles`` a list, or a function that makes the documents of each plan."""
    best = np.inf
    for _ in range(repeats):
        documents = obstacles() if callable(obstacles) else obstacles
        tick = time.perf_counter()
        try:
            plan(model, start, goal, PlanOptions(strategy="direct"), obstacles=documents)
        except PlanningError:
            return None
        best = min(best, time.perf_counter() - tick)
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--requests", type=int, default=300)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    worlds = {
        "arms alone": (arms_alone(), []),
        "table": (preset("dual-iiwa14"), []),
        "table + 8 obstacles": (preset("dual-iiwa14"), OBSTACLES),
        "table + 8 new obstacles": (preset("dual-iiwa14"), moved_obstacles),
    }
    rng = np.random.default_rng(0)
    times: dict[str, list[float]] = {name: [] for name in worlds}
    samples: list[int] = []
    drawn = 0
    while len(samples) < args.requests and drawn < 20 * args.requests:
        drawn += 1
        start = SAMPLE_START + rng.uniform(-0.3, 0.3, 14)
        goal = SAMPLE_GOAL + rng.uniform(-0.3, 0.3, 14)
        got = {
            name: fastest(model, start, goal, obstacles, args.repeats)
            for name, (model, obstacles) in worlds.items()
        }
        if any(value is None for value in got.values()):
            continue
        for name, value in got.items():
            if value is not None:  # none is (see above)
                times[name].append(value)
        samples.append(
            len(
                plan(
                    worlds["table"][0], start, goal, PlanOptions(strategy="direct")
                ).trajectory.time_from_start
            )
        )
    base = statistics.median(times["arms alone"])
    print(
        f"{len(samples)} direct plans (of {drawn} drawn), "
        f"median {statistics.median(samples)} samples"
    )
    for name, values in times.items():
        median = statistics.median(values)
        print(f"  {name:22s} median {median * 1e3:7.2f} ms   x{median / base:.2f}")


if __name__ == "__main__":
    main()
