"""The MCAP log of a service run: every query and its reply or error, as the bytes on the wire.

One run writes ``twinarm-<UTC start>-<pid>-<index>.mcap`` files in a folder, a new one whenever
the current file has grown past the rotation size. Each file is self-contained: it starts with
a ``twinarm`` metadata record (service, schema and planner versions, namespace, run id) and the
served model document as the ``model.json`` attachment, so that any one file replays alone.

Per query, two messages share the MCAP ``sequence`` (the query's number in the run): the request
on ``<kind>/request`` and the reply on ``<kind>/reply`` or the error on ``<kind>/error``
(``kind`` is ``plan`` or ``model``). ``publish_time`` is when the query arrived (request) or when
the reply left (reply/error); ``log_time`` is when the record was written; both ns since the Unix
epoch. Both records are flushed to the file (``Writer.flush``) before the reply is sent, so a
client never holds a reply that a crash could take out of the log. No compression: zstd puts
~10 ms spikes on the write that closes a chunk.

A request larger than the run's payload limit (refused with ``PAYLOAD_TOO_LARGE``) is not
written as it is: a ``<kind>/request_digest`` record (:class:`PayloadDigest`: its size, SHA-256
and first :data:`DIGEST_HEAD_BYTES` bytes) stands in for it, so refused requests cannot fill
the disk.

The folder has a cap (``max_folder_bytes``, every ``twinarm-*.mcap`` file in it, earlier runs
included). Logging stops, and the recorder says why in :attr:`Recorder.stopped`, when the next
exchange would take the folder past the cap (the current file is then finished, complete and
indexed, with a ``twinarm.log_stopped`` metadata record saying why and from which query on), or
when a write fails (a full disk: the file is closed as far as it can be, and ``twinarm log
recover`` completes it). The recorder never deletes a file. What to do then is the service's
decision: it keeps serving and reports it (see ``twinarm.service.server``).
"""

from __future__ import annotations

import base64
import contextlib
import hashlib
import os
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

import msgspec
from mcap.writer import CompressionType, IndexType, Writer
from twinarm.schemas.codec import JSON, MSGPACK
from twinarm.schemas.generate import load_schema_bytes
from twinarm.schemas.messages import SCHEMA_VERSION

PROFILE = "twinarm"
METADATA_NAME = "twinarm"
STOPPED_METADATA_NAME = "twinarm.log_stopped"
"""Metadata record that ends a file where logging stopped at the folder's cap."""
FILE_PATTERN = "twinarm-*.mcap"
"""The log files of a folder that count towards its cap."""
MODEL_ATTACHMENT = "model.json"
SCHEMA_ENCODING = "jsonschema"
MCAP_ENCODINGS = {JSON: "json", MSGPACK: "msgpack"}
"""MCAP message encoding of each wire encoding (other declared encodings are kept as they are)."""
WIRE_ENCODINGS = {value: key for key, value in MCAP_ENCODINGS.items()}

KINDS = ("plan", "model")
SCHEMAS = {  # (kind, role) -> (schema name, schema file stem); requests of model carry no schema
    ("plan", "request"): ("twinarm.PlanRequest", "plan_request"),
    ("plan", "reply"): ("twinarm.PlanReply", "plan_reply"),
    ("plan", "error"): ("twinarm.ErrorReply", "error_reply"),
    ("model", "reply"): ("twinarm.ModelDocument", "model"),
    ("model", "error"): ("twinarm.ErrorReply", "error_reply"),
}

INDEX_TYPES = IndexType.ALL
"""Chunk, message, attachment and metadata indexes: an indexed reader finds everything."""

DEFAULT_ROTATE_BYTES = 64 * 1024 * 1024
"""Size, bytes, past which the recorder starts a new file."""
DIGEST_ROLE = "request_digest"
"""Role (topic ``<kind>/request_digest``) of the record standing in for an oversized request."""
DIGEST_SCHEMA_NAME = "twinarm.PayloadDigest"
DIGEST_HEAD_BYTES = 256
"""Leading bytes of an oversized request kept in its digest record."""
RECORD_OVERHEAD_BYTES = 256
"""Most bytes an exchange adds to a file besides its two payloads (message headers, the chunk
and message index records its flush writes; measured ~180)."""
SUMMARY_BYTES_PER_EXCHANGE = 128
"""Most bytes an exchange adds to the file's closing summary (its chunk index; measured ~99)."""
SUMMARY_FIXED_BYTES = 16 * 1024
"""Allowance, bytes, for the rest of a file's closing summary (schemas, channels, statistics,
metadata and attachment indexes, footer)."""


