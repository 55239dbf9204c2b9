"""Benchmark (not a test): how long a cheap plan waits while slow plans keep the service busy.

    python bench/fairness.py [--fifo] [--reference CHECKOUT] [--seconds 40] [--slow-clients 8]
        [--workers N]

Starts ``twinarm serve`` on a free loopback port (log on, default planner processes unless
``--workers``), then ``--slow-clients`` clients in a process of their own, each asking, one at a
time, for a crossing that takes about 0.8 s to plan (:data:`CROSSING_START`, ``auto``: every
candidate up to the fallback), saying with ``options.timeout`` that they wait 300 s (not to the
reference service, which does not know the option). After :data:`LOAD_WARMUP_S` the bench
itself sends the README's sample plan (``auto``, which returns ``direct``) every
:data:`CHEAP_PERIOD_S` for ``--seconds``, each from a thread of its own (a query does not wait
for the one before), and prints the cheap plans' round trip (median, p99, max) and the slow
plans served.

``--fifo`` first runs the same load against this service with no express lane
(``--express-ms 0``: first in, first out), then with it. ``--reference CHECKOUT`` first runs the
same load against the service of another checkout of the project (e.g. the code before a change;
its folders are put on the service's ``PYTHONPATH`` in place of this checkout's), then against
this one: before and after in one run. MessagePack throughout. One run; figures vary on a shared
machine: print, never assert.
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import signal
import socket
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from collections import Counter
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

SAMPLE_START = [0.0, 0.4, 0.0, -1.6, 0.0, 1.0, 0.0, 0.0, 0.4, 0.0, -1.6, 0.0, 1.0, 0.0]
SAMPLE_GOAL = [0.2, 0.7, 0.0, -1.3, 0.0, 0.9, 0.0, -0.2, 0.7, 0.0, -1.3, 0.0, 0.9, 0.0]
"""The README's first plan (dual-iiwa14), rad: ``direct`` verifies, ~1 ms of planning."""
CROSSING_START = [
    -0.6405215895184273, 0.4632012754047895, 0.3245407963835527, -1.6804241788701284,
    0.23862371409115257, -0.7142910641139091, 0.04904559345029175, 0.36954637343164226,
    0.8339631744991864, 0.06194534674262503, -1.7811311015506708, -0.18261383350021207,
    -0.6419557475552005, -0.19717298719415,
]  # fmt: skip
CROSSING_GOAL = [
    -1.304177388452396, 1.4481589189467685, 0.7030683051450285, -0.8433374298816364,
    -1.0350311091948674, -0.33845831684186234, -0.017709874597089392, 1.197946379113512,
    0.296199523706956, 0.027064768366646803, -1.412476195349634, 1.9313626865039037,
    -0.8806159644103471, -0.1521482214618073,
]  # fmt: skip
"""Scenario ``dual-iiwa14-crossing-s0-0013`` of ``twinarm.evaluation.scenarios`` (seed 0), the
slowest of the default suite's 40 crossings in the collision world: the wrists' straight lines
cross, ``direct``, ``coordinated`` and ``paper`` are refused and the fallback plans it, about
0.8 s on one free core. (The crossing of contract version 1 this bench used before is in
collision in the collision world.)"""
CHEAP_PERIOD_S = 0.1
"""Interval (s) between two cheap plan queries."""
LOAD_WARMUP_S = 4.0
"""Time (s) the slow clients run before the first cheap query (their queue has built up)."""
STARTUP_TIMEOUT_S = 60.0
"""Longest wait (s) for a service (and its planner processes) to come up."""
SLOW_TIMEOUT_S = 300.0
"""Reply timeout of the slow clients, s (first in, first out, their queries wait long)."""
CHEAP_TIMEOUT_S = 120.0
"""Reply timeout of the cheap queries, s."""
STOP_TIMEOUT_S = 120.0
"""Longest wait (s) for a service to finish its queries and exit after SIGTERM."""
MSGPACK = "application/msgpack"
PACKAGES = ("planner", "schemas", "log", "service", "clients", "cli", "evaluation")
"""The project's top folders, each the package ``twinarm.<name>`` (pyproject.toml)."""


