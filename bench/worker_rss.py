"""Benchmark (not a test): the planner processes' memory after the hostile queries and a fuzz run.

    python bench/worker_rss.py [--reference CHECKOUT] [--fuzz 10000] [--seed 20261216]
        [-- --worker-max-rss-mb 40]

Starts ``twinarm serve`` (default planner processes, log on) on a free loopback port, sends it
the reported hostile queries and ``--fuzz`` seeded fuzzed queries (``tests/hostile_queries.py``)
one at a time, and prints the resident memory (VmRSS, from /proc) of each planner process (the
children of the service's fork server) when idle after one plan and after the run, with the
count of planner processes seen (a replaced one is a new process; looked for every
:data:`LOOK_EVERY` queries: a lower bound). ``--reference CHECKOUT`` first runs the same
against the service of another checkout (see ``bench/fairness.py``): before and after in one
run. Flags after ``--`` go to this checkout's service only. The services run with
``--verbose``: the bench counts their lines for replaced and restarted planner processes. One
run; figures vary with the machine: print, never assert.
"""

from __future__ import annotations

import argparse
import signal
import sys
import tempfile
import time
from pathlib import Path

from fairness import free_endpoint, reference_path, start_service  # sibling bench scripts

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

FORK_SERVER_MARK = b"multiprocessing.forkserver"
"""Words of the command line of multiprocessing's fork server, whose children are planners."""
LOOK_EVERY = 20
"""Queries between two looks at the planner processes (to count the replaced ones)."""
REPLACED = "replacing planner process"
"""Words of the service's line (``--verbose``) for a planner replaced for its memory."""
RESTARTED = "ended with exit code"
"""Words of the service's line for a planner process that ended (died, or killed)."""
SETTLE_S = 1.0
"""Wait (s) before the memory is read."""
STOP_TIMEOUT_S = 60.0
MB = 1_000_000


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
    return found


def planners(pid: int) -> list[int]:
    """The planner processes of the service ``pid``: the children of its fork server."""
    for child in children(pid):
        try:
            command = Path(f"/proc/{child}/cmdline").read_bytes()
        except OSError:
            continue
        if FORK_SERVER_MARK in command:
            return sorted(children(child))
    return []


def rss_mb(pid: int) -> float:
    """Resident memory of ``pid``, MB (0 if it has ended)."""
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) * 1024 / MB
    except OSError:
        pass
    return 0.0


def memory(pid: int) -> str:
    time.sleep(SETTLE_S)
    sizes = [rss_mb(planner) for planner in planners(pid)]
    return ", ".join(f"{size:.1f}" for size in sizes) + f" MB (max {max(sizes):.1f})"


def run(label: str, args: argparse.Namespace, path: str | None, folder: Path) -> None:
    from hostile_queries import JSON, REPORTED, fuzz_queries, request
    from twinarm.clients import PlannerClient
    from twinarm.schemas._codec import encode

    endpoint = free_endpoint()
    extra = ("--verbose",) if path is not None else ("--verbose", *args.flags)
    service = start_service(endpoint, folder / label, None, path, extra)
    seen: set[int] = set()
    try:
        with PlannerClient(connect=[endpoint], timeout=120.0, encoding=JSON) as client:
            assert client.request("plan", encode(request(), JSON), JSON).ok
            seen.update(planners(service.pid))
            print(f"{label:<7} idle, after one plan: planners {memory(service.pid)}", flush=True)
            began = time.monotonic()
            queries = [(query.payload, query.declared) for query in REPORTED]
            for index, (payload, declared) in enumerate(
                [*queries, *fuzz_queries(args.seed, args.fuzz)]
            ):
                client.request("plan", payload, declared)
                if index % LOOK_EVERY == 0:
                    seen.update(planners(service.pid))
            took = time.monotonic() - began
            print(
                f"{label:<7} after {len(REPORTED)} reported and {args.fuzz} fuzzed queries "
                f"({took:.0f} s): planners {memory(service.pid)}; {len(seen)} planner "
                "processes seen",
                flush=True,
            )
    finally:
        service.send_signal(signal.SIGTERM)
        service.wait(timeout=STOP_TIMEOUT_S)
    said = (folder / label / "stderr.txt").read_text(errors="replace")
    print(
        f"{label:<7} planner processes replaced for their memory: {said.count(REPLACED)}, "
        f"ended and restarted: {said.count(RESTARTED)}",
        flush=True,
    )


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--reference", type=Path, help="a checkout to measure first (before)")
    parser.add_argument("--fuzz", type=int, default=10000, help="fuzzed queries")
    parser.add_argument("--seed", type=int, default=20261216, help="fuzz seed")
    parser.add_argument(
        "flags", nargs="*", help="more `twinarm serve` flags for this checkout's service (after --)"
    )
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as name:
        folder = Path(name)
        if args.reference is not None:
            run("before", args, reference_path(args.reference, folder), folder)
        run("after" if args.reference is not None else "now", args, None, folder)
    return 0


if __name__ == "__main__":
    sys.exit(main())
