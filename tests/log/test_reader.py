"""Reading cut-short logs, recovering them into complete indexed files, and summarising them."""

from __future__ import annotations

from pathlib import Path

import pytest
from mcap.reader import make_reader
from twinarm.log.reader import exchanges, format_summary, read_log, recover, summarize
from twinarm.log.recorder import Exchange, Recorder, run_info
from twinarm.planner import preset
from twinarm.schemas._codec import JSON, MSGPACK, encode
from twinarm.schemas.messages import SCHEMA_VERSION


def error_payload(code: str, encoding: str) -> bytes:
    return encode(
        {"schema_version": 1, "id": None, "code": code, "message": "m", "detail": {}}, encoding
    )


@pytest.fixture
def log(tmp_path: Path) -> Path:
    info = run_info(preset().to_document(), "twinarm", "1.2.3", "0.1.0", 65536)
    with Recorder(tmp_path / "logs", info) as recorder:
        for sequence in range(1, 7):
            ok = sequence % 3 != 0
            encoding = JSON if sequence % 2 else MSGPACK
            reply = b"ok" if ok else error_payload("INVALID_INPUT", encoding)
            recorder.record(
                Exchange(
                    "plan", sequence, b"{}", encoding, sequence, reply, encoding, ok, sequence + 1
                )
            )
        recorder.record(Exchange("model", 7, b"", JSON, 7, b"{}", JSON, True, 8))
    return recorder.path


def test_info_summarises_a_log(log: Path) -> None:
    summary = summarize(read_log(log))
    assert summary["complete"] is True
    assert summary["queries"] == {
        "plan": {"total": 6, "errors": 2, "replies": 4},
        "model": {"total": 1, "replies": 1},
    }
    assert summary["error_codes"] == {"INVALID_INPUT": 2}
    assert summary["request_encodings"] == {JSON: 4, MSGPACK: 3}
    assert summary["model"] == "dual-iiwa14"
    text = format_summary(summary)
    assert "plan      6 queries (errors 2, replies 4)" in text
    assert "errors    INVALID_INPUT 2" in text
    assert (
        f"twinarm 1.2.3, schema {SCHEMA_VERSION}, planner 0.1.0, namespace 'twinarm', model "
        "'dual-iiwa14'" in text
    )
    assert "VERSION" not in text  # written by this contract version


def cut(path: Path, size: int, target: Path) -> Path:
    """``target`` holding the first ``size`` bytes of ``path``."""
    target.write_bytes(path.read_bytes()[:size])
    return target


@pytest.mark.parametrize("missing", [1, 4, 7])
def test_a_log_cut_inside_its_closing_magic_is_not_complete(
    log: Path, tmp_path: Path, missing: int
) -> None:
    """The footer record is whole, the 8 magic bytes after it are not: the file is torn."""
    contents = read_log(cut(log, log.stat().st_size - missing, tmp_path / "cut.mcap"))
    assert not contents.complete and contents.error
    assert exchanges(contents) == exchanges(read_log(log))


def test_a_cut_short_log_gives_back_every_whole_record(log: Path, tmp_path: Path) -> None:
    whole = exchanges(read_log(log))
    data = log.read_bytes()
    counts = set()
    for size in range(0, len(data) - 1, 173):  # cuts everywhere: header, records, summary
        target = tmp_path / "cut.mcap"
        target.write_bytes(data[:size])
        contents = read_log(target)
        assert not contents.complete and contents.error
        got = exchanges(contents)
        assert got[:-1] == whole[: max(len(got) - 1, 0)]
        if got and got[-1].reply is not None:
            assert got[-1] == whole[len(got) - 1]
        counts.add(len(got))
    assert counts == set(range(len(whole) + 1))