class PayloadDigest(msgspec.Struct, forbid_unknown_fields=True, kw_only=True):
    """What the log keeps of a request over the payload limit.

    Attributes:
        size: the payload's size, bytes.
        sha256: its SHA-256, hex.
        head: its first :data:`DIGEST_HEAD_BYTES` bytes (or fewer), base64.
        encoding: the MIME type it was read as (or declared).
    """

    size: int
    sha256: str
    head: str
    encoding: str


def payload_digest(payload: bytes, encoding: str) -> PayloadDigest:
    """The :class:`PayloadDigest` of ``payload``."""
    return PayloadDigest(
        size=len(payload),
        sha256=hashlib.sha256(payload).hexdigest(),
        head=base64.b64encode(payload[:DIGEST_HEAD_BYTES]).decode("ascii"),
        encoding=encoding,
    )


def topic(kind: str, role: str) -> str:
    """The MCAP topic of a ``kind`` (plan, model) and ``role`` (request, reply, error)."""
    return f"{kind}/{role}"


@dataclass(frozen=True)
class Exchange:
    """One query and its answer, as they crossed the wire.

    Attributes:
        kind: ``"plan"`` or ``"model"``.
        sequence: the query's number in the run (1, 2, ...).
        request: the query's payload bytes (empty if none).
        request_encoding: MIME type the payload was read as (or the declared one if refused).
        received_ns: arrival time, ns since the Unix epoch.
        reply: the reply or error payload bytes.
        reply_encoding: MIME type of ``reply``.
        ok: True for a reply, False for an error reply.
        sent_ns: time the reply left, ns since the Unix epoch.
    """

    kind: str
    sequence: int
    request: bytes
    request_encoding: str
    received_ns: int
    reply: bytes
    reply_encoding: str
    ok: bool
    sent_ns: int


@dataclass(frozen=True)
class RunInfo:
    """What every file of a run records about it.

    Attributes:
        service_version: version of the twinarm service.
        planner_version: version of the planner.
        namespace: the Zenoh namespace served.
        model_document: the model document served, as JSON bytes.
        model_name: the model's name.
        max_payload: the service's payload limit, bytes (so that a replay refuses the same);
            a request over it is logged as a :class:`PayloadDigest`.
        max_reply: the service's plan reply limit, bytes (0: not recorded).
    """

    service_version: str
    planner_version: str
    namespace: str
    model_document: bytes
    model_name: str
    max_payload: int
    max_reply: int = 0


