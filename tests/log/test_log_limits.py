"""The log's limits, with `twinarm serve` in a subprocess: the folder's cap and a full disk.

The policy (README, "The log"): when the next query would take the log folder past
``--log-max-mb``, or when a write fails, logging stops and the service keeps serving, saying so
on stderr when it happens and at shutdown. A file finished at the cap ends with a
``twinarm.log_stopped`` metadata record; a file cut short by a failed write is completed by
``twinarm log recover``. Logging resumes by itself, in a new file, when space comes back (tried
at most once a second), and a log file removed while being written is reported and replaced.
"""

from __future__ import annotations

import json
import shutil
import time
from pathlib import Path

from twinarm.clients import PlannerClient
from twinarm.log.reader import exchanges, format_summary, read_log, summarize
from twinarm.schemas._codec import JSON, encode

QUERIES = 120
CAP_MB = 0.06
"""A cap (MiB) that about thirty refused queries fill, after the file's opening records."""
FILE_SIZE_LIMIT = 48_000
"""Largest file (bytes) the service may write in the full-disk test: a write past it fails. A
file of a few queries fits (about 41 kB: the message schemas, some 4 kB each since contract
version 2, are written in the data and again in the summary); about 110 refused queries fill it,
well short of :data:`FULL_DISK_QUERIES`."""
FULL_DISK_QUERIES = 2 * QUERIES
"""Refused queries sent before the full-disk test's write failure has had to happen."""
RETRY_WAIT_S = 1.2
"""A little more than the recorder's interval between two tries at resuming (1 s)."""


def send_bad_queries(endpoint: str, count: int = QUERIES, prefix: str = "q") -> int:
    """Send ``count`` refused plan queries with ids ``<prefix>0``..., then a model query;
    returns how many plan queries got their answer."""
    answered = 0
    with PlannerClient(connect=[endpoint], timeout=5, encoding=JSON) as client:
        for index in range(count):
            key = f"{prefix}{index}"
            raw = client.request("plan", encode({"id": key, "start": [1]}, JSON), JSON)
            answered += not raw.ok and json.loads(raw.payload)["id"] == key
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


def test_after_the_cap_logging_resumes_once_files_are_removed_and_stops_again(
    service_process, endpoint, tmp_path: Path
) -> None:
    logs = tmp_path / "logs"
    service = service_process(
        "--listen", endpoint, "--log-dir", str(logs), "--log-max-mb", str(CAP_MB)
    )
    assert send_bad_queries(endpoint) == QUERIES
    (full,) = logs.glob("*.mcap")
    kept = logged_ids(full)
    reason = read_log(full).metadata["twinarm.log_stopped"]["reason"]
    full.rename(tmp_path / "archived.mcap")
    time.sleep(RETRY_WAIT_S)
    assert send_bad_queries(endpoint, QUERIES, prefix="r") == QUERIES
    status, _, err = service.stop()
    assert status == 0, err
    (again,) = logs.glob("*.mcap")
    resumed = logged_ids(again)
    assert 10 < len(resumed) < QUERIES and resumed == [f"r{i}" for i in range(len(resumed))]
    missed = QUERIES - len(kept) + 1  # and the model query
    assert f"LOG RESUMED in {str(again)!r}: {missed} exchanges were served without a log " in err
    assert f"since it stopped ({reason})" in err
    assert err.count("LOG STOPPED, STILL SERVING: the log folder") == 2  # each stop announced
    unlogged = missed + QUERIES - len(resumed) + 1
    assert f"LOG STOPPED: {unlogged} queries were served without a log" in err


def test_a_log_folder_deleted_while_serving_is_reported_and_logging_goes_on(
    service_process, endpoint, tmp_path: Path
) -> None:
    logs = tmp_path / "logs"
    service = service_process("--listen", endpoint, "--log-dir", str(logs))
    assert send_bad_queries(endpoint, 5) == 5
    (deleted,) = logs.glob("*.mcap")
    shutil.rmtree(logs)
    assert send_bad_queries(endpoint, 5, prefix="r") == 5
    status, _, err = service.stop()
    assert status == 0, err
    (path,) = logs.glob("*.mcap")
    assert (
        f"LOG FILE LOST: {str(deleted)!r} was deleted (link count 0, with its folder) while it "
        f"was being written; the 6 exchanges written to it are not in the log folder; logging "
        f"goes on in {str(path)!r}"
    ) in err
    contents = read_log(path)
    assert contents.complete and logged_ids(path) == [f"r{i}" for i in range(5)]
    assert contents.model_document is not None and contents.run["file_index"] == "2"