def test_recover_rewrites_a_cut_short_log_into_an_indexed_one(log: Path, tmp_path: Path) -> None:
    broken = cut(log, int(log.stat().st_size * 0.8), tmp_path / "broken.mcap")
    streamed = read_log(broken)
    fixed = tmp_path / "fixed.mcap"
    result = recover(broken, fixed)
    assert (result.messages, result.source_complete) == (len(streamed.messages), False)
    with open(fixed, "rb") as stream:
        reader = make_reader(stream)
        indexed = [
            (c.topic, m.sequence, m.data, m.log_time, m.publish_time)
            for _, c, m in reader.iter_messages(log_time_order=False)
        ]
        summary = reader.get_summary()
    assert indexed == [
        (c.topic, m.sequence, m.data, m.log_time, m.publish_time) for c, m in streamed.messages
    ]
    assert summary.statistics.message_count == len(streamed.messages)
    again = read_log(fixed)
    assert again.complete and again.run == streamed.run
    assert again.model_document == streamed.model_document
    assert exchanges(again) == exchanges(streamed)


def test_recover_refuses_to_overwrite(log: Path, tmp_path: Path) -> None:
    target = tmp_path / "exists.mcap"
    target.write_bytes(b"keep")
    with pytest.raises(FileExistsError):
        recover(log, target)
    assert target.read_bytes() == b"keep"


HOSTILE = "\x1b]0;owned\x07\x1b[2J\u202e"
"""A terminal title change, a screen wipe and a right-to-left override."""
ESCAPED = "\\x1b]0;owned\\x07\\x1b[2J\\u202e"


def terminal_safe(text: str) -> bool:
    """No character of ``text`` but printable ones and line ends."""
    return all(char.isprintable() or char == "\n" for char in text)


@pytest.fixture
def hostile_log(tmp_path: Path) -> Path:
    """A real log whose every text field holds :data:`HOSTILE`: a client's encoding string and
    error code, and (a log is a file anyone may hand over) its run metadata, model name, topic
    and stop reason."""
    from mcap.writer import CompressionType, Writer

    model = {**preset().to_document(), "name": "arms" + HOSTILE}
    info = run_info(model, "ns" + HOSTILE, "1" + HOSTILE, "0" + HOSTILE, 65536)
    folder = tmp_path / "logs"
    with Recorder(folder, info) as recorder:
        refusal = error_payload("CODE" + HOSTILE, JSON)
        recorder.record(Exchange("plan", 1, b"{}", HOSTILE, 1, refusal, JSON, False, 2))
        recorder.record(Exchange("plan", 2, b"{}", JSON, 3, b"{}", JSON, True, 4))
    path = tmp_path / f"run{HOSTILE}.mcap"
    contents = read_log(recorder.path)
    with open(path, "wb") as stream:  # the same records, and a foreign topic and a stop
        writer = Writer(stream, compression=CompressionType.NONE)
        writer.start(profile="twinarm" + HOSTILE, library="x")
        for name, metadata in contents.metadata.items():
            writer.add_metadata(name, metadata)
        writer.add_metadata(
            "twinarm.log_stopped", {"reason": "full" + HOSTILE, "first_unlogged_sequence": "3"}
        )
        for attachment in contents.attachments.values():
            writer.add_attachment(0, 0, attachment.name, attachment.media_type, attachment.data)
        ids = {}
        for channel, message in contents.messages:
            if channel.id not in ids:
                ids[channel.id] = writer.register_channel(
                    channel.topic, channel.message_encoding, 0
                )
            writer.add_message(ids[channel.id], message.log_time, message.data, 0, message.sequence)
        other = writer.register_channel("topic" + HOSTILE, "json", 0)
        writer.add_message(other, 5, b"{}", 5)
        writer.finish()
    return path


def test_info_escapes_every_text_a_log_holds(hostile_log: Path) -> None:
    summary = summarize(read_log(hostile_log))
    assert summary["request_encodings"] == {HOSTILE: 1, JSON: 1}  # the summary keeps the text
    assert summary["error_codes"] == {"CODE" + HOSTILE: 1}
    text = format_summary(summary)
    assert terminal_safe(text)
    for shown in (
        f"file      run{ESCAPED}.mcap",
        f"twinarm 1{ESCAPED}, schema {SCHEMA_VERSION}, planner 0{ESCAPED}, "
        f"namespace 'ns{ESCAPED}', "
        f"model 'arms{ESCAPED}'",
        f"errors    CODE{ESCAPED} 1",
        f"encodings {ESCAPED} 1, application/json 1",
        f"STOPPED   logging stopped before query 3: full{ESCAPED}",
    ):
        assert shown in text