class Recorder:
    """Writes :class:`Exchange` records to rotated MCAP files in ``folder`` (thread-safe).

    Args:
        folder: where the files go (created if missing).
        run: what the files record about the run.
        rotate_bytes: size past which a new file is started.
        max_folder_bytes: cap of the folder's ``twinarm-*.mcap`` files, bytes (``None``: none).
    """

    def __init__(
        self,
        folder: str | Path,
        run: RunInfo,
        rotate_bytes: int = DEFAULT_ROTATE_BYTES,
        max_folder_bytes: int | None = None,
    ) -> None:
        if rotate_bytes <= 0:
            raise ValueError(f"rotate_bytes must be positive, got {rotate_bytes}")
        self.folder = Path(folder)
        self.folder.mkdir(parents=True, exist_ok=True)
        self.run = run
        self.rotate_bytes = rotate_bytes
        self.max_folder_bytes = max_folder_bytes
        self.run_id = time.strftime("%Y%m%dT%H%M%SZ", time.gmtime()) + f"-{os.getpid()}"
        self.paths: list[Path] = []
        self.stopped: str | None = None
        """Why logging stopped (``None`` while it goes on)."""
        self._lock = threading.Lock()
        self._stream: IO[bytes] | None = None
        self._writer: Writer | None = None
        self._channels: dict[tuple[str, str], int] = {}
        self._schemas: dict[str, int] = {}
        self._closed = False
        self._earlier_bytes = folder_bytes(self.folder)
        self._exchanges_in_file = 0
        self._open_next()

    @property
    def path(self) -> Path:
        """The file being written (or the last one written)."""
        return self.paths[-1]

    @property
    def logging(self) -> bool:
        """True while records are written (not closed, not stopped)."""
        return not self._closed and self.stopped is None

    def record(self, exchange: Exchange) -> bool:
        """Write both records of ``exchange`` and flush them to the file; rotate if due.

        Returns False, writing nothing, once logging has stopped (see :attr:`stopped`): at
        the folder's cap, or after a failed write. Raises ``RuntimeError`` once closed.
        """
        with self._lock:
            if self._closed:
                raise RuntimeError("the recorder is closed")
            request = self._request_record(exchange)
            if not self._room_for(len(request[2]) + len(exchange.reply), exchange.sequence):
                return False
            role = "reply" if exchange.ok else "error"
            try:
                self._add(
                    exchange.kind,
                    request[0],
                    request[1],
                    request[2],
                    exchange.received_ns,
                    exchange.sequence,
                )
                self._add(
                    exchange.kind,
                    role,
                    exchange.reply_encoding,
                    exchange.reply,
                    exchange.sent_ns,
                    exchange.sequence,
                )
                assert self._writer is not None
                self._writer.flush()
                self._exchanges_in_file += 1
                if self._stream is not None and self._stream.tell() >= self.rotate_bytes:
                    self._finish()
                    self._open_next()
            except OSError as error:
                self._fail(error)
                return False
            return True

    def record_scene(self, messages: list[tuple[int, bytes]]) -> bool:
        """Write ``(time_ns, foxglove.SceneUpdate JSON)`` messages on the ``scene`` channel
        (:mod:`.scene`; ``log_time`` = ``publish_time`` = ``time_ns``) and flush. Returns
        False, writing nothing, once logging has stopped."""
        from . import scene

        with self._lock:
            if self._closed:
                raise RuntimeError("the recorder is closed")
            size = sum(len(data) + RECORD_OVERHEAD_BYTES for _, data in messages)
            if not self._room_for(size, None):
                return False
            assert self._writer is not None
            try:
                key = (scene.TOPIC, scene.MESSAGE_ENCODING)
                if key not in self._channels:
                    if scene.SCHEMA_NAME not in self._schemas:
                        self._schemas[scene.SCHEMA_NAME] = self._writer.register_schema(
                            scene.SCHEMA_NAME, scene.SCHEMA_ENCODING, scene.schema_bytes()
                        )
                    self._channels[key] = self._writer.register_channel(
                        scene.TOPIC,
                        scene.MESSAGE_ENCODING,
                        self._schemas[scene.SCHEMA_NAME],
                        metadata={"kind": "scene"},
                    )
                for time_ns, data in messages:
                    self._writer.add_message(
                        channel_id=self._channels[key],
                        log_time=time_ns,
                        data=data,
                        publish_time=time_ns,
                    )
                self._writer.flush()
            except OSError as error:
                self._fail(error)
                return False
            return True

    def close(self) -> None:
        """Finish the current file (summary, index, footer). Idempotent."""
        with self._lock:
            self._closed = True
            try:
                self._finish()
            except OSError as error:
                self._fail(error)

    def __enter__(self) -> Recorder:
        return self

    def __exit__(self, *_: object) -> None:
        self.close()

    # --- internals ----------------------------------------------------------------------------

    def _request_record(self, exchange: Exchange) -> tuple[str, str, bytes]:
        """Role, wire encoding and bytes of the request's record: the request itself, or its
        :class:`PayloadDigest` (JSON) if it is over the payload limit."""
        if len(exchange.request) <= self.run.max_payload:
            return "request", exchange.request_encoding, exchange.request
        digest = payload_digest(exchange.request, exchange.request_encoding)
        return DIGEST_ROLE, JSON, msgspec.json.encode(digest)

    def _projected_bytes(self, added: int) -> int:
        """The folder's size once ``added`` payload bytes more are written and the file is
        finished."""
        current = self._stream.tell() if self._stream is not None else 0
        return (
            self._earlier_bytes
            + current
            + added
            + RECORD_OVERHEAD_BYTES * 2
            + SUMMARY_BYTES_PER_EXCHANGE * (self._exchanges_in_file + 1)
            + SUMMARY_FIXED_BYTES
        )

    def _room_for(self, added: int, sequence: int | None) -> bool:
        """Whether logging goes on with ``added`` payload bytes more; at the cap, stop."""
        if self.stopped is not None or self._writer is None:
            return False
        if self.max_folder_bytes is None or self._projected_bytes(added) <= self.max_folder_bytes:
            return True
        self._stop_at_cap(sequence)
        return False

    def _stop_at_cap(self, sequence: int | None) -> None:
        reason = (
            f"the log folder {str(self.folder)!r} reached its cap of {self.max_folder_bytes} bytes"
        )
        self.stopped = reason
        assert self._writer is not None
        try:
            self._writer.add_metadata(
                STOPPED_METADATA_NAME,
                {
                    "reason": reason,
                    "first_unlogged_sequence": str(sequence or ""),
                    "time_ns": str(time.time_ns()),
                },
            )
            self._finish()
        except OSError as error:
            self._fail(error)

    def _fail(self, error: OSError) -> None:
        """A write failed (a full disk): stop logging, close the file as far as possible."""
        where = self.paths[-1] if self.paths else self.folder
        self.stopped = self.stopped or f"writing {str(where)!r} failed: {error}"
        self._writer = None
        if self._stream is not None:
            with contextlib.suppress(OSError):  # cut short: `twinarm log recover` completes it
                self._stream.close()
            self._stream = None

    def _open_next(self) -> None:
        path = self.folder / f"twinarm-{self.run_id}-{len(self.paths) + 1:04d}.mcap"
        if self.max_folder_bytes is not None and (
            self._earlier_bytes + len(self.run.model_document) + SUMMARY_FIXED_BYTES
            > self.max_folder_bytes
        ):
            self.stopped = (
                f"the log folder {str(self.folder)!r} is at its cap of "
                f"{self.max_folder_bytes} bytes ({self._earlier_bytes} bytes in "
                f"{FILE_PATTERN} files)"
            )
            return
        try:
            stream = open(path, "xb")  # noqa: SIM115 - closed by _finish
        except OSError as error:
            self._fail(error)
            return
        self.paths.append(path)
        self._stream = stream
        try:
            writer = Writer(stream, compression=CompressionType.NONE, index_types=INDEX_TYPES)
            writer.start(profile=PROFILE, library=f"twinarm-service/{self.run.service_version}")
            writer.add_metadata(METADATA_NAME, self._metadata(len(self.paths)))
            now = time.time_ns()
            writer.add_attachment(
                create_time=now,
                log_time=now,
                name=MODEL_ATTACHMENT,
                media_type=JSON,
                data=self.run.model_document,
            )
            writer.flush()
        except OSError as error:
            self._fail(error)
            return
        self._writer, self._channels, self._schemas = writer, {}, {}
        self._exchanges_in_file = 0

    def _metadata(self, index: int) -> dict[str, str]:
        return {
            "service_version": self.run.service_version,
            "planner_version": self.run.planner_version,
            "schema_version": str(SCHEMA_VERSION),
            "namespace": self.run.namespace,
            "model_name": self.run.model_name,
            "max_payload": str(self.run.max_payload),
            "max_reply": str(self.run.max_reply),
            "run_id": self.run_id,
            "file_index": str(index),
        }

    def _add(
        self, kind: str, role: str, encoding: str, data: bytes, publish_ns: int, sequence: int
    ) -> None:
        assert self._writer is not None
        channel = self._channel(kind, role, MCAP_ENCODINGS.get(encoding, encoding))
        self._writer.add_message(
            channel_id=channel,
            log_time=time.time_ns(),
            data=data,
            publish_time=publish_ns,
            sequence=sequence,
        )

    def _channel(self, kind: str, role: str, message_encoding: str) -> int:
        key = (topic(kind, role), message_encoding)
        if key not in self._channels:
            assert self._writer is not None
            schema_id = 0
            if role == DIGEST_ROLE:
                schema_id = self._schema(DIGEST_SCHEMA_NAME, None)
            known = SCHEMAS.get((kind, role))
            if known and message_encoding in WIRE_ENCODINGS:
                schema_id = self._schema(*known)
            self._channels[key] = self._writer.register_channel(
                key[0], message_encoding, schema_id, metadata={"kind": kind, "role": role}
            )
        return self._channels[key]

    def _schema(self, name: str, stem: str | None) -> int:
        if name not in self._schemas:
            assert self._writer is not None
            data = load_schema_bytes(stem) if stem else _digest_schema_bytes()
            self._schemas[name] = self._writer.register_schema(name, SCHEMA_ENCODING, data)
        return self._schemas[name]

    def _finish(self) -> None:
        if self._writer is not None:
            self._writer.finish()
            self._writer = None
        if self._stream is not None:
            self._earlier_bytes += self._stream.tell()
            self._stream.close()
            self._stream = None


def folder_bytes(folder: Path) -> int:
    """Total size, bytes, of the ``twinarm-*.mcap`` files in ``folder``."""
    total = 0
    for path in folder.glob(FILE_PATTERN):
        try:
            total += path.stat().st_size
        except OSError:
            continue  # removed meanwhile
    return total


def _digest_schema_bytes() -> bytes:
    """The JSON Schema of :class:`PayloadDigest`."""
    schema = msgspec.json.schema(PayloadDigest)
    return msgspec.json.encode(schema)


def run_info(
    model_document: dict[str, Any],
    namespace: str,
    service_version: str,
    planner_version: str,
    max_payload: int,
    max_reply: int = 0,
) -> RunInfo:
    """A :class:`RunInfo` for ``model_document`` (a plain model document mapping)."""
    return RunInfo(
        service_version=service_version,
        planner_version=planner_version,
        namespace=namespace,
        model_document=msgspec.json.encode(model_document),
        model_name=str(model_document.get("name", "")),
        max_payload=max_payload,
        max_reply=max_reply,
    )
