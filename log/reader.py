"""Reading, summarising and recovering the service's MCAP logs.

A log is read as a stream (:class:`mcap.stream_reader.StreamReader`), never through its index,
so that a file a crash cut short still gives back every whole record before the torn tail.
:func:`recover` rewrites such a file into a complete, indexed one.
"""

from __future__ import annotations

import datetime as dt
import struct
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from mcap import records
from mcap.exceptions import McapError
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer
from twinarm.schemas._codec import JSON, codec
from twinarm.schemas._text import printable
from twinarm.schemas.messages import SCHEMA_VERSION

from .recorder import (
    DIGEST_ROLE,
    INDEX_TYPES,
    KINDS,
    METADATA_NAME,
    MODEL_ATTACHMENT,
    PROFILE,
    STOPPED_METADATA_NAME,
    WIRE_ENCODINGS,
)


@dataclass
class LogContents:
    """Every whole record of an MCAP file, in file order.

    Attributes:
        path: the file.
        profile, library: from the header.
        schemas, channels: by id.
        messages: ``(channel, message)`` pairs in file order.
        metadata: metadata records by name.
        attachments: attachment records by name.
        complete: True if the file ended with a footer and its closing magic.
        error: why reading stopped early (``None`` for a complete file).
    """

    path: Path
    profile: str = ""
    library: str = ""
    schemas: dict[int, records.Schema] = field(default_factory=dict)
    channels: dict[int, records.Channel] = field(default_factory=dict)
    messages: list[tuple[records.Channel, records.Message]] = field(default_factory=list)
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    attachments: dict[str, records.Attachment] = field(default_factory=dict)
    complete: bool = False
    error: str | None = None

    @property
    def run(self) -> dict[str, str]:
        """The ``twinarm`` metadata (service, planner, schema versions, namespace, run id)."""
        return self.metadata.get(METADATA_NAME, {})

    @property
    def model_document(self) -> bytes | None:
        """The served model document (JSON bytes), if the file has it."""
        attachment = self.attachments.get(MODEL_ATTACHMENT)
        return bytes(attachment.data) if attachment else None


@dataclass(frozen=True)
class LoggedExchange:
    """A query and its answer as read back from a log (see ``recorder.Exchange``).

    ``reply`` is ``None`` when the log ends between the two records (it cannot after a flush,
    but a foreign or damaged file may). A request over the payload limit was logged as its
    digest (``request_digest``: size, sha256, head, encoding; ``request`` is then empty).
    """

    kind: str
    sequence: int
    request: bytes
    request_encoding: str
    received_ns: int
    reply: bytes | None
    reply_encoding: str | None
    ok: bool | None
    sent_ns: int | None
    request_digest: dict[str, Any] | None = None


def read_log(path: str | Path) -> LogContents:
    """Read every whole record of ``path``; stops quietly at a torn tail (see ``error``)."""
    contents = LogContents(Path(path))
    with open(path, "rb") as stream:
        try:
            for record in StreamReader(stream, validate_crcs=True).records:
                _take(contents, record)
        except (McapError, ValueError, EOFError, OSError, struct.error) as error:
            contents.error = f"{type(error).__name__}: {error}".rstrip(": ")
            contents.complete = False  # a footer read, but its closing magic cut short
    if contents.error is None and not contents.complete:
        contents.error = "no footer"
    return contents


def _take(contents: LogContents, record: records.McapRecord) -> None:
    if isinstance(record, records.Header):
        contents.profile, contents.library = record.profile, record.library
    elif isinstance(record, records.Schema):
        contents.schemas[record.id] = record
    elif isinstance(record, records.Channel):
        contents.channels[record.id] = record
    elif isinstance(record, records.Message):
        contents.messages.append((contents.channels[record.channel_id], record))
    elif isinstance(record, records.Metadata):
        contents.metadata[record.name] = dict(record.metadata)
    elif isinstance(record, records.Attachment):
        contents.attachments[record.name] = record
    elif isinstance(record, records.Footer):
        contents.complete = True


