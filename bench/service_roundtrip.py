"""Benchmark (not a test): round trip and throughput of plan queries through the service.

    python bench/service_roundtrip.py [--count 2000] [--strategy direct] [--query plan]
        [--clients 1,4,8] [--instances 1,2] [--workers N]

In one run, on free loopback ports, with ``twinarm serve`` in processes of its own and the
clients in processes of their own (MessagePack, the MCAP log on):

1. round trip, one query at a time, of a plan (median, p99, ms) against a bare Zenoh echo: a
   queryable in a process of its own that replies with the same reply bytes, asked by a bare
   session. Their ratio is what the service adds to Zenoh's own round trip; the planner's
   own time in this process is printed beside them.
2. throughput (queries/s, wall clock) with 1, 4 and 8 client processes querying at once, with
   one instance and with two (the second a peer of the first; the clients connect to the first
   and the SDK spreads their queries over both). ``--workers`` planner processes per instance
   (default: the cores shared among the instances).

``--query invalid`` measures a refused plan request (no planning: the service's own share),
``--query model`` the model query. One run; figures vary on a shared machine: print, never
assert.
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
STARTUP_TIMEOUT_S = 60.0
"""Longest wait (s) for a service (and its planner processes) to come up."""
SEEN_TIMEOUT_S = 10.0
"""Longest wait (s) for a client to see every instance's liveliness token."""
CLIENT_TIMEOUT_S = 30.0
"""Reply timeout of the bench's clients, s."""
MSGPACK = "application/msgpack"

ECHO_SERVER = """
import sys, time, zenoh
from pathlib import Path
reply = Path(sys.argv[2]).read_bytes()
config = zenoh.Config()
config.insert_json5("mode", '"peer"')
config.insert_json5("listen/endpoints", '["' + sys.argv[1] + '"]')
config.insert_json5("scouting/multicast/enabled", "false")
encoding = zenoh.Encoding("application/msgpack")
with zenoh.open(config) as session:
    def echo(query):
        with query:
            query.reply(query.key_expr, reply, encoding=encoding)
    queryable = session.declare_queryable("echo", echo, complete=True)
    print("ready", flush=True)
    sys.stdin.read()
"""
"""A bare Zenoh queryable replying with the bytes of a file (``argv``: endpoint, file)."""


def free_endpoint() -> str:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return f"tcp/127.0.0.1:{probe.getsockname()[1]}"


def payload(query: str, strategy: str | None) -> tuple[str, bytes]:
    """The key suffix and MessagePack payload of one query of kind ``query``."""
    from twinarm.schemas._codec import encode

    if query == "model":
        return "model", b""
    request: dict[str, Any] = {"start": START, "goal": GOAL if query == "plan" else GOAL[:3]}
    if strategy is not None:
        request["options"] = {"strategy": strategy}
    return "plan", encode(request, MSGPACK)


def client_run(
    endpoint: str,
    query: str,
    strategy: str | None,
    count: int,
    instances: int = 1,
    results: Any = None,
    barrier: Any = None,
) -> list[float]:
    """Send ``WARMUP + count`` queries one at a time; returns the ``count`` round trips, s.

    Waits until the client sees ``instances`` instances. With ``barrier``, waits there after
    the warm-up and puts ``(began, ended, count)`` (``time.monotonic``, shared by the
    processes of this machine) into ``results``.
    """
    from twinarm.clients import PlannerClient

    kind, data = payload(query, strategy)
    times = []
    with PlannerClient(connect=[endpoint], timeout=CLIENT_TIMEOUT_S, encoding=MSGPACK) as client:
        deadline = time.monotonic() + SEEN_TIMEOUT_S
        while len(client.instances) < instances and time.monotonic() < deadline:
            time.sleep(0.01)
        if len(client.instances) < instances:
            raise SystemExit(f"the client sees {client.instances}, not {instances} instances")
        began_all = time.monotonic()
        for index in range(WARMUP + count):
            if index == WARMUP and barrier is not None:
                barrier.wait(timeout=300)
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
    endpoint: str, query: str, strategy: str | None, clients: int, count: int, instances: int
) -> float:
    """Queries per second with ``clients`` client processes querying at once (wall clock)."""
    context = multiprocessing.get_context("spawn")  # never fork a process holding Zenoh
    results = context.Queue()
    barrier = context.Barrier(clients)
    workers = [
        context.Process(
            target=client_run,
            args=(endpoint, query, strategy, count, instances, results, barrier),
        )
        for _ in range(clients)
    ]
    for worker in workers:
        worker.start()
    spans = [results.get(timeout=600) for _ in workers]
    for worker in workers:
        worker.join(timeout=30)
    began = min(span[0] for span in spans)
    ended = max(span[1] for span in spans)
    return sum(span[2] for span in spans) / (ended - began)


