"""Benchmark (not a test): the service's memory over a long run of plans.

    python bench/service_memory.py [--total 100000] [--step 10000] [--clients 4]

Starts ``twinarm serve`` (log on, default planner processes, the log cap raised so that the
whole run is logged) on a free loopback port and drives it with ``--clients`` client processes
asking for direct MessagePack plans. Prints, at the start (after the warm-up) and after every
``--step`` queries (and the clients' warm-up queries) up to ``--total``, the memory of the
service process, of its helper processes (multiprocessing's fork server and resource tracker),
of each planner process, and of them all, with the log's size and the rate of that step
(warm-up left out). Memory from /proc/PID/smaps_rollup: RSS counts every page a process maps,
shared ones (libraries, pages the planners share with the fork server) in every process that
maps them; PSS divides each shared page among its processes (the sum of PSS is what the
processes take together); USS counts the pages of the process alone (what ending it frees).
One run (100k direct plans take minutes); figures vary with the machine: print, never assert.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

from hostile_memory import folder_mb  # the sibling bench scripts (bench/ on sys.path)
from service_roundtrip import WARMUP, free_endpoint, parallel_throughput, start_service, stop

SETTLE_S = 1.0
"""Wait (s) after a step before the RSS is read."""
LOG_CAP_MIB = 16384
"""The log folder's cap for the run, MiB (100k plan exchanges take ~3 GB)."""
MB = 1_000_000
HELPER_MARKS = ("resource_tracker", "forkserver")
"""Words of the command line of multiprocessing's helper processes (not planners)."""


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


def helper_processes(pid: int) -> list[int]:
    """The service's fork server and resource tracker."""
    return [child for child in children(pid) if any(m in command(child) for m in HELPER_MARKS)]


def planner_processes(pid: int) -> list[int]:
    """The service's planner processes: the children of its fork server, or its children but
    the helpers (workers started by ``spawn``)."""
    helpers = helper_processes(pid)
    forked = [worker for helper in helpers for worker in children(helper)]
    return forked or [child for child in children(pid) if child not in helpers]


def memory_mb(pid: int) -> tuple[float, float, float]:
    """RSS, PSS and USS of process ``pid``, MB (from /proc/PID/smaps_rollup)."""
    fields = {}
    for line in Path(f"/proc/{pid}/smaps_rollup").read_text().splitlines()[1:]:
        name, value = line.split(":", 1)
        fields[name] = int(value.split()[0]) * 1024 / MB
    return fields["Rss"], fields["Pss"], fields["Private_Clean"] + fields["Private_Dirty"]


def summed(readings: list[tuple[float, float, float]]) -> tuple[float, float, float]:
    return tuple(sum(values) for values in zip(*readings, strict=True)) or (0.0, 0.0, 0.0)


def triple(values: tuple[float, float, float]) -> str:
    return " ".join(f"{value:6.1f}" for value in values)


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
            helpers = helper_processes(pid)

            def report(done: int, rate: float | None) -> None:
                time.sleep(SETTLE_S)
                main = memory_mb(pid)
                helper = summed([memory_mb(process) for process in helpers])
                planners = [memory_mb(worker) for worker in workers]
                total = summed([main, helper, *planners])
                rate_text = f"{rate:8.0f}" if rate is not None else f"{'-':>8}"
                print(
                    f"{done:>8} | {triple(main)} | {triple(helper)} | "
                    f"{' '.join(f'{mb[0]:5.1f}/{mb[2]:4.1f}' for mb in planners):>21} | "
                    f"{triple(total)} | {folder_mb(logs):>7.1f} {rate_text}",
                    flush=True,
                )

            print(
                f"twinarm serve, {len(workers)} planner processes, {len(helpers)} helper "
                f"processes, log on; {args.clients} clients asking for direct MessagePack "
                f"plans; memory in MB (10^6 bytes): RSS PSS USS, planners RSS/USS"
            )
            print(
                f"{'queries':>8} | {'service RSS PSS USS':>20} | {'helpers RSS PSS USS':>20} | "
                f"{'planners RSS/USS':>21} | {'total RSS PSS USS':>20} | {'log MB':>7} "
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
