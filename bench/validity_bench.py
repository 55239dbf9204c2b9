"""Micro-benchmark of batched edge validity (twinarm.planner._validity), the hot path of search.

For batches of 1, 10 and 100 edges on a preset (default dual-iiwa14): edge starts drawn uniformly
over the joint limits among valid configurations, each edge a random direction of joint-space
length ``--step`` rad (default 0.3) clipped into the limits. Prints edges per second (best of
``--repeat`` timed rounds, each at least ``--seconds`` long) and the share of edges found valid.

    python bench/validity_bench.py [--preset dual-iiwa14] [--step 0.3] [--seed 0]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from twinarm.planner._presets import PRESETS, preset
from twinarm.planner._validity import Validity

BATCHES = (1, 10, 100)
POOL = 2000
"""Edges drawn once; each timed call takes the next batch from this pool."""


def draw_edges(validity: Validity, step: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Shapes (POOL, 14), (POOL, 14), rad: valid starts and ends one random step away."""
    rng = np.random.default_rng(seed)
    limits = validity.model.position_limits
    starts = np.empty((0, 14))
    while len(starts) < POOL:
        q = rng.uniform(limits[:, 0], limits[:, 1], (POOL, 14))
        starts = np.concatenate([starts, q[validity.configurations(q)]])
    starts = starts[:POOL]
    direction = rng.normal(size=(POOL, 14))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    ends = np.clip(starts + step * direction, limits[:, 0], limits[:, 1])
    return starts, ends


def edges_per_second(
    validity: Validity, q0: np.ndarray, q1: np.ndarray, batch: int, seconds: float, repeat: int
) -> float:
    """Best over ``repeat`` rounds of edges checked per second at ``batch`` edges a call."""
    best = 0.0
    offsets = range(0, POOL - batch + 1, batch)
    for _ in range(repeat):
        done, tick = 0, time.perf_counter()
        while True:
            for k in offsets:
                validity.edges(q0[k : k + batch], q1[k : k + batch])
                done += batch
                if time.perf_counter() - tick >= seconds:
                    break
            elapsed = time.perf_counter() - tick
            if elapsed >= seconds:
                break
        best = max(best, done / elapsed)
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--preset", default="dual-iiwa14", choices=PRESETS)
    parser.add_argument("--step", type=float, default=0.3, help="edge length, rad")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--seconds", type=float, default=1.0, help="length of a timed round")
    parser.add_argument("--repeat", type=int, default=3, help="timed rounds per batch size")
    args = parser.parse_args()
    validity = Validity.for_request(preset(args.preset))
    q0, q1 = draw_edges(validity, args.step, args.seed)
    valid = validity.edges(q0, q1)
    print(
        f"{args.preset}: {POOL} edges of {args.step} rad from valid starts, "
        f"{valid.mean():.1%} valid, clearance {validity.clearance:g} {validity.model.units}"
    )
    for batch in BATCHES:
        rate = edges_per_second(validity, q0, q1, batch, args.seconds, args.repeat)
        print(f"batch {batch:4d}: {rate:10.0f} edges/s ({1e6 / rate:8.1f} us per edge)")


if __name__ == "__main__":
    main()