def echo_run(endpoint: str, count: int) -> tuple[list[float], int]:
    """Round trips (s) of ``count`` bare gets of the echo; and the reply's size, bytes."""
    import zenoh

    config = zenoh.Config()
    config.insert_json5("mode", '"client"')
    config.insert_json5("connect/endpoints", json.dumps([endpoint]))
    config.insert_json5("scouting/multicast/enabled", "false")
    times, size = [], 0
    with zenoh.open(config) as session:
        for index in range(WARMUP + count):
            began = time.perf_counter()
            (reply,) = list(session.get("echo", timeout=CLIENT_TIMEOUT_S))
            size = len(reply.ok.payload.to_bytes())
            if index >= WARMUP:
                times.append(time.perf_counter() - began)
    return times, size


def start_process(args: list[str], ready: bytes, stream: str = "stderr") -> subprocess.Popen:
    """Start ``args``; return once a line of ``stream`` holds ``ready``."""
    process = subprocess.Popen(
        args,
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE if stream == "stdout" else subprocess.DEVNULL,
        stderr=subprocess.PIPE if stream == "stderr" else None,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
    )
    out = process.stdout if stream == "stdout" else process.stderr
    assert out is not None
    deadline = time.monotonic() + STARTUP_TIMEOUT_S
    while time.monotonic() < deadline:
        line = out.readline()
        if ready in line:
            return process
        if not line:
            break
    process.kill()
    raise SystemExit(f"{args[3:5]} did not start: {out.read().decode()}")


def start_service(
    listen: str,
    folder: Path,
    workers: int | None,
    log: bool = True,
    connect: str | None = None,
    log_max_mb: float | None = None,
) -> subprocess.Popen:
    """``twinarm serve``; ``workers=None``: its default (one planner process per core)."""
    args = [sys.executable, "-m", "twinarm.cli.main", "serve", "--listen", listen]
    args += ["--log-dir", str(folder)]
    args += ["--workers", str(workers)] if workers is not None else []
    args += ["--log-max-mb", str(log_max_mb)] if log_max_mb is not None else []
    args += ([] if log else ["--no-log"]) + (["--connect", connect] if connect else [])
    return start_process(args, b" serving model ")


def stop(process: subprocess.Popen) -> None:
    process.terminate()
    process.communicate(timeout=30)


def quantile(values: list[float], q: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(q * len(ordered)))]


def planner_median_ms(query: str, strategy: str | None, count: int) -> float:
    """Median time (ms) of the service's handler answering the query in this process."""
    from twinarm.planner import preset
    from twinarm.service.handler import Handler

    handler = Handler(preset())
    kind, data = payload(query, strategy)
    times = []
    for index in range(WARMUP + count):
        began = time.perf_counter()
        if kind == "plan":
            handler.plan(data, MSGPACK)
        else:
            handler.model_document(MSGPACK)
        if index >= WARMUP:
            times.append(time.perf_counter() - began)
    return statistics.median(times) * 1e3


