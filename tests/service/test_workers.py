"""Planner worker processes: the same bytes as in-process, a dying worker, the service's end."""

from __future__ import annotations

import math
import os
import signal
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from drawn_poses import poses
from twinarm.clients import PlannerClient, PlannerError
from twinarm.log.reader import error_code, exchanges, read_log
from twinarm.planner import PlanningError, preset
from twinarm.planner._errors import IN_COLLISION, NO_COLLISION_FREE_PATH
from twinarm.schemas import messages
from twinarm.schemas._codec import JSON, MSGPACK, decode, encode
from twinarm.service._workers import BULK, EXPRESS, PlannerPool
from twinarm.service.handler import Handler

pytestmark = pytest.mark.network

DYING_START = 1.0
"""``start[0]`` (rad) at which :func:`dying_planner` kills its own process."""
EXIT_WAIT_S = 10.0
"""Longest wait (s) for worker processes to end after the service did."""


def dying_planner(_model: object, start: list[float], *_args: object, **_kwargs: object) -> None:
    """Kills the worker process that runs it for one start; refuses every other plan."""
    if start[0] == DYING_START:
        os._exit(3)
    raise PlanningError(NO_COLLISION_FREE_PATH, "found nothing")


def sample_payload(encoding: str, **fields: object) -> bytes:
    from sample_requests import SAMPLE_GOAL, SAMPLE_START

    return encode({"start": SAMPLE_START, "goal": SAMPLE_GOAL, **fields}, encoding)


def child_pids(pid: int) -> set[int]:
    """The processes whose parent is ``pid`` (from /proc)."""
    children = set()
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except (OSError, IndexError):
            continue
        if int(fields[1]) == pid:
            children.add(int(stat.parent.name))
    return children


def descendant_pids(pid: int) -> tuple[set[int], set[int]]:
    """The children of ``pid`` and their children."""
    children = child_pids(pid)
    return children, set().union(*(child_pids(child) for child in children))


def alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"


EXPRESSED_OPTIONS = [None, {"strategy": "direct"}]
"""Options of sample requests that the express lane answers (``direct`` verifies)."""
FULL_OPTIONS = [{"strategy": "coordinated"}, {"strategy": "paper"}]
"""Options of sample requests that the express lane hands on to the bulk lane."""


def test_worker_processes_answer_with_the_bytes_of_the_local_handler(planner) -> None:
    from twinarm.cli._replay import compare

    pool = PlannerPool(preset(), 2, max_payload=64 * 1024, max_reply=8 * 1024 * 1024)
    try:
        pids = pool.wait_ready()
        assert len(set(pids)) == 3 and os.getpid() not in pids  # 2 bulk, 1 express
        assert len(pool.pids(BULK)) == 2 and len(pool.pids(EXPRESS)) == 1
        local = Handler(preset())
        for encoding in (JSON, MSGPACK):
            for options in [*EXPRESSED_OPTIONS, *FULL_OPTIONS]:
                data = sample_payload(encoding, id="w", **({"options": options} if options else {}))
                expected = local.plan(data, encoding)
                futures = [pool.submit(data, encoding) for _ in range(3)]  # both lanes at once
                outcomes = [future.result(timeout=60) for future in futures]
                outcomes += [pool.submit(data, encoding).result(timeout=60) for _ in range(3)]
                assert expected.ok and all(outcome.ok for outcome in outcomes)
                for outcome in outcomes:  # bit-identical apart from the measured timing
                    assert compare(expected.payload, encoding, outcome.payload, encoding) == (
                        [],
                        0.0,
                    )
        assert pool.expressed >= 2 * 3 * len(EXPRESSED_OPTIONS)  # one at a time: express
    finally:
        pool.shutdown()


def test_the_express_answers_are_those_of_a_full_plan_refusals_included(planner) -> None:
    from sample_requests import SAMPLE_START

    handler = Handler(preset())
    leaning = list(SAMPLE_START)
    leaning[0], leaning[1], leaning[3] = -math.pi / 2, 0.55, 0.0  # clear; its line is not
    cases = [  # request fields, whether the express lane settles it, the full answer's code
        ({}, True, None),
        ({"goal": SAMPLE_START}, True, None),  # start == goal: at rest
        ({"start": leaning, "options": {"strategy": "direct"}}, True, NO_COLLISION_FREE_PATH),
        ({"start": leaning}, False, None),  # auto goes on after direct
        ({"options": {"safety_distance": 2.0}}, True, IN_COLLISION),  # no candidate mends it
        ({"options": {"strategy": "fallback"}}, False, None),
        ({"goal": [0.0] * 13}, True, "INVALID_INPUT"),  # invalid: nothing to plan
    ]
    for fields, settled, code in cases:
        data = sample_payload(JSON, id="x", **fields)
        express, full = handler.express(data, JSON), handler.plan(data, JSON)
        assert full.code == code, fields
        assert (express is not None) == settled, fields
        if express is not None:
            assert (express.ok, express.code) == (full.ok, full.code), fields
            if not express.ok:
                assert express.payload == full.payload, fields


