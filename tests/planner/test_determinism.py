"""The same request gives bit-identical plans in separate Python processes (result.py's promise:
everything but Timing is a deterministic function of model, start, goal and options)."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
from sample_requests import SAMPLE_GOAL, SAMPLE_START

TIMEOUT_S = 60.0
"""s: one child process planning two requests."""

CHILD = r"""
import dataclasses, hashlib, json, sys
import numpy as np
from twinarm.planner import PlanOptions, plan, preset

def fingerprint(model_name, start, goal, strategy):
    options = PlanOptions(strategy=strategy, budget=60.0)
    result = plan(preset(model_name), np.array(start), np.array(goal), options)
    t = result.trajectory
    arrays = {name: hashlib.sha256(np.ascontiguousarray(getattr(t, name), dtype="<f8").tobytes())
              .hexdigest() for name in ("time_from_start", "positions", "velocities",
                                       "accelerations")}
    report = dataclasses.asdict(result.report)
    report.pop("timing")
    return {"arrays": arrays, "shape": list(t.positions.shape), "report": repr(report)}

requests = json.loads(sys.argv[1])
print(json.dumps([fingerprint(*r) for r in requests]))
"""


def requests() -> list[tuple[str, list[float], list[float], str]]:
    """The sample request and a perturbed one by ``auto``, and the sample request by every
    candidate that plans it (the fallback's search is seeded from the request)."""
    rng = np.random.default_rng(0)
    start = (np.array(SAMPLE_START) + rng.uniform(-0.3, 0.3, 14)).tolist()
    goal = (np.array(SAMPLE_GOAL) + rng.uniform(-0.3, 0.3, 14)).tolist()
    return [
        ("dual-iiwa14", SAMPLE_START, SAMPLE_GOAL, "auto"),
        ("dual-iiwa14", start, goal, "auto"),
    ] + [
        ("dual-iiwa14", SAMPLE_START, SAMPLE_GOAL, strategy)
        for strategy in ("paper", "paper_strategy", "fallback")
    ]


def run_child() -> list[dict[str, object]]:
    result = subprocess.run(
        [sys.executable, "-c", CHILD, json.dumps(requests())],
        capture_output=True,
        text=True,
        timeout=TIMEOUT_S,
        check=False,
    )
    assert result.returncode == 0, result.stderr[-2000:]
    return json.loads(result.stdout)


def test_two_processes_give_bit_identical_plans() -> None:
    first, second = run_child(), run_child()
    assert len(first) == len(requests())
    assert first == second
    for fingerprint in first:
        assert fingerprint["shape"][0] > 1  # a real motion, not an empty one


def test_different_requests_give_different_fingerprints() -> None:
    """The fingerprint can tell plans apart (so the equality above means something). The paper
    candidate is left out: on the sample request its path shortens to the straight joint line,
    which is also the fallback's path, timed alike."""
    a, b, paper, paper_strategy, fallback = run_child()
    assert a["arrays"] != b["arrays"]
    assert a["report"] != b["report"]
    assert paper["report"] != fallback["report"]
    fingerprints = [a, paper_strategy, fallback]
    assert len({json.dumps(f["arrays"], sort_keys=True) for f in fingerprints}) == len(fingerprints)
