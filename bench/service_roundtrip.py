"""Benchmark (not a test): round trip and throughput of plan queries through the service.

    python bench/service_roundtrip.py [--count 1000] [--clients 4] [--query plan]

Starts ``twinarm serve`` in a subprocess on a free loopback port, once with the MCAP log on and
once off, and for JSON and MessagePack measures from a client process:

- the round trip of one query at a time (median and p99, ms) and its throughput (queries/s);
- the throughput with ``--clients`` client processes querying at once.

``--query model`` or ``--query invalid`` measures the model query or a refused plan request
(no planning) instead. One run; figures vary on a shared machine, so print, never assert.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

START = [0.0, 0.4, 0.0, -1.6, 0.0, 1.0, 0.0, 0.0, 0.4, 0.0, -1.6, 0.0, 1.0, 0.0]
GOAL = [0.2, 0.7, 0.0, -1.3, 0.0, 0.9, 0.0, -0.2, 0.7, 0.0, -1.3, 0.0, 0.9, 0.0]
"""A plannable motion of the default model (dual-iiwa14), rad."""
WARMUP = 50
"""Queries sent before timing starts."""
STARTUP_TIMEOUT_S = 20.0


def free_endpoint() -> str:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return f"tcp/127.0.0.1:{probe.getsockname()[1]}"


def payload(query: str, encoding: str) -> tuple[str, bytes]:
    """The key suffix and payload of one query of kind ``query``."""
    from twinarm.schemas.codec import encode

    if query == "model":
        return "model", b""
    request = {"start": START, "goal": GOAL if query == "plan" else GOAL[:3]}
    return "plan", encode(request, encoding)


def client_run(
    endpoint: str, query: str, encoding: str, count: int, results: Any = None, barrier: Any = None
) -> list[float]:
    """Send ``WARMUP + count`` queries one at a time; returns the ``count`` round trips, s.

    With ``barrier``, waits there after the warm-up, and puts ``(began, ended, count)``
    (``time.monotonic``, shared by the processes of this machine) into ``results``.
    """
    from twinarm.clients import PlannerClient

    kind, data = payload(query, encoding)
    times = []
    with PlannerClient(connect=[endpoint], timeout=10, encoding=encoding) as client:
        for index in range(WARMUP + count):
            if index == WARMUP and barrier is not None:
                barrier.wait(timeout=120)
                began_all = time.monotonic()
            began = time.perf_counter()
            raw = client.request(kind, data)
            took = time.perf_counter() - began
            if raw.ok != (query != "invalid"):
                raise SystemExit(f"unexpected answer: {raw.payload[:300]!r}")
            if index >= WARMUP:
                times.append(took)
    if results is not None:
        results.put((began_all, time.monotonic(), len(times)))
    return times


def parallel_throughput(
    endpoint: str, query: str, encoding: str, clients: int, count: int
) -> float:
    """Queries per second with ``clients`` client processes querying at once (wall clock)."""
    context = multiprocessing.get_context("spawn")  # never fork a process holding Zenoh
    results = context.Queue()
    barrier = context.Barrier(clients)
    workers = [
        context.Process(
            target=client_run, args=(endpoint, query, encoding, count, results, barrier)
        )
        for _ in range(clients)
    ]
    for worker in workers:
        worker.start()
    spans = [results.get(timeout=300) for _ in workers]
    for worker in workers:
        worker.join(timeout=30)
    began = min(span[0] for span in spans)
    ended = max(span[1] for span in spans)
    return sum(span[2] for span in spans) / (ended - began)


def start_service(endpoint: str, log: bool, folder: Path) -> subprocess.Popen:
    args = [
        sys.executable,
        "-m",
        "twinarm.cli.main",
        "serve",
        "--listen",
        endpoint,
        "--log-dir",
        str(folder),
    ] + ([] if log else ["--no-log"])
    process = subprocess.Popen(
        args,
        stdin=subprocess.DEVNULL,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
    )
    deadline = time.monotonic() + STARTUP_TIMEOUT_S
    assert process.stderr is not None
    while time.monotonic() < deadline:
        line = process.stderr.readline()
        if b" serving model " in line:
            return process
        if not line:
            break
    process.kill()
    raise SystemExit(f"the service did not start: {process.stderr.read().decode()}")


def quantile(values: list[float], q: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(q * len(ordered)))]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=1000, help="timed queries per client")
    parser.add_argument("--clients", type=int, default=4, help="concurrent client processes")
    parser.add_argument("--query", choices=["plan", "model", "invalid"], default="plan")
    args = parser.parse_args()
    from twinarm.schemas.codec import JSON, MSGPACK

    rows = []
    for log in (True, False):
        with tempfile.TemporaryDirectory() as folder:
            endpoint = free_endpoint()
            service = start_service(endpoint, log, Path(folder))
            try:
                for encoding in (MSGPACK, JSON):
                    times = client_run(endpoint, args.query, encoding, args.count)
                    parallel = parallel_throughput(
                        endpoint, args.query, encoding, args.clients, args.count // 2
                    )
                    rows.append(
                        {
                            "log": log,
                            "encoding": encoding.split("/")[1],
                            "median_ms": statistics.median(times) * 1e3,
                            "p99_ms": quantile(times, 0.99) * 1e3,
                            "one_client_per_s": len(times) / sum(times),
                            f"{args.clients}_clients_per_s": parallel,
                        }
                    )
            finally:
                service.terminate()
                service.wait(timeout=10)
    print(
        f"twinarm service round trip, query={args.query}, {args.count} timed queries per "
        f"client after {WARMUP} warm-up, TCP loopback, service in its own process; "
        f"{os.cpu_count()} cores"
    )
    print(
        f"{'log':<4} {'encoding':<8} {'median ms':>9} {'p99 ms':>8} {'1 client/s':>11} "
        f"{f'{args.clients} clients/s':>12}"
    )
    for row in rows:
        print(
            f"{'on' if row['log'] else 'off':<4} {row['encoding']:<8} {row['median_ms']:>9.3f} "
            f"{row['p99_ms']:>8.3f} {row['one_client_per_s']:>11.0f} "
            f"{row[f'{args.clients}_clients_per_s']:>12.0f}"
        )
    print(json.dumps(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