def test_a_worker_that_dies_costs_its_query_an_internal_error_and_the_next_is_served(
    start_service, client_factory
) -> None:
    service = start_service(planner=dying_planner, workers=1)
    client = client_factory(timeout=30)
    with pytest.raises(PlannerError) as died:
        client.plan([DYING_START] + [0.0] * 13, [0.0] * 14)
    for _ in range(2):
        with pytest.raises(PlannerError) as refused:
            client.plan([0.0] * 14, [0.0] * 14)
        assert refused.value.code == NO_COLLISION_FREE_PATH
    assert died.value.code == "INTERNAL"
    assert "terminated abruptly" in died.value.message
    service.stop()
    logged = [error_code(e) for e in exchanges(read_log(service.log_paths[0]))]
    assert logged == ["INTERNAL", NO_COLLISION_FREE_PATH, NO_COLLISION_FREE_PATH]


def serve_with_workers(service_process, endpoint: str, tmp_path: Path):
    service = service_process(
        "--listen", endpoint, "--log-dir", str(tmp_path / "logs"), "--workers", "2"
    )
    children, grandchildren = descendant_pids(service.process.pid)
    assert len(grandchildren) >= 2  # the two planners, forked by the fork server, a child
    workers = children | grandchildren
    with PlannerClient(connect=[endpoint], timeout=30, encoding=JSON) as client:
        raw = client.request("plan", sample_payload(JSON, id="before-stop"), JSON)
        assert raw.ok
    return service, workers


def wait_gone(pids: set[int]) -> set[int]:
    """The processes of ``pids`` still alive after up to :data:`EXIT_WAIT_S`."""
    deadline = time.monotonic() + EXIT_WAIT_S
    while (left := {pid for pid in pids if alive(pid)}) and time.monotonic() < deadline:
        time.sleep(0.05)
    return left


def compiler_loaded(pid: int) -> bool:
    """Whether process ``pid`` has numba's compiler (llvmlite's library) mapped."""
    return "llvmlite" in Path(f"/proc/{pid}/maps").read_text()


def test_sigterm_with_worker_processes_exits_0_and_ends_them(
    service_process, endpoint, tmp_path: Path, planner
) -> None:
    """The planner processes hold the compiled kernels; the Zenoh front never loads them, not
    even for an ik query (its clearance checks run in a planner process)."""
    service, workers = serve_with_workers(service_process, endpoint, tmp_path)
    _, planners = descendant_pids(service.process.pid)
    with PlannerClient(connect=[endpoint], timeout=30) as client:
        solved = client.ik(poses())
    assert all(any(s.clear for s in arm.solutions) for arm in solved.arms)
    assert not compiler_loaded(service.process.pid)
    assert planners and all(compiler_loaded(pid) for pid in planners)
    status, _, err = service.stop(signal.SIGTERM)
    assert (status, err) == (0, "")
    assert wait_gone(workers) == set()
    (path,) = (tmp_path / "logs").glob("*.mcap")
    contents = read_log(path)
    assert contents.complete
    assert [(e.kind, e.ok) for e in exchanges(contents)] == [("plan", True), ("ik", True)]


def test_worker_processes_end_when_the_service_is_killed(
    service_process, endpoint, tmp_path: Path, planner
) -> None:
    service, workers = serve_with_workers(service_process, endpoint, tmp_path)
    service.process.kill()
    service.process.communicate(timeout=10)
    assert wait_gone(workers) == set()


STUCK_S = 5.0
"""How long :func:`stuck_direct_planner` takes over ``direct``: far past the express bound."""
SLOW_START = 0.5
"""``start[0]`` (rad) of the queries :func:`lane_planner` plans slowly."""
SLOW_PLAN_S = 0.8


def stuck_direct_planner(
    model: object, start: list[float], goal: list[float], options, deadline=None
):
    """``direct`` takes :data:`STUCK_S`; every other strategy is the real planner."""
    from twinarm.planner import plan

    if options.strategy == "direct":
        time.sleep(STUCK_S)
    return plan(model, start, goal, options, deadline=deadline)


def lane_planner(model: object, start: list[float], goal: list[float], options, deadline=None):
    """For ``start[0] == SLOW_START``: ``direct`` refused at once, the rest refused after
    :data:`SLOW_PLAN_S` (a crossing); any other start: the real planner."""
    from twinarm.planner import plan

    if start[0] != SLOW_START:
        return plan(model, start, goal, options, deadline=deadline)
    if options.strategy != "direct":
        time.sleep(SLOW_PLAN_S)
    raise PlanningError(NO_COLLISION_FREE_PATH, "the straight line collides")


def test_an_express_attempt_past_its_bound_is_killed_and_the_query_planned_in_full(
    planner,
) -> None:
    pool = PlannerPool(
        preset(), 1, 64 * 1024, 8 * 1024 * 1024, stuck_direct_planner, express_s=0.05
    )
    try:
        pool.wait_ready()
        express = pool.pids(EXPRESS)
        outcome = pool.submit(sample_payload(JSON), JSON).result(timeout=STUCK_S * 4)
        assert outcome.ok, outcome.payload
        reply = decode(outcome.payload, messages.PlanReply, JSON)
        assert reply.report.method == "direct"  # auto, in the bulk lane
        assert pool.restarts == 1 and pool.expressed == 0
        assert pool.wait_ready() and pool.pids(EXPRESS) != express
    finally:
        pool.shutdown()


