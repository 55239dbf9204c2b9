"""The MCAP recorder: exact bytes, times, encodings, schemas, rotation, flush per record."""

from __future__ import annotations

import json
import logging
import os
import random
import shutil
import time
from pathlib import Path

import pytest
from mcap.reader import make_reader
from twinarm.log.reader import exchanges, read_log
from twinarm.log.recorder import (
    COMPRESSIONS,
    DEFAULT_COMPRESSION,
    RESUME_BELOW_CAP,
    Exchange,
    Recorder,
    run_info,
)
from twinarm.planner import preset
from twinarm.schemas._codec import JSON, MSGPACK
from twinarm.schemas.generate import load_schema_bytes
from twinarm.schemas.messages import SCHEMA_VERSION

MODEL = preset().to_document()


def make_recorder(
    folder: Path, rotate_bytes: int = 1 << 30, compression: str = DEFAULT_COMPRESSION
) -> Recorder:
    return Recorder(
        folder,
        run_info(MODEL, "robots/r1/twinarm", "9.9.9", "0.1.0", 4096, 8192),
        rotate_bytes,
        compression=compression,
    )


def exchange(sequence: int, ok: bool = True, encoding: str = JSON) -> Exchange:
    return Exchange(
        "plan",
        sequence,
        f'{{"id":"{sequence}"}}'.encode(),
        encoding,
        1_000 + sequence,
        f"reply {sequence}".encode(),
        encoding,
        ok,
        2_000 + sequence,
    )


@pytest.mark.parametrize("compression", sorted(COMPRESSIONS))
def test_records_read_back_exactly(tmp_path: Path, compression: str) -> None:
    with make_recorder(tmp_path, compression=compression) as recorder:
        recorder.record(exchange(1))
        recorder.record(exchange(2, ok=False, encoding=MSGPACK))
        path = recorder.path
    contents = read_log(path)
    assert contents.complete and contents.error is None
    assert exchanges(contents) == [
        _logged(exchange(1)),
        _logged(exchange(2, ok=False, encoding=MSGPACK)),
    ]
    topics = [(channel.topic, channel.message_encoding) for channel, _ in contents.messages]
    assert topics == [
        ("plan/request", "json"),
        ("plan/reply", "json"),
        ("plan/request", "msgpack"),
        ("plan/error", "msgpack"),
    ]


def _logged(sent: Exchange):
    from twinarm.log.reader import LoggedExchange

    return LoggedExchange(
        sent.kind,
        sent.sequence,
        sent.request,
        sent.request_encoding,
        sent.received_ns,
        sent.reply,
        sent.reply_encoding,
        sent.ok,
        sent.sent_ns,
    )


def test_the_file_names_its_run_model_and_json_schemas(tmp_path: Path) -> None:
    with make_recorder(tmp_path) as recorder:
        recorder.record(exchange(1))
        recorder.record(exchange(2, ok=False))
        path = recorder.path
    with open(path, "rb") as stream:
        reader = make_reader(stream)
        assert reader.get_header().profile == "twinarm"
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
        attachments = {a.name: a for a in reader.iter_attachments()}
        schemas = {s.name: s for s in reader.get_summary().schemas.values()}
        messages = list(reader.iter_messages())
    assert metadata["twinarm"] == {
        "service_version": "9.9.9",
        "planner_version": "0.1.0",
        "schema_version": str(SCHEMA_VERSION),
        "namespace": "robots/r1/twinarm",
        "model_name": "dual-iiwa14",
        "max_payload": "4096",
        "max_reply": "8192",
        "run_id": recorder.run_id,
        "file_index": "1",
    }
    assert attachments["model.json"].media_type == "application/json"
    assert json.loads(attachments["model.json"].data) == MODEL
    assert sorted(schemas) == ["twinarm.ErrorReply", "twinarm.PlanReply", "twinarm.PlanRequest"]
    assert {s.encoding for s in schemas.values()} == {"jsonschema"}
    assert schemas["twinarm.PlanRequest"].data == load_schema_bytes("plan_request")
    times = [(m.log_time >= m.publish_time, m.publish_time, m.sequence) for _, _, m in messages]
    assert times == [(True, 1001, 1), (True, 2001, 1), (True, 1002, 2), (True, 2002, 2)]