def free_endpoint() -> str:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return f"tcp/127.0.0.1:{probe.getsockname()[1]}"


def plan_payload(start: list[float], goal: list[float], timeout: float | None = None) -> bytes:
    """A MessagePack plan request; ``timeout``: its ``options.timeout`` (the caller's wait, s),
    left out when the reference service does not know the option."""
    from twinarm.schemas._codec import encode

    options = {} if timeout is None else {"options": {"timeout": timeout}}
    return encode({"start": start, "goal": goal, **options}, MSGPACK)


def error_code(payload: bytes, encoding: str) -> str:
    """The code of an error reply."""
    from twinarm.schemas._codec import codec

    return str(codec(encoding).decode_untyped(payload).get("code"))


def reference_path(checkout: Path, folder: Path) -> str:
    """A ``PYTHONPATH`` entry under ``folder`` whose ``twinarm.<name>`` packages are the
    folders of ``checkout``."""
    root = folder / "reference-src"
    (root / "twinarm").mkdir(parents=True)
    for name in PACKAGES:
        (root / "twinarm" / name).symlink_to(checkout.resolve() / name)
    return str(root)


def start_service(
    endpoint: str,
    folder: Path,
    workers: int | None,
    path: str | None,
    extra: tuple[str, ...] = (),
) -> Any:
    """``twinarm serve`` on ``endpoint`` with ``extra`` flags and ``path`` first on its
    ``PYTHONPATH``; its stderr goes to ``folder / "stderr.txt"``."""
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    if path is not None:
        env["PYTHONPATH"] = os.pathsep.join([path, env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    args = [sys.executable, "-m", "twinarm.cli.main", "serve", "--listen", endpoint]
    args += ["--log-dir", str(folder / "logs"), *extra]
    if workers is not None:
        args += ["--workers", str(workers)]
    folder.mkdir(parents=True, exist_ok=True)
    stderr = folder / "stderr.txt"
    with open(stderr, "wb") as err:
        process = subprocess.Popen(args, stdin=subprocess.DEVNULL, stderr=err, env=env)
    deadline = time.monotonic() + STARTUP_TIMEOUT_S
    while b" serving model " not in stderr.read_bytes():
        if time.monotonic() > deadline or process.poll() is not None:
            process.kill()
            raise SystemExit(f"the service did not start: {stderr.read_text()}")
        time.sleep(0.05)
    return process


def slow_load(
    endpoint: str, clients: int, seconds: float, timeout: float | None, results: Any
) -> None:
    """``clients`` threads asking for the crossing (``options.timeout`` ``timeout``) one at a
    time for ``seconds``; puts their round trips (s) and error codes into ``results``."""
    from twinarm.clients import PlannerClient

    data = plan_payload(CROSSING_START, CROSSING_GOAL, timeout)
    times: list[float] = []
    refused: list[str] = []
    ends = time.monotonic() + seconds
    with PlannerClient(connect=[endpoint], timeout=SLOW_TIMEOUT_S) as client:

        def run() -> None:
            while time.monotonic() < ends:
                began = time.monotonic()
                raw = client.request("plan", data, MSGPACK)
                if raw.ok:
                    times.append(time.monotonic() - began)
                else:
                    refused.append(error_code(raw.payload, raw.encoding))

        threads = [threading.Thread(target=run) for _ in range(clients)]
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join()
    results.put((times, dict(Counter(refused))))


def cheap_queries(endpoint: str, seconds: float) -> tuple[list[float], dict[str, int]]:
    """Send the sample plan every :data:`CHEAP_PERIOD_S` for ``seconds``, each from a thread of
    its own; returns the round trips (s) of the replies and the count of each error code."""
    from twinarm.clients import PlannerClient

    data = plan_payload(SAMPLE_START, SAMPLE_GOAL)
    times: list[float] = []
    errors: list[str] = []
    with PlannerClient(connect=[endpoint], timeout=CHEAP_TIMEOUT_S) as client:

        def ask() -> None:
            began = time.perf_counter()
            raw = client.request("plan", data, MSGPACK)
            took = time.perf_counter() - began
            if raw.ok:
                times.append(took)
            else:
                errors.append(error_code(raw.payload, raw.encoding))

        client.request("plan", data, MSGPACK)  # the session and the instance are up
        count = int(seconds / CHEAP_PERIOD_S)
        with ThreadPoolExecutor(max_workers=256) as pool:
            began = time.monotonic()
            for index in range(count):
                time.sleep(max(began + index * CHEAP_PERIOD_S - time.monotonic(), 0.0))
                pool.submit(ask)
    return times, dict(Counter(errors))


def run(
    label: str,
    args: argparse.Namespace,
    path: str | None,
    folder: Path,
    extra: tuple[str, ...] = (),
) -> dict[str, Any]:
    endpoint = free_endpoint()
    service = start_service(endpoint, folder / label, args.workers, path, extra)
    context = multiprocessing.get_context("spawn")  # never fork a process holding Zenoh
    results = context.Queue()
    load = context.Process(
        target=slow_load,
        args=(
            endpoint,
            args.slow_clients,
            LOAD_WARMUP_S + args.seconds,
            None if path is not None else SLOW_TIMEOUT_S,
            results,
        ),
    )
    try:
        load.start()
        time.sleep(LOAD_WARMUP_S)
        cheap, cheap_errors = cheap_queries(endpoint, args.seconds)
        slow, slow_errors = results.get(timeout=SLOW_TIMEOUT_S + STOP_TIMEOUT_S)
        load.join(timeout=30)
    finally:
        service.send_signal(signal.SIGTERM)
        service.wait(timeout=STOP_TIMEOUT_S)
    return {
        "label": label,
        "cheap": sorted(cheap),
        "cheap_errors": cheap_errors,
        "slow": sorted(slow),
        "slow_errors": slow_errors,
    }


def quantile(values: list[float], share: float) -> float:
    """The ``share`` quantile of sorted ``values`` (nearest rank)."""
    return values[min(int(share * len(values)), len(values) - 1)] if values else float("nan")


def show(result: dict[str, Any]) -> None:
    cheap, slow = result["cheap"], result["slow"]
    print(
        f"{result['label']:<7} cheap plans: {len(cheap):4d} replies, "
        f"median {statistics.median(cheap) * 1000:9.1f} ms, "
        f"p99 {quantile(cheap, 0.99) * 1000:9.1f} ms, max {cheap[-1] * 1000:9.1f} ms, "
        f"errors {result['cheap_errors']} | slow plans: {len(slow)} served, median "
        f"{statistics.median(slow) if slow else float('nan'):.2f} s, "
        f"errors {result['slow_errors']}",
        flush=True,
    )


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--reference", type=Path, help="a checkout to measure first (before)")
    parser.add_argument("--seconds", type=float, default=40.0, help="cheap queries for, s")
    parser.add_argument("--slow-clients", type=int, default=8, help="clients of slow plans")
    parser.add_argument("--workers", type=int, help="planner processes (default: the service's)")
    parser.add_argument(
        "--fifo", action="store_true", help="first with no express lane (first in, first out)"
    )
    args = parser.parse_args()
    print(
        f"{args.slow_clients} clients planning the crossing, the sample plan every "
        f"{CHEAP_PERIOD_S * 1000:g} ms for {args.seconds:g} s, {os.cpu_count()} cores",
        flush=True,
    )
    with tempfile.TemporaryDirectory() as name:
        folder = Path(name)
        if args.reference is not None:
            show(run("before", args, reference_path(args.reference, folder), folder))
        if args.fifo:
            show(run("fifo", args, None, folder, ("--express-ms", "0")))
        show(run("after" if args.reference is not None else "now", args, None, folder))
    return 0


if __name__ == "__main__":
    sys.exit(main())