def test_a_direct_plan_past_the_express_bound_stops_and_is_planned_in_full(planner) -> None:
    from twinarm.cli._replay import compare

    pool = PlannerPool(preset(), 1, 64 * 1024, 8 * 1024 * 1024, express_s=1e-6)
    try:
        pool.wait_ready()
        data = sample_payload(MSGPACK)
        outcome = pool.submit(data, MSGPACK).result(timeout=60)
        assert outcome.ok  # the planner's deadline stopped the express attempt
        assert (pool.expressed, pool.restarts) == (0, 0)  # no process was killed
        expected = Handler(preset()).plan(data, MSGPACK)
        assert compare(expected.payload, MSGPACK, outcome.payload, MSGPACK) == ([], 0.0)
    finally:
        pool.shutdown()


@pytest.mark.parametrize("max_rss, replaced", [(1, 3), (1 << 40, 0)])
def test_a_process_past_the_memory_threshold_is_replaced_between_queries(
    planner, max_rss, replaced
) -> None:
    pool = PlannerPool(preset(), 1, 64 * 1024, 8 * 1024 * 1024, max_rss=max_rss)
    try:
        pool.wait_ready()
        seen = set()
        for _ in range(3):
            seen.update(pool.pids(EXPRESS))
            assert pool.submit(sample_payload(MSGPACK), MSGPACK).result(timeout=60).ok
            pool.wait_ready()
        seen.update(pool.pids(EXPRESS))
        assert pool.replaced == replaced and pool.restarts == 0
        assert len(seen) == replaced + 1  # the express process answered, and was replaced
    finally:
        pool.shutdown()


HUNGRY_START = 0.25
"""``start[0]`` (rad) for which :func:`hungry_planner` asks for :data:`HUNGRY_BYTES`."""
HUNGRY_BYTES = 1 << 30
CEILING_BYTES = 768 << 20
"""The planner processes' address space (bytes) in the ceiling's test."""


def hungry_planner(model: object, start: list[float], goal: list[float], options, deadline=None):
    """Allocates :data:`HUNGRY_BYTES` for ``start[0] == HUNGRY_START``; else the real planner."""
    from twinarm.planner import plan

    if start[0] == HUNGRY_START:
        bytearray(HUNGRY_BYTES)
    return plan(model, start, goal, options, deadline=deadline)


def test_an_allocation_past_the_memory_ceiling_fails_alone_and_the_process_serves_on(
    planner,
) -> None:
    from sample_requests import SAMPLE_GOAL, SAMPLE_START

    hungry = encode({"start": [HUNGRY_START, *SAMPLE_START[1:]], "goal": SAMPLE_GOAL}, JSON)
    pool = PlannerPool(
        preset(), 1, 64 * 1024, 8 * 1024 * 1024, hungry_planner, express_s=0, max_vm=CEILING_BYTES
    )
    try:
        pool.wait_ready()
        refused = pool.submit(hungry, JSON).result(timeout=60)
        assert (refused.ok, refused.code) == (False, "INTERNAL")
        assert b"MemoryError" in refused.payload
        assert pool.submit(sample_payload(JSON), JSON).result(timeout=60).ok
        assert pool.restarts == 0
    finally:
        pool.shutdown()


def test_a_cheap_plan_is_answered_before_slow_ones_sent_earlier(
    start_service, client_factory
) -> None:
    from sample_requests import SAMPLE_GOAL, SAMPLE_START

    service = start_service(planner=lane_planner, workers=1)
    slow = [SLOW_START, *SAMPLE_START[1:]]
    errors: list[PlannerError] = []

    def ask_slow() -> None:
        try:
            client_factory().plan(slow, SAMPLE_GOAL)
        except PlannerError as error:
            errors.append(error)

    threads = [threading.Thread(target=ask_slow) for _ in range(2)]
    for thread in threads:
        thread.start()
        time.sleep(0.1)
    result = client_factory().plan(SAMPLE_START, SAMPLE_GOAL)
    for thread in threads:
        thread.join(timeout=10)
    assert result.report.method == "direct"
    assert [error.code for error in errors] == [NO_COLLISION_FREE_PATH] * 2
    service.stop()
    logged = [error_code(e) for e in exchanges(read_log(service.log_paths[0]))]
    assert logged == [None, NO_COLLISION_FREE_PATH, NO_COLLISION_FREE_PATH]  # in reply order


def test_the_resident_meter_reads_what_the_kernel_says_and_sees_growth() -> None:
    from twinarm.service._workers import ResidentMeter

    def status_rss() -> int:
        with open("/proc/self/status") as status:
            line = next(line for line in status if line.startswith("VmRSS:"))
        return int(line.split()[1]) * 1024

    meter = ResidentMeter()
    assert abs(meter() - status_rss()) < 4 * 2**20
    before = meter()
    block = np.ones(64 * 2**20 // 8)  # 64 MiB, touched
    assert meter() - before > 60 * 2**20
    del block