@pytest.mark.parametrize("compression", sorted(COMPRESSIONS))
def test_every_record_is_in_the_file_before_close(tmp_path: Path, compression: str) -> None:
    """What a SIGKILL leaves: the file as it is on disk while the writer is still open."""
    recorder = make_recorder(tmp_path, compression=compression)
    for sequence in range(1, 6):
        recorder.record(exchange(sequence))
    snapshot = tmp_path / "snapshot.mcap"
    shutil.copyfile(recorder.path, snapshot)
    recorder.close()
    contents = read_log(snapshot)
    assert not contents.complete
    assert [e.sequence for e in exchanges(contents) if e.reply is not None] == [1, 2, 3, 4, 5]
    with open(snapshot, "rb") as stream, pytest.raises(Exception):  # noqa: B017
        list(make_reader(stream).iter_messages())  # the indexed reader cannot read it


def test_rotation_starts_self_contained_files(tmp_path: Path) -> None:
    with make_recorder(tmp_path, rotate_bytes=6_000) as recorder:
        for sequence in range(1, 9):
            recorder.record(exchange(sequence))
    paths = recorder.paths
    assert len(paths) > 1
    assert sorted(tmp_path.glob("*.mcap")) == sorted(paths)
    sequences = []
    for index, path in enumerate(paths, start=1):
        contents = read_log(path)
        assert contents.complete
        assert contents.run["file_index"] == str(index)
        assert json.loads(contents.model_document) == MODEL
        sequences += [e.sequence for e in exchanges(contents)]
    assert sequences == list(range(1, 9))


def test_a_closed_recorder_refuses_records(tmp_path: Path) -> None:
    recorder = make_recorder(tmp_path)
    recorder.close()
    recorder.close()
    with pytest.raises(RuntimeError, match="the recorder is closed"):
        recorder.record(exchange(1))


# --- compression ------------------------------------------------------------------------------


def trajectory_exchange(sequence: int) -> Exchange:
    """An exchange whose reply is a plan-like JSON trajectory (numbers that compress)."""
    samples = [[round(0.001 * sequence * i * j, 6) for j in range(14)] for i in range(200)]
    reply = json.dumps({"id": str(sequence), "positions": samples}).encode()
    return Exchange("plan", sequence, b'{"id":"x"}', JSON, 1, reply, JSON, True, 2)


@pytest.mark.parametrize("compression", sorted(COMPRESSIONS))
def test_chunks_are_compressed_as_asked_and_read_back(tmp_path: Path, compression: str) -> None:
    sent = [trajectory_exchange(sequence) for sequence in range(1, 6)]
    with make_recorder(tmp_path / compression, compression=compression) as recorder:
        for one in sent:
            recorder.record(one)
        path = recorder.path
    with open(path, "rb") as stream:
        chunks = make_reader(stream).get_summary().chunk_indexes
    names = {"none": "", "lz4": "lz4", "zstd": "zstd"}
    assert {chunk.compression for chunk in chunks} == {names[compression]}
    assert len(chunks) == len(sent)  # one per exchange: each is flushed alone
    assert exchanges(read_log(path)) == [_logged(one) for one in sent]
    stored = sum(chunk.compressed_size for chunk in chunks)
    ratio = sum(chunk.uncompressed_size for chunk in chunks) / stored
    assert ratio > 1.2 if compression != "none" else ratio == 1.0


def test_an_unknown_compression_is_refused(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="compression must be one of none, lz4, zstd, got 'xz'"):
        make_recorder(tmp_path, compression="xz")


# --- a lost file ------------------------------------------------------------------------------


def lost_file_errors(caplog) -> list[str]:
    return [r.getMessage() for r in caplog.records if r.getMessage().startswith("LOG FILE LOST")]


def test_a_file_deleted_with_its_folder_is_reported_and_logging_goes_on_anew(
    tmp_path: Path, caplog
) -> None:
    folder = tmp_path / "logs"
    recorder = make_recorder(folder)
    for sequence in (1, 2, 3):
        assert recorder.record(exchange(sequence))
    first = recorder.path
    shutil.rmtree(folder)
    with caplog.at_level(logging.ERROR, logger="twinarm.log"):
        assert recorder.record(exchange(4))
        assert recorder.record(exchange(5))
    recorder.close()
    assert recorder.path != first and recorder.path.parent == folder
    assert lost_file_errors(caplog) == [
        f"LOG FILE LOST: {str(first)!r} was deleted (link count 0, with its folder) while it "
        f"was being written; the 3 exchanges written to it are not in the log folder; logging "
        f"goes on in {str(recorder.path)!r}"
    ]
    (kept,) = folder.glob("*.mcap")
    contents = read_log(kept)
    assert contents.complete
    assert [e.sequence for e in exchanges(contents)] == [4, 5]
    assert json.loads(contents.model_document) == MODEL
    assert contents.run["run_id"] == recorder.run_id and contents.run["file_index"] == "2"


