"""Write ``golden.mcap`` beside this file: a small real service log that the suite replays.

    python tests/cli/golden/make_golden.py

Runs the service in-process on a free loopback port with the default model, sends a fixed set
of plan requests (JSON and MessagePack, with and without options) and bad ones, and a model
query, then keeps the log. Regenerate it when the planner's output changes on purpose, and
say why in the commit.
"""

from __future__ import annotations

import math
import shutil
import socket
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent.parent))  # tests/, for sample_requests

from sample_requests import SAMPLE_GOAL, SAMPLE_START  # noqa: E402
from twinarm.clients import PlannerClient  # noqa: E402
from twinarm.schemas._codec import JSON, MSGPACK, encode  # noqa: E402
from twinarm.service._server import PlanningService  # noqa: E402
from twinarm.service.config import ServiceConfig  # noqa: E402

COARSE = {"sample_period": 0.1}
"""Samples every 0.1 s keep the log small (a default 0.01 s plan is ~200 KB of JSON)."""

REQUESTS: list[tuple[str, dict]] = [
    (JSON, {"id": "json", "start": SAMPLE_START, "goal": SAMPLE_GOAL, "options": COARSE}),
    (MSGPACK, {"id": "msgpack", "start": SAMPLE_START, "goal": SAMPLE_GOAL, "options": COARSE}),
    (
        JSON,
        {
            "id": "slow",
            "start": SAMPLE_START,
            "goal": SAMPLE_GOAL,
            "options": {"velocity_scale": 0.5, "acceleration_scale": 0.25, "sample_period": 0.2},
        },
    ),
    (
        MSGPACK,
        {
            "id": "back",
            "start": SAMPLE_GOAL,
            "goal": SAMPLE_START,
            "options": {"safety_distance": 0.05, **COARSE},
        },
    ),
    (
        JSON,
        {
            "id": "in-collision",
            "start": SAMPLE_START,
            "goal": SAMPLE_GOAL,
            "options": {"safety_distance": 0.2},
        },
    ),
    (JSON, {"id": "short-start", "start": SAMPLE_START[:7], "goal": SAMPLE_GOAL}),
    (MSGPACK, {"id": "nan", "start": [math.nan] * 14, "goal": SAMPLE_GOAL}),
    (JSON, {"id": "out-of-limits", "start": SAMPLE_START, "goal": [3.1] * 14}),
    (
        JSON,
        {
            "id": "paper",
            "start": SAMPLE_START,
            "goal": SAMPLE_GOAL,
            "options": {"strategy": "paper", **COARSE},
        },
    ),
    (
        MSGPACK,
        {
            "id": "fallback",
            "start": SAMPLE_START,
            "goal": SAMPLE_GOAL,
            "options": {"strategy": "fallback", "budget": 5.0, **COARSE},
        },
    ),
    (
        JSON,
        {
            "id": "bad-strategy",
            "start": SAMPLE_START,
            "goal": SAMPLE_GOAL,
            "options": {"strategy": "teleport"},
        },
    ),
]


def free_endpoint() -> str:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return f"tcp/127.0.0.1:{probe.getsockname()[1]}"


def main() -> int:
    endpoint = free_endpoint()
    with tempfile.TemporaryDirectory() as folder:
        config = ServiceConfig(listen=(endpoint,), log_dir=Path(folder))
        with (
            PlanningService(config) as service,
            PlannerClient(connect=[endpoint], timeout=10) as client,
        ):
            for encoding, request in REQUESTS:
                raw = client.request("plan", encode(request, encoding), encoding)
                print(f"{request['id']:<16} {'reply' if raw.ok else 'error'}")
            client.request("model", b"", JSON)
        (path,) = service.log_paths
        shutil.copyfile(path, HERE / "golden.mcap")
    print(f"wrote {HERE / 'golden.mcap'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
