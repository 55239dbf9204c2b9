"""Benchmark (not a test): the service's memory over a long run of plans.

    python bench/service_memory.py [--total 100000] [--step 10000] [--clients 4]

Starts ``twinarm serve`` (log on, default planner processes, the log cap raised so that the
whole run is logged) on a free loopback port and drives it with ``--clients`` client processes
asking for direct MessagePack plans. Prints the resident set size (VmRSS, from /proc) of the
service process, of its planner processes, and their sum, at the start (after the warm-up) and
after every ``--step`` queries (and the clients' warm-up queries) up to ``--total``, with the
log's size and the rate of that step (warm-up left out).
One run (100k direct plans take minutes); figures vary with the machine: print, never assert.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

from hostile_memory import folder_mb, rss_mb  # the sibling bench scripts (bench/ on sys.path)
from service_roundtrip import WARMUP, free_endpoint, parallel_throughput, start_service, stop

SETTLE_S = 1.0
"""Wait (s) after a step before the RSS is read."""
LOG_CAP_MIB = 16384
"""The log folder's cap for the run, MiB (100k plan exchanges take ~3 GB)."""


def children(pid: int) -> list[int]:
    """The processes whose parent is ``pid``."""
    found = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except (OSError, IndexError):
            continue
        if int(fields[1]) == pid:
            found.append(int(stat.parent.name))
    return sorted(found)


def command(pid: int) -> str:
    return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode()


def planner_processes(pid: int) -> list[int]:
    """The service's planner processes (its children but spawn's resource tracker)."""
    return [child for child in children(pid) if "resource_tracker" not in command(child)]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--total", type=int, default=100_000, help="queries in all")
    parser.add_argument("--step", type=int, default=10_000, help="queries between readings")
    parser.add_argument("--clients", type=int, default=4, help="client processes")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as temporary:
        logs = Path(temporary) / "logs"
        endpoint = free_endpoint()
        service = start_service(endpoint, logs, None, log_max_mb=LOG_CAP_MIB)
        try:
            pid = service.pid
            workers = planner_processes(pid)

            def report(done: int, rate: float | None) -> None:
                time.sleep(SETTLE_S)
                main_mb = rss_mb(pid)
                worker_mb = [rss_mb(worker) for worker in workers]
                rate_text = f"{rate:8.0f}" if rate is not None else f"{'-':>8}"
                print(
                    f"{done:>8} {main_mb:>9.1f} "
                    f"{' + '.join(f'{mb:.1f}' for mb in worker_mb):>15} "
                    f"{main_mb + sum(worker_mb):>9.1f} {folder_mb(logs):>9.1f} {rate_text}",
                    flush=True,
                )

            print(
                f"twinarm serve, {len(workers)} planner processes, log on; {args.clients} "
                f"clients asking for direct MessagePack plans; RSS in MB (10^6 bytes)"
            )
            print(
                f"{'queries':>8} {'service':>9} {'planners':>15} {'sum':>9} {'log MB':>9} "
                f"{'plans/s':>8}"
            )
            parallel_throughput(endpoint, "plan", "direct", args.clients, 1, 1)
            done = (WARMUP + 1) * args.clients
            report(done, None)
            while done < args.total:
                per_client = max(args.step // args.clients, 1)
                rate = parallel_throughput(endpoint, "plan", "direct", args.clients, per_client, 1)
                done += (WARMUP + per_client) * args.clients  # each client warms up first
                report(done, rate)
            if len(planner_processes(pid)) != len(workers):
                print("the planner processes changed during the run", flush=True)
        finally:
            stop(service)
    return 0


if __name__ == "__main__":
    sys.exit(main())