def exchanges(contents: LogContents) -> list[LoggedExchange]:
    """The logged queries in arrival order, each paired with its reply or error."""
    pending: dict[tuple[str, int], LoggedExchange] = {}
    order: list[tuple[str, int]] = []
    for channel, message in contents.messages:
        kind, _, role = channel.topic.partition("/")
        if kind not in KINDS:
            continue
        key = (kind, message.sequence)
        encoding = WIRE_ENCODINGS.get(channel.message_encoding, channel.message_encoding)
        if role == "request":
            pending[key] = LoggedExchange(
                kind=kind,
                sequence=message.sequence,
                request=bytes(message.data),
                request_encoding=encoding,
                received_ns=message.publish_time,
                reply=None,
                reply_encoding=None,
                ok=None,
                sent_ns=None,
            )
            order.append(key)
        elif role == DIGEST_ROLE:
            digest = _digest(bytes(message.data))
            pending[key] = LoggedExchange(
                kind=kind,
                sequence=message.sequence,
                request=b"",
                request_encoding=str(digest.get("encoding", "")),
                received_ns=message.publish_time,
                reply=None,
                reply_encoding=None,
                ok=None,
                sent_ns=None,
                request_digest=digest,
            )
            order.append(key)
        elif key in pending and role in ("reply", "error"):
            request = pending[key]
            pending[key] = LoggedExchange(
                kind=request.kind,
                sequence=request.sequence,
                request=request.request,
                request_encoding=request.request_encoding,
                received_ns=request.received_ns,
                reply=bytes(message.data),
                reply_encoding=encoding,
                ok=role == "reply",
                sent_ns=message.publish_time,
                request_digest=request.request_digest,
            )
    return [pending[key] for key in order]


def _digest(data: bytes) -> dict[str, Any]:
    try:
        value = codec(JSON).decode_untyped(data)
    except ValueError:
        return {}
    return value if isinstance(value, dict) else {}


def error_code(exchange: LoggedExchange) -> str | None:
    """The code of a logged error reply (``None`` for a reply or an unreadable error)."""
    if exchange.ok is not False or exchange.reply is None or exchange.reply_encoding is None:
        return None
    try:
        value = codec(exchange.reply_encoding).decode_untyped(exchange.reply)
    except (ValueError, KeyError):
        return None
    return value.get("code") if isinstance(value, dict) else None


# --- info -------------------------------------------------------------------------------------


def other_contract_version(run: dict[str, str]) -> str | None:
    """The contract version (``schema_version``) a run's metadata names when it is not this
    one's; ``None`` when it is this one or is not named."""
    logged = run.get("schema_version")
    return None if logged is None or logged == str(SCHEMA_VERSION) else logged


ALWAYS_SUMMARIZED = ("plan", "model")
"""The kinds a summary counts even when the log has none of them."""


def summarize(contents: LogContents) -> dict[str, Any]:
    """A JSON-compatible summary of a log: state, run, time span, queries, codes, encodings."""
    logged = exchanges(contents)
    times = [message.log_time for _, message in contents.messages]
    per_kind: dict[str, Counter[str]] = {kind: Counter() for kind in KINDS}
    for exchange in logged:
        outcome = {True: "replies", False: "errors", None: "unanswered"}[exchange.ok]
        per_kind[exchange.kind][outcome] += 1
    return {
        "file": contents.path.name,
        "size_bytes": contents.path.stat().st_size,
        "complete": contents.complete,
        "error": contents.error,
        "logging_stopped": contents.metadata.get(STOPPED_METADATA_NAME),
        "profile": contents.profile,
        "run": contents.run,
        "model": _model_name(contents),
        "start": _iso(min(times)) if times else None,
        "end": _iso(max(times)) if times else None,
        "duration_s": (max(times) - min(times)) / 1e9 if times else 0.0,
        "queries": {
            kind: {"total": sum(counts.values()), **dict(sorted(counts.items()))}
            for kind, counts in per_kind.items()
            if counts or kind in ALWAYS_SUMMARIZED  # ik only in a log that has some
        },
        "error_codes": dict(
            sorted(Counter(code for code in map(error_code, logged) if code).items())
        ),
        "request_encodings": dict(sorted(Counter(e.request_encoding for e in logged).items())),
        "requests_logged_as_digest": sum(e.request_digest is not None for e in logged),
        "topics": dict(sorted(Counter(ch.topic for ch, _ in contents.messages).items())),
    }


