"""Benchmark (not a test): the service's memory and log size under hostile queries.

    python bench/hostile_memory.py [--fuzz 2500] [--seed 20261216]

Starts ``twinarm serve`` in a subprocess on a free loopback port with the log on, and prints
its resident set size (VmRSS, from /proc) and the log folder's size after each phase: idle
after one plan; thirty 10 MB payloads; one 100 MB payload; the reported hostile queries; a
seeded fuzz run; a plan at a 1 ms sample period. Also the bytes the service wrote to stderr.
One run; figures vary with the machine, so print, never assert.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from service_roundtrip import free_endpoint  # the sibling bench script (bench/ is on sys.path)

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

SETTLE_S = 1.0
"""Wait (s) after a phase before the RSS is read."""
STARTUP_TIMEOUT_S = 20.0
MB = 1_000_000


def rss_mb(pid: int) -> float:
    """Resident set size of process ``pid``, MB."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) * 1024 / MB
    raise RuntimeError("no VmRSS line")


def folder_mb(folder: Path) -> float:
    return sum(path.stat().st_size for path in folder.glob("*.mcap")) / MB


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fuzz", type=int, default=2500, help="fuzzed queries")
    parser.add_argument("--seed", type=int, default=20261216, help="fuzz seed")
    args = parser.parse_args()

    from hostile_queries import JSON, REPORTED, fuzz_queries, request
    from twinarm.clients import PlannerClient
    from twinarm.schemas._codec import encode

    endpoint = free_endpoint()
    with tempfile.TemporaryDirectory() as folder:
        logs = Path(folder) / "logs"
        stderr_path = Path(folder) / "stderr.txt"
        with open(stderr_path, "wb") as err:
            service = subprocess.Popen(
                [
                    sys.executable,
                    "-m",
                    "twinarm.cli.main",
                    "serve",
                    "--listen",
                    endpoint,
                    "--log-dir",
                    str(logs),
                ],
                stdin=subprocess.DEVNULL,
                stderr=err,
            )
            try:
                deadline = time.monotonic() + STARTUP_TIMEOUT_S
                while b" serving model " not in stderr_path.read_bytes():
                    if time.monotonic() > deadline or service.poll() is not None:
                        raise RuntimeError(stderr_path.read_text())
                    time.sleep(0.05)
                ready = len(stderr_path.read_bytes())
                with PlannerClient(connect=[endpoint], timeout=60.0, encoding=JSON) as client:
                    pid = service.pid

                    def report(phase: str, began: float) -> None:
                        took = time.monotonic() - began
                        time.sleep(SETTLE_S)
                        print(
                            f"{phase:<34} {took:7.2f} s   RSS {rss_mb(pid):6.1f} MB   "
                            f"log {folder_mb(logs):8.3f} MB",
                            flush=True,
                        )

                    began = time.monotonic()
                    client.plan(request()["start"], request()["goal"])
                    report("idle, after one plan", began)
                    began = time.monotonic()
                    big = b'{"start": [' + b"0," * (5 * MB - 12) + b"0]}"
                    for _ in range(30):
                        assert not client.request("plan", big, JSON).ok
                    report("thirty 10 MB payloads", began)
                    began = time.monotonic()
                    huge = b'{"start": [' + b"0," * (50 * MB - 12) + b"0]}"
                    assert not client.request("plan", huge, JSON).ok
                    del big, huge
                    report("one 100 MB payload", began)
                    began = time.monotonic()
                    for query in REPORTED:
                        client.request("plan", query.payload, query.declared)
                    report(f"{len(REPORTED)} reported hostile queries", began)
                    began = time.monotonic()
                    for payload, declared in fuzz_queries(args.seed, args.fuzz):
                        client.request("plan", payload, declared)
                    report(f"{args.fuzz} fuzzed queries", began)
                    began = time.monotonic()
                    fine = encode(request(options={"sample_period": 0.001}), JSON)
                    assert client.request("plan", fine, JSON).ok
                    report("a plan at 1 ms (3571 samples)", began)
            finally:
                service.terminate()
                service.wait(timeout=10)
        print(
            f"service stderr beyond its ready line: {len(stderr_path.read_bytes()) - ready} bytes"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
