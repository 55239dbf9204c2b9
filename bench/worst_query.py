"""Benchmark (not a test): time and memory of the worst queries, each in a fresh process.

    python bench/worst_query.py [--long] [--only NAME]

Each query of the degenerate class (``tests/hostile_queries.py``: the outward motion at safety
gaps equal to fixed gaps of the model, options at their bounds, combined) and a few more found
to be the slowest (the report's exact request; the same at and near the columns' gap of the
thin arms alone, ``tests/thin_arms.py``, refused at it before any candidate) runs through
the service's handler (``twinarm.service.handler.Handler``, in process, the real planner) in a
child process of its own: the child plans the sample request once (imports, caches), reads its
resident set size (idle), resets the peak (``/proc/self/clear_refs``), answers the query and
prints its code, wall time and peak resident set size over idle. ``--long`` adds the queries
whose time is their own ``budget`` (60 s). One run; figures vary with the machine, so print,
never assert.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

TESTS = Path(__file__).resolve().parents[1] / "tests"
MB = 1_000_000
CHILD_TIMEOUT_S = 300.0

THIN_COLUMNS = 0.58
"""m: the columns' surface gap on the thin arms alone (``tests/thin_arms.py``), their least."""
THIN_NEAR = THIN_COLUMNS - 1e-4
"""m: just below it."""
THIN_NEAREST = THIN_COLUMNS - 1e-7
"""m: nearer still: within the margin the check between samples can resolve on the sample
motion (``planner/_fixed_gaps.py``: below 0.579998014 m), refused before any candidate."""
THIN_WINDOW = THIN_COLUMNS - 1e-5
"""m: between that margin and the one the straight line's check resolves (below 0.579988466 m):
another motion could be verified, but the straight line's check runs out of work at the upper
arms' fixed gap, after which ``auto`` runs no fallback (``planner/_fixed_gaps.py``)."""
SLOWEST = {"velocity_scale": 1e-3, "acceleration_scale": 1e-3}
MOST_SAMPLES = {**SLOWEST, "sample_period": 0.006}
"""38 280 samples of the sample motion, near the most allowed (40 000)."""

EXTRA = {
    "reported-24-gb": (
        "default",
        "sample",
        {
            "safety_distance": 0.7,
            "strategy": "direct",
            "velocity_scale": 0.01,
            "acceleration_scale": 0.01,
        },
    ),
    "thin-reported": (
        "thin",
        "sample",
        {
            "safety_distance": THIN_COLUMNS,
            "strategy": "direct",
            "velocity_scale": 0.01,
            "acceleration_scale": 0.01,
        },
    ),
    "thin-columns-direct": (
        "thin",
        "sample",
        {"safety_distance": THIN_COLUMNS, "strategy": "direct"},
    ),
    "thin-columns-paper": (
        "thin",
        "sample",
        {"safety_distance": THIN_COLUMNS, "strategy": "paper"},
    ),
    "thin-columns-coordinated": (
        "thin",
        "sample",
        {"safety_distance": THIN_COLUMNS, "strategy": "coordinated"},
    ),
    "thin-columns-auto": ("thin", "sample", {"safety_distance": THIN_COLUMNS}),
    "thin-columns-auto-slowest": ("thin", "sample", {"safety_distance": THIN_COLUMNS, **SLOWEST}),
    "thin-columns-fallback-stopped": (
        "thin",
        "sample",
        {"safety_distance": THIN_COLUMNS, "strategy": "fallback", "budget": 60.0, "timeout": 0.5},
    ),
    "thin-near-columns-paper": (
        "thin",
        "sample",
        {"safety_distance": THIN_NEAR, "strategy": "paper"},
    ),
    "thin-near-columns-coordinated": (
        "thin",
        "sample",
        {"safety_distance": THIN_NEAR, "strategy": "coordinated"},
    ),
    "thin-near-columns-auto": ("thin", "sample", {"safety_distance": THIN_NEAR}),
    "thin-near-columns-direct": (
        "thin",
        "sample",
        {"safety_distance": THIN_NEAR, "strategy": "direct"},
    ),
    "thin-near-columns-fallback": (
        "thin",
        "sample",
        {"safety_distance": THIN_NEAR, "strategy": "fallback"},
    ),
    "thin-nearest-columns-auto": ("thin", "sample", {"safety_distance": THIN_NEAREST}),
    "thin-nearest-columns-fallback": (
        "thin",
        "sample",
        {"safety_distance": THIN_NEAREST, "strategy": "fallback"},
    ),
    "thin-window-columns-auto": ("thin", "sample", {"safety_distance": THIN_WINDOW}),
    "thin-window-columns-coordinated": (
        "thin",
        "sample",
        {"safety_distance": THIN_WINDOW, "strategy": "coordinated"},
    ),
    "thin-near-columns-paper-slowest": (
        "thin",
        "sample",
        {"safety_distance": THIN_NEAR, "strategy": "paper", **SLOWEST},
    ),
    "most-samples-direct": ("default", "sample", {"strategy": "direct", **MOST_SAMPLES}),
    "most-samples-auto": ("default", "sample", MOST_SAMPLES),
    "thin-most-samples-auto-near-columns": (
        "thin",
        "sample",
        {"safety_distance": THIN_NEAR, **MOST_SAMPLES},
    ),
}
"""Queries found slow by trying every strategy at degenerate options (name: model, motion,
options). In the collision world a safety gap at the default model's fixed gaps is refused at
the ends; on the thin arms alone, whose least gap is their columns', at the columns' gap
(``WORK_LIMIT`` before any candidate, ``planner/_fixed_gaps.py``) and just below it."""
LONG = {
    "thin-columns-fallback-largest-budget": (
        "thin",
        "sample",
        {"safety_distance": THIN_COLUMNS, "strategy": "fallback", "budget": 60.0},
    ),
}
"""Queries that search for their whole budget (name: model, motion, options)."""

