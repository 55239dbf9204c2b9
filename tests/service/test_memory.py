"""The service's memory after hostile queries: `twinarm serve` in a subprocess, its RSS read
from /proc (figures for the full hostile run: ``python bench/hostile_memory.py``)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
from hostile_queries import JSON, REPORTED, fuzz_queries
from sample_requests import SAMPLE_GOAL, SAMPLE_START
from twinarm.clients import PlannerClient

RSS_BOUND_MB = 150.0
"""Most resident memory (MB) the service may keep after the hostile queries (it idles at about
75 MB; a 100 MB payload once left it at 206 MB, a fuzz run at 380 MB)."""
MB = 1_000_000


def rss_mb(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) * 1024 / MB
    raise AssertionError("no VmRSS line")


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_rss_stays_bounded_after_huge_payloads_and_hostile_queries(
    service_process, endpoint, tmp_path: Path
) -> None:
    service = service_process("--listen", endpoint, "--log-dir", str(tmp_path / "logs"))
    with PlannerClient(connect=[endpoint], timeout=30, encoding=JSON) as client:
        for size in [10 * MB] * 10 + [100 * MB]:
            payload = b'{"start": [' + b"0," * (size // 2 - 12) + b"0]}"
            assert not client.request("plan", payload, JSON).ok
        del payload
        for query in REPORTED:
            assert not client.request("plan", query.payload, query.declared).ok
        for payload, declared in fuzz_queries(1, 300):
            client.request("plan", payload, declared)
        resident = rss_mb(service.process.pid)
    assert service.stop()[0] == 0
    assert resident < RSS_BOUND_MB


SHM_POOL_BYTES = 16 * 1024 * 1024
"""Size of the shared-memory pool Zenoh maps for replies to a peer on the same machine (its
default ``transport_optimization.pool_size``), which the service turns off."""


def zenoh_mappings(pid: int) -> list[int]:
    """Sizes (bytes) of the mappings of Zenoh's shared-memory files in process ``pid``."""
    sizes = []
    for line in Path(f"/proc/{pid}/maps").read_text().splitlines():
        fields = line.split()
        if len(fields) > 5 and fields[5].endswith(".zenoh"):
            start, end = (int(address, 16) for address in fields[0].split("-"))
            sizes.append(end - start)
    return sizes


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_the_service_maps_no_shared_memory_pool_for_its_replies(
    service_process, endpoint, tmp_path: Path
) -> None:
    service = service_process(
        "--listen", endpoint, "--log-dir", str(tmp_path / "logs"), "--workers", "0"
    )
    with PlannerClient(connect=[endpoint], timeout=30) as client:  # MessagePack, ~28 kB replies
        for _ in range(3):
            assert len(client.plan(SAMPLE_START, SAMPLE_GOAL).time_from_start) > 10
        mapped = zenoh_mappings(service.process.pid)
    assert service.stop()[0] == 0
    assert all(size < SHM_POOL_BYTES for size in mapped), mapped
