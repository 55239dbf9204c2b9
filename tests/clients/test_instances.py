"""Several service instances on one namespace: each query planned by one, the SDK spreading the
load, an instance killed mid-load losing no query. Real sessions on loopback."""

from __future__ import annotations

import json
import threading
import time
from collections import Counter
from pathlib import Path

import pytest
import zenoh
from twinarm.clients import PlannerClient
from twinarm.log.reader import exchanges, read_log
from twinarm.schemas._codec import JSON, codec, encode

pytestmark = pytest.mark.network

SEEN_TIMEOUT_S = 10.0
"""Longest wait (s) for a client to see the instances' liveliness tokens."""
CLIENT_TIMEOUT_S = 3.0
"""The clients' reply timeout, s: a query that waited for it was not taken over at once."""


def decode_untyped(payload: bytes, encoding: str | None) -> dict:
    return codec(encoding or JSON).decode_untyped(payload)


def wait_for_instances(client: PlannerClient, count: int) -> list[str]:
    deadline = time.monotonic() + SEEN_TIMEOUT_S
    while len(client.instances) != count and time.monotonic() < deadline:
        time.sleep(0.02)
    assert len(client.instances) == count
    return client.instances


def logged(paths: list[Path], kind: str = "plan") -> list[dict]:
    """The decoded replies of the ``kind`` exchanges in the logs at ``paths``."""
    return [
        decode_untyped(exchange.reply, exchange.reply_encoding)
        for path in paths
        for exchange in exchanges(read_log(path))
        if exchange.kind == kind and exchange.reply is not None
    ]


def two_peer_instances(start_service, endpoint: str, free_port) -> tuple[object, object]:
    first = start_service()
    second = start_service(
        listen=(f"tcp/127.0.0.1:{free_port()}",),
        connect=(endpoint,),
        log_dir=first.config.log_dir.parent / "second",
    )
    return first, second


def test_a_query_on_the_shared_key_is_answered_once_by_one_of_two_instances(
    start_service, endpoint
) -> None:
    from loopback import free_port

    first, second = two_peer_instances(start_service, endpoint, free_port)
    config = zenoh.Config()
    config.insert_json5("mode", '"client"')
    config.insert_json5("connect/endpoints", json.dumps([endpoint]))
    config.insert_json5("scouting/multicast/enabled", "false")
    with zenoh.open(config) as session:
        for index in range(10):
            request = encode({"id": f"s{index}", "start": [1]}, JSON)  # refused: no planning
            replies = list(session.get("twinarm/plan", payload=request, timeout=5.0))
            assert len(replies) == 1 and replies[0].err is not None
    first.stop()
    second.stop()
    ids = sorted(reply["id"] for reply in logged(first.log_paths + second.log_paths))
    assert ids == sorted(f"s{index}" for index in range(10))


def test_the_client_spreads_its_queries_over_the_instances(
    start_service, endpoint, client_factory
) -> None:
    from loopback import free_port

    first, second = two_peer_instances(start_service, endpoint, free_port)
    client = client_factory()
    assert sorted(wait_for_instances(client, 2)) == sorted([first.zid, second.zid])
    for _ in range(10):
        assert client.model().name == "dual-iiwa14"
    first.stop()
    second.stop()
    assert (len(logged(first.log_paths, "model")), len(logged(second.log_paths, "model"))) == (5, 5)


def test_an_instance_killed_mid_load_loses_no_query(
    zenoh_router, service_process, tmp_path: Path, planner
) -> None:
    from loopback import free_port
    from sample_requests import SAMPLE_GOAL, SAMPLE_START

    instances = [
        service_process(
            "--connect",
            zenoh_router,
            "--listen",
            f"tcp/127.0.0.1:{free_port()}",
            "--log-dir",
            str(tmp_path / f"logs-{name}"),
            "--workers",
            "1",
        )
        for name in ("a", "b")
    ]
    per_client, clients = 60, 2
    answered: list[str | None] = []
    longest: list[float] = []
    failures: list[BaseException] = []
    halfway = threading.Event()

    def drive(name: str) -> None:
        with PlannerClient(connect=[zenoh_router], timeout=CLIENT_TIMEOUT_S) as client:
            wait_for_instances(client, 2)
            slowest = 0.0
            try:
                for index in range(per_client):
                    if index == per_client // 2:
                        halfway.set()
                    began = time.monotonic()
                    answered.append(client.plan(SAMPLE_START, SAMPLE_GOAL, id=f"{name}{index}").id)
                    slowest = max(slowest, time.monotonic() - began)
            except BaseException as error:
                failures.append(error)
            longest.append(slowest)

    threads = [threading.Thread(target=drive, args=(f"c{k}-",)) for k in range(clients)]
    for thread in threads:
        thread.start()
    assert halfway.wait(timeout=60)
    instances[0].process.kill()
    instances[0].process.communicate(timeout=10)
    for thread in threads:
        thread.join(timeout=120)
    assert failures == []
    expected = [f"c{k}-{index}" for k in range(clients) for index in range(per_client)]
    assert Counter(answered) == Counter(expected)  # every query answered, once
    assert max(longest) < CLIENT_TIMEOUT_S  # taken over without waiting for the timeout
    assert instances[1].stop()[0] == 0
    killed, survivor = (sorted((tmp_path / f"logs-{name}").glob("*.mcap")) for name in "ab")
    served = [reply["id"] for reply in logged(killed + survivor)]
    assert set(served) == set(expected)  # a query planned twice was one the killed one held
    assert 0 < len(logged(killed)) < len(expected)