def test_a_file_moved_away_is_finished_where_it_went_and_logging_goes_on(
    tmp_path: Path, caplog
) -> None:
    recorder = make_recorder(tmp_path / "logs")
    for sequence in (1, 2):
        recorder.record(exchange(sequence))
    first = recorder.path
    moved = tmp_path / "elsewhere.mcap"
    first.rename(moved)
    with caplog.at_level(logging.ERROR, logger="twinarm.log"):
        recorder.record(exchange(3))
    recorder.close()
    assert (
        "was moved away while it was being written; the 2 exchanges" in lost_file_errors(caplog)[0]
    )
    contents = read_log(moved)
    assert contents.complete and [e.sequence for e in exchanges(contents)] == [1, 2]
    assert [e.sequence for e in exchanges(read_log(recorder.path))] == [3]


def test_a_file_replaced_by_another_is_reported_and_the_other_left_alone(
    tmp_path: Path, caplog
) -> None:
    recorder = make_recorder(tmp_path / "logs")
    recorder.record(exchange(1))
    first = recorder.path
    other = tmp_path / "other.mcap"
    other.write_bytes(b"someone else's file")
    other.replace(first)
    with caplog.at_level(logging.ERROR, logger="twinarm.log"):
        recorder.record(exchange(2))
    recorder.close()
    (message,) = lost_file_errors(caplog)
    assert f"LOG FILE LOST: {str(first)!r} was deleted (link count 0) while" in message
    assert first.read_bytes() == b"someone else's file"
    assert [e.sequence for e in exchanges(read_log(recorder.path))] == [2]


def test_a_file_hard_linked_elsewhere_then_replaced_is_reported_as_replaced(
    tmp_path: Path, caplog
) -> None:
    recorder = make_recorder(tmp_path / "logs")
    recorder.record(exchange(1))
    first = recorder.path
    os.link(first, tmp_path / "kept.mcap")  # the open file keeps a name: its link count is 1
    replacement = tmp_path / "replacement"
    replacement.write_bytes(b"x")
    replacement.replace(first)
    with caplog.at_level(logging.ERROR, logger="twinarm.log"):
        recorder.record(exchange(2))
    recorder.close()
    assert "was replaced by another file while" in lost_file_errors(caplog)[0]
    assert [e.sequence for e in exchanges(read_log(tmp_path / "kept.mcap"))] == [1]


def test_a_file_deleted_after_the_last_exchange_is_reported_at_close(
    tmp_path: Path, caplog
) -> None:
    recorder = make_recorder(tmp_path / "logs")
    recorder.record(exchange(1))
    recorder.path.unlink()
    with caplog.at_level(logging.ERROR, logger="twinarm.log"):
        recorder.close()
    assert lost_file_errors(caplog) == [
        f"LOG FILE LOST: {str(recorder.path)!r} was deleted (link count 0) while it was being "
        "written; the 1 exchanges written to it are not in the log folder"
    ]


# --- resuming ---------------------------------------------------------------------------------

RETRY_S = 0.05
"""The retry interval of the resumption tests, s."""


def capped_recorder(folder: Path, cap: int) -> Recorder:
    return Recorder(
        folder,
        run_info(MODEL, "twinarm", "9.9.9", "0.1.0", 4096),
        max_folder_bytes=cap,
        retry_interval_s=RETRY_S,
    )


def big_exchange(sequence: int) -> Exchange:
    """An exchange with a 4000-byte reply that does not compress (seeded random bytes)."""
    reply = random.Random(sequence).randbytes(4000)
    return Exchange("plan", sequence, b"{}", JSON, 1, reply, JSON, True, 2)


def resumed_messages(caplog) -> list[str]:
    return [r.getMessage() for r in caplog.records if r.getMessage().startswith("LOG RESUMED")]


class Feed:
    """Records :func:`big_exchange` exchanges numbered 1, 2, ...: ``sequence`` is the last."""

    def __init__(self, recorder: Recorder) -> None:
        self.recorder, self.sequence = recorder, 0

    def __call__(self) -> bool:
        self.sequence += 1
        return self.recorder.record(big_exchange(self.sequence))

    def until_stopped(self) -> int:
        while self():
            pass
        return self.sequence