def round_trips(args: argparse.Namespace, folder: Path) -> dict[str, Any]:
    """Section 1: the service's round trip against a bare Zenoh echo of its reply."""
    endpoint = free_endpoint()
    service = start_service(endpoint, folder / "round-trip", args.workers)
    try:
        times = client_run(endpoint, args.query, args.strategy, args.count)
        from twinarm.clients import PlannerClient

        kind, data = payload(args.query, args.strategy)
        with PlannerClient(connect=[endpoint], timeout=CLIENT_TIMEOUT_S) as client:
            reply = client.request(kind, data).payload
    finally:
        stop(service)
    reply_file = folder / "reply.bin"
    reply_file.write_bytes(reply)
    echo_endpoint = free_endpoint()
    echo = start_process(
        [sys.executable, "-c", ECHO_SERVER, echo_endpoint, str(reply_file)], b"ready", "stdout"
    )
    try:
        echo_times, size = echo_run(echo_endpoint, args.count)
    finally:
        stop(echo)
    return {
        "service_median_ms": statistics.median(times) * 1e3,
        "service_p99_ms": quantile(times, 0.99) * 1e3,
        "echo_median_ms": statistics.median(echo_times) * 1e3,
        "echo_p99_ms": quantile(echo_times, 0.99) * 1e3,
        "ratio": statistics.median(times) / statistics.median(echo_times),
        "reply_bytes": size,
        "in_process_median_ms": planner_median_ms(args.query, args.strategy, args.count // 4),
    }


def throughputs(args: argparse.Namespace, folder: Path) -> list[dict[str, Any]]:
    """Section 2: queries/s for each count of instances and of clients."""
    rows = []
    for instances in args.instances:
        workers = args.workers or max(1, (os.cpu_count() or 1) // instances)
        first = free_endpoint()
        services = [start_service(first, folder / f"{instances}-0", workers)]
        try:
            for index in range(1, instances):
                services.append(
                    start_service(
                        free_endpoint(), folder / f"{instances}-{index}", workers, connect=first
                    )
                )
            for clients in args.clients:
                per_client = max(args.count // clients, 20)
                rate = parallel_throughput(
                    first, args.query, args.strategy, clients, per_client, instances
                )
                rows.append(
                    {"instances": instances, "workers": workers, "clients": clients, "per_s": rate}
                )
        finally:
            for service in services:
                stop(service)
    return rows


def counts(text: str) -> list[int]:
    return [int(part) for part in text.split(",") if part]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=2000, help="timed queries (per run)")
    parser.add_argument("--query", choices=["plan", "model", "invalid"], default="plan")
    parser.add_argument("--strategy", default="direct", help="options.strategy ('' for none)")
    parser.add_argument("--clients", type=counts, default=[1, 4, 8], help="e.g. 1,4,8")
    parser.add_argument("--instances", type=counts, default=[1, 2], help="e.g. 1,2")
    parser.add_argument("--workers", type=int, default=0, help="planner processes per instance")
    args = parser.parse_args()
    args.strategy = args.strategy or None
    args.workers = args.workers or None
    with tempfile.TemporaryDirectory() as temporary:
        folder = Path(temporary)
        rtt = round_trips(args, folder)
        rows = throughputs(args, folder)
    cores = os.cpu_count()
    print(
        f"twinarm service, query={args.query} strategy={args.strategy}, MessagePack, log on, "
        f"TCP loopback, {cores} cores; {args.count} timed queries after {WARMUP} warm-up"
    )
    print(
        f"round trip: service median {rtt['service_median_ms']:.3f} ms (p99 "
        f"{rtt['service_p99_ms']:.3f}); bare Zenoh echo of the same {rtt['reply_bytes']} "
        f"reply bytes median {rtt['echo_median_ms']:.3f} ms (p99 {rtt['echo_p99_ms']:.3f}); "
        f"ratio {rtt['ratio']:.2f}; the handler alone in-process {rtt['in_process_median_ms']:.3f}"
        f" ms"
    )
    print(f"{'instances':>9} {'workers':>7} {'clients':>7} {'queries/s':>10}")
    for row in rows:
        print(
            f"{row['instances']:>9} {row['workers']:>7} {row['clients']:>7} {row['per_s']:>10.0f}"
        )
    print(json.dumps({"round_trip": rtt, "throughput": rows}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