def format_summary(summary: dict[str, Any]) -> str:
    """The summary as readable lines. Every text in it comes from the log, which a client's
    query wrote (an encoding string, say): each is escaped (:func:`shown`), so that no control
    character of a log reaches a terminal."""
    summary = shown(summary)
    run = summary["run"]
    state = "complete" if summary["complete"] else f"INCOMPLETE ({summary['error']})"
    lines = [
        f"file      {summary['file']} ({summary['size_bytes']} bytes, {state})",
        f"service   twinarm {run.get('service_version', '?')}, schema "
        f"{run.get('schema_version', '?')}, planner {run.get('planner_version', '?')}, "
        f"namespace '{run.get('namespace', '?')}', model {_quoted(summary['model'])}",
        f"time      {summary['start']} .. {summary['end']} ({summary['duration_s']:.3f} s)",
    ]
    for kind, counts in summary["queries"].items():
        rest = ", ".join(f"{k} {v}" for k, v in counts.items() if k != "total")
        lines.append(f"{kind:<9} {counts['total']} queries" + (f" ({rest})" if rest else ""))
    codes = ", ".join(f"{k} {v}" for k, v in summary["error_codes"].items()) or "none"
    encodings = ", ".join(f"{k} {v}" for k, v in summary["request_encodings"].items()) or "none"
    lines += [f"errors    {codes}", f"encodings {encodings}"]
    if summary["requests_logged_as_digest"]:
        lines.append(
            f"digests   {summary['requests_logged_as_digest']} oversized requests "
            "logged as size, SHA-256 and first bytes"
        )
    other = other_contract_version(run)
    if other is not None:
        lines.append(
            f"VERSION   written by contract version {other}, this twinarm speaks "
            f"{SCHEMA_VERSION}: readable, but not replayed (twinarm replay says why)"
        )
    stopped = summary["logging_stopped"]
    if stopped:
        lines.append(
            f"STOPPED   logging stopped before query "
            f"{stopped.get('first_unlogged_sequence', '?')}: {stopped.get('reason')}"
        )
    return "\n".join(lines)


def _quoted(text: str | None) -> str:
    return "None" if text is None else f"'{text}'"


def shown(value: Any) -> Any:
    """``value`` with every string in it (mapping keys included) made safe for a terminal by
    :func:`~twinarm.schemas._text.printable`; other values as they are."""
    if isinstance(value, str):
        return printable(value)
    if isinstance(value, dict):
        return {shown(key): shown(item) for key, item in value.items()}
    if isinstance(value, list | tuple):
        return [shown(item) for item in value]
    return value


def _model_name(contents: LogContents) -> str | None:
    document = contents.model_document
    if document is None:
        return None
    try:
        return codec(JSON).decode_untyped(document).get("name")
    except (ValueError, AttributeError):
        return None


def _iso(ns: int) -> str:
    moment = dt.datetime.fromtimestamp(ns / 1e9, tz=dt.UTC)
    return moment.isoformat(timespec="milliseconds").replace("+00:00", "Z")


# --- recover ----------------------------------------------------------------------------------


@dataclass(frozen=True)
class Recovery:
    """What :func:`recover` wrote: message count and whether the source was cut short."""

    messages: int
    source_complete: bool
    source_error: str | None


def recover(source: str | Path, target: str | Path) -> Recovery:
    """Rewrite every whole record of ``source`` into ``target``, a complete indexed MCAP file.

    Schemas, channels, metadata, attachments and messages (with their times and sequences)
    are kept; ids are renumbered as the new writer assigns them. Refuses to overwrite.
    """
    contents = read_log(source)
    write_log(contents, target)
    return Recovery(
        messages=len(contents.messages),
        source_complete=contents.complete,
        source_error=contents.error,
    )


def write_log(contents: LogContents, target: str | Path) -> None:
    """Write ``contents`` as a complete, indexed MCAP file ``target`` (which must not exist)."""
    with open(target, "xb") as stream:
        writer = Writer(stream, compression=CompressionType.NONE, index_types=INDEX_TYPES)
        writer.start(profile=contents.profile or PROFILE, library=contents.library)
        for name, metadata in contents.metadata.items():
            writer.add_metadata(name, metadata)
        for attachment in contents.attachments.values():
            writer.add_attachment(
                attachment.create_time,
                attachment.log_time,
                attachment.name,
                attachment.media_type,
                bytes(attachment.data),
            )
        schema_ids = {
            old: writer.register_schema(s.name, s.encoding, bytes(s.data))
            for old, s in contents.schemas.items()
        }
        channel_ids = {
            old: writer.register_channel(
                c.topic, c.message_encoding, schema_ids.get(c.schema_id, 0), dict(c.metadata)
            )
            for old, c in contents.channels.items()
        }
        for channel, message in contents.messages:
            writer.add_message(
                channel_ids[channel.id],
                message.log_time,
                bytes(message.data),
                message.publish_time,
                message.sequence,
            )
        writer.finish()


__all__ = [
    "LogContents",
    "LoggedExchange",
    "Recovery",
    "error_code",
    "exchanges",
    "format_summary",
    "other_contract_version",
    "read_log",
    "recover",
    "shown",
    "summarize",
    "write_log",
]