def test_after_the_cap_logging_resumes_when_files_are_removed(tmp_path: Path, caplog) -> None:
    folder = tmp_path / "logs"
    recorder = capped_recorder(folder, 60_000)
    feed = Feed(recorder)
    stopped_at, reason = feed.until_stopped(), recorder.stopped
    assert reason == f"the log folder {str(folder)!r} reached its cap of 60000 bytes"
    time.sleep(2 * RETRY_S)
    assert not feed()  # still full
    for path in folder.glob("*.mcap"):
        path.unlink()
    with caplog.at_level(logging.WARNING, logger="twinarm.log"):
        assert not feed()  # not retried yet: the last try was less than RETRY_S ago
        time.sleep(2 * RETRY_S)
        assert feed()
        assert feed()
    recorder.close()
    assert recorder.stopped is None
    assert resumed_messages(caplog) == [
        f"LOG RESUMED in {str(recorder.path)!r}: 3 exchanges were served without a log since "
        f"it stopped ({reason})"
    ]
    contents = read_log(recorder.path)
    assert contents.complete and json.loads(contents.model_document) == MODEL
    assert [e.sequence for e in exchanges(contents)] == [stopped_at + 3, stopped_at + 4]


def test_after_the_cap_logging_stays_off_until_the_folder_is_below_the_resume_mark(
    tmp_path: Path,
) -> None:
    folder = tmp_path / "logs"
    cap = 60_000
    recorder = capped_recorder(folder, cap)
    feed = Feed(recorder)
    feed.until_stopped()
    (full,) = folder.glob("*.mcap")
    with open(full, "r+b") as stream:  # the folder just above the resume mark
        stream.truncate(int(RESUME_BELOW_CAP * cap) - 10_000)
    filler = folder / "twinarm-notes.mcap"  # counts towards the cap: not the recorder's
    filler.write_bytes(bytes(5_000))
    time.sleep(2 * RETRY_S)
    assert not feed()
    filler.unlink()
    full.unlink()
    time.sleep(2 * RETRY_S)
    assert feed()
    recorder.close()


def test_after_a_failed_write_logging_resumes_in_a_new_file(tmp_path: Path, caplog) -> None:
    """A write past RLIMIT_FSIZE fails with EFBIG (Python ignores SIGXFSZ), as on a full disk;
    the next file starts empty, so it can be written."""
    import resource

    folder = tmp_path / "logs"
    recorder = capped_recorder(folder, 1 << 30)
    feed = Feed(recorder)
    first = recorder.path
    limit = first.stat().st_size + 30_000
    previous = resource.getrlimit(resource.RLIMIT_FSIZE)
    try:
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, previous[1]))
        feed.until_stopped()
    finally:
        resource.setrlimit(resource.RLIMIT_FSIZE, previous)
    assert recorder.stopped == f"writing {str(first)!r} failed: [Errno 27] File too large"
    with caplog.at_level(logging.WARNING, logger="twinarm.log"):
        time.sleep(2 * RETRY_S)
        assert feed()
    recorder.close()
    assert resumed_messages(caplog) == [
        f"LOG RESUMED in {str(recorder.path)!r}: 1 exchanges were served without a log since "
        f"it stopped (writing {str(first)!r} failed: [Errno 27] File too large)"
    ]
    assert recorder.paths == [first, recorder.path]
    assert [e.sequence for e in exchanges(read_log(recorder.path))] == [feed.sequence]
    assert not read_log(first).complete  # cut short: `twinarm log recover` completes it


# --- retention --------------------------------------------------------------------------------


def test_retention_deletes_the_oldest_finished_own_files_only(tmp_path: Path) -> None:
    folder = tmp_path / "logs"
    folder.mkdir()
    foreign = folder / "twinarm-recovered.mcap"  # not of the service's naming
    foreign.write_bytes(bytes(50_000))
    cut_short = folder / "twinarm-20200101T000000Z-1-0001.mcap"  # an earlier run's crash
    cut_short.write_bytes(b"\x89MCAP0\r\n" + bytes(30_000))
    os.utime(foreign, (1, 1))
    os.utime(cut_short, (1, 1))
    keep = 100_000
    recorder = Recorder(
        folder,
        run_info(MODEL, "twinarm", "9.9.9", "0.1.0", 4096),
        rotate_bytes=20_000,
        keep_bytes=keep,
    )
    for sequence in range(1, 61):
        assert recorder.record(big_exchange(sequence))
        own = [p for p in folder.glob("*.mcap") if p not in (foreign, cut_short)]
        assert recorder.path in own
    recorder.close()
    assert foreign.exists() and cut_short.exists()
    left = sorted(p for p in folder.glob("*.mcap") if p not in (foreign, cut_short))
    assert recorder.paths[0] not in left and left == recorder.paths[-len(left) :]
    own_total = sum(p.stat().st_size for p in left) + cut_short.stat().st_size
    assert own_total <= keep
    assert own_total > keep - max(p.stat().st_size for p in left)  # no more deleted than due
    sequences = [e.sequence for p in left for e in exchanges(read_log(p))]
    assert sequences == list(range(sequences[0], 61))