CHILD = r"""
import json, sys, time
sys.path.insert(0, sys.argv[1])
from hostile_queries import degenerate_request, request
from thin_arms import arms_alone
from twinarm.planner import preset
from twinarm.schemas._codec import MSGPACK, codec, encode
from twinarm.service.handler import Handler

def status(key):
    for line in open("/proc/self/status"):
        if line.startswith(key):
            return int(line.split()[1]) * 1024
    raise RuntimeError(key)

model, motion, options = sys.argv[2], sys.argv[3], json.loads(sys.argv[4])
handler = Handler(arms_alone() if model == "thin" else preset())
assert handler.plan(encode(request(), MSGPACK), MSGPACK).ok
idle = status("VmRSS:")
with open("/proc/self/clear_refs", "w") as refs:
    refs.write("5")  # reset the peak resident set size to the current one
make = degenerate_request if motion == "outward" else request
payload = encode(make(id="q", options=options), MSGPACK)
tick = time.perf_counter()
outcome = handler.plan(payload, MSGPACK)
wall = time.perf_counter() - tick
peak = status("VmHWM:")
code = None if outcome.ok else codec(MSGPACK).decode_untyped(outcome.payload)["code"]
print(json.dumps({"code": code, "wall": wall, "idle": idle, "peak": peak}))
"""


def measure(model: str, motion: str, options: dict[str, object]) -> dict[str, object]:
    """The child's figures for one query: ``model`` "default" (dual-iiwa14) or "thin" (its
    thin arms alone), ``motion`` "sample" or "outward" (the degenerate class's), ``options``."""
    done = subprocess.run(
        [sys.executable, "-c", CHILD, str(TESTS), model, motion, json.dumps(options)],
        capture_output=True,
        text=True,
        timeout=CHILD_TIMEOUT_S,
        check=True,
    )
    return json.loads(done.stdout.splitlines()[-1])


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--long", action="store_true", help="add the 60 s budget queries")
    parser.add_argument("--only", help="run only the query of this name")
    args = parser.parse_args()
    sys.path.insert(0, str(TESTS))
    from hostile_queries import DEGENERATE

    degenerate = {q.name: ("default", "outward", q.options) for q in DEGENERATE}
    queries = degenerate | EXTRA | (LONG if args.long else {})
    if args.only:
        queries = {args.only: queries[args.only]}
    print(f"{'query':45s} {'answer':24s} {'wall s':>8s} {'peak over idle MB':>18s}")
    worst_wall, worst_peak = ("", 0.0), ("", 0.0)
    for name, (model, motion, options) in queries.items():
        figures = measure(model, motion, options)
        over = (figures["peak"] - figures["idle"]) / MB
        answer = figures["code"] or "plan"
        print(f"{name:45s} {answer:24s} {figures['wall']:8.3f} {over:18.1f}", flush=True)
        worst_wall = max(worst_wall, (name, figures["wall"]), key=lambda x: x[1])
        worst_peak = max(worst_peak, (name, over), key=lambda x: x[1])
    print(f"slowest: {worst_wall[0]} {worst_wall[1]:.3f} s")
    print(f"largest peak over idle: {worst_peak[0]} {worst_peak[1]:.1f} MB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