def test_when_a_write_fails_logging_stops_the_service_keeps_serving_and_logging_resumes(
    service_process, endpoint, tmp_path: Path
) -> None:
    """RLIMIT_FSIZE makes a write past FILE_SIZE_LIMIT fail, as a full disk would; the next
    file starts empty, so logging resumes in it (the disk has room)."""
    from twinarm.log.reader import recover

    logs = tmp_path / "logs"
    service = service_process(
        "--listen", endpoint, "--log-dir", str(logs), file_size_limit=FILE_SIZE_LIMIT
    )
    assert send_bad_queries(endpoint, FULL_DISK_QUERIES) == FULL_DISK_QUERIES
    time.sleep(RETRY_WAIT_S)
    assert send_bad_queries(endpoint, 5, prefix="r") == 5
    status, _, err = service.stop()
    assert status == 0, err
    path, *later = sorted(logs.glob("*.mcap"))
    assert path.stat().st_size <= FILE_SIZE_LIMIT
    assert "r0" in logged_ids(later[-1]) and read_log(later[-1]).complete
    assert f"LOG RESUMED in {str(later[0])!r}: " in err
    assert (
        f"LOG STOPPED, STILL SERVING: writing {str(path)!r} failed: [Errno 27] File too "
        "large" in err
    )
    assert "queries were served without a log" in err
    fixed = tmp_path / "fixed.mcap"
    recovered = recover(path, fixed)
    assert not recovered.source_complete
    kept = logged_ids(fixed)
    assert 10 < len(kept) < FULL_DISK_QUERIES
    assert kept == [f"q{index}" for index in range(len(kept))]


def test_retention_keeps_the_newest_files_of_the_service_and_compression_is_chosen(
    service_process, endpoint, tmp_path: Path
) -> None:
    """Settings from a configuration file: a new file past 20 kB, the newest 150 kB kept, zstd."""
    import os

    from mcap.reader import make_reader

    logs = tmp_path / "logs"
    logs.mkdir()
    foreign = logs / "twinarm-recovered.mcap"  # not of the service's naming: kept
    foreign.write_bytes(bytes(10_000))
    earlier = logs / "twinarm-20200101T000000Z-1-0001.mcap"  # an earlier run's finished file
    earlier.write_bytes(b"\x89MCAP0\r\n" + bytes(10_000) + b"\x89MCAP0\r\n")
    for path in (foreign, earlier):
        os.utime(path, (1, 1))
    config = tmp_path / "twinarm.toml"
    config.write_text(
        f'listen = ["{endpoint}"]\nlog_dir = "logs"\nrotate_mb = 0.02\nlog_keep_mb = 0.15\n'
        'log_compression = "zstd"\n'
    )
    service = service_process("--config", str(config))
    assert send_bad_queries(endpoint, 400) == 400
    status, _, err = service.stop()
    assert status == 0, err
    assert foreign.exists() and not earlier.exists()
    own = sorted(p for p in logs.glob("*.mcap") if p != foreign)
    assert len(own) >= 2 and sum(p.stat().st_size for p in own) <= 0.15 * 1024 * 1024
    assert not own[0].name.endswith("-0001.mcap")  # the run's first files went too
    ids = [key for path in own for key in logged_ids(path)]
    assert ids == [f"q{index}" for index in range(400 - len(ids), 400)]  # the newest, in order
    compressions = set()
    for path in own:  # a file opened by the last exchange's rotation holds no chunk
        with open(path, "rb") as stream:
            compressions |= {c.compression for c in make_reader(stream).get_summary().chunk_indexes}
    assert compressions == {"zstd"}
