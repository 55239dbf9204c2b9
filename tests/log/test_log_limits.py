"""The log's limits, with `twinarm serve` in a subprocess: the folder's cap and a full disk.

The policy (README, "The log"): when the next query would take the log folder past
``--log-max-mb``, or when a write fails, logging stops and the service keeps serving, saying so
on stderr when it happens and at shutdown. A file finished at the cap ends with a
``twinarm.log_stopped`` metadata record; a file cut short by a failed write is completed by
``twinarm log recover``. No file is deleted.
"""

from __future__ import annotations

import json
from pathlib import Path

from twinarm.clients import PlannerClient
from twinarm.log.reader import exchanges, format_summary, read_log, summarize
from twinarm.schemas.codec import JSON, encode

QUERIES = 120
CAP_MB = 0.06
"""A cap (MiB) that about thirty refused queries fill, after the file's opening records."""
FILE_SIZE_LIMIT = 24_000
"""Largest file (bytes) the service may write in the full-disk test: a write past it fails."""


def send_bad_queries(endpoint: str, count: int = QUERIES) -> int:
    """Send ``count`` refused plan queries with ids ``q0``...; returns how many got an answer."""
    answered = 0
    with PlannerClient(connect=[endpoint], timeout=5, encoding=JSON) as client:
        for index in range(count):
            raw = client.request("plan", encode({"id": f"q{index}", "start": [1]}, JSON), JSON)
            answered += not raw.ok and json.loads(raw.payload)["id"] == f"q{index}"
        assert client.model().name == "dual-iiwa14"
    return answered


def logged_ids(path: Path) -> list[str]:
    return [
        json.loads(e.reply)["id"]
        for e in exchanges(read_log(path))
        if e.kind == "plan" and e.reply is not None
    ]


def test_at_the_cap_logging_stops_and_the_service_keeps_serving_and_says_so(
    service_process, endpoint, tmp_path: Path
) -> None:
    logs = tmp_path / "logs"
    service = service_process(
        "--listen", endpoint, "--log-dir", str(logs), "--log-max-mb", str(CAP_MB)
    )
    assert send_bad_queries(endpoint) == QUERIES
    status, _, err = service.stop()
    assert status == 0, err
    cap = int(CAP_MB * 1024 * 1024)
    (path,) = logs.glob("*.mcap")
    assert path.stat().st_size <= cap
    contents = read_log(path)
    assert contents.complete
    kept = logged_ids(path)
    assert 10 < len(kept) < QUERIES
    assert kept == [f"q{index}" for index in range(len(kept))]
    stopped = contents.metadata["twinarm.log_stopped"]
    assert stopped["reason"] == f"the log folder {str(logs)!r} reached its cap of {cap} bytes"
    assert stopped["first_unlogged_sequence"] == str(len(kept) + 1)
    assert format_summary(summarize(contents)).endswith(
        f"STOPPED   logging stopped before query {len(kept) + 1}: {stopped['reason']}"
    )
    unlogged = QUERIES - len(kept) + 1  # and the model query
    assert err.count("LOG STOPPED, STILL SERVING: the log folder") == 1
    assert f"LOG STOPPED: {unlogged} queries were served without a log" in err

    again = service_process(
        "--listen", endpoint, "--log-dir", str(logs), "--log-max-mb", str(CAP_MB)
    )
    assert f"log STOPPED (the log folder {str(logs)!r} is at its cap" in again.ready_line
    assert send_bad_queries(endpoint, 3) == 3
    assert again.stop()[0] == 0
    assert list(logs.glob("*.mcap")) == [path]  # nothing new, nothing deleted


def test_when_a_write_fails_logging_stops_and_the_service_keeps_serving(
    service_process, endpoint, tmp_path: Path
) -> None:
    from twinarm.log.reader import recover

    logs = tmp_path / "logs"
    service = service_process(
        "--listen", endpoint, "--log-dir", str(logs), file_size_limit=FILE_SIZE_LIMIT
    )
    assert send_bad_queries(endpoint) == QUERIES
    status, _, err = service.stop()
    assert status == 0, err
    (path,) = logs.glob("*.mcap")
    assert path.stat().st_size <= FILE_SIZE_LIMIT
    assert (
        f"LOG STOPPED, STILL SERVING: writing {str(path)!r} failed: [Errno 27] File too "
        "large" in err
    )
    assert "queries were served without a log" in err
    fixed = tmp_path / "fixed.mcap"
    recovered = recover(path, fixed)
    assert not recovered.source_complete
    kept = logged_ids(fixed)
    assert 10 < len(kept) < QUERIES
    assert kept == [f"q{index}" for index in range(len(kept))]
