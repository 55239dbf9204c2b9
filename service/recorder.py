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
"""

from __future__ import annotations

import os
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

from mcap.writer import CompressionType, IndexType, Writer
from twinarm.schemas.codec import JSON, MSGPACK
from twinarm.schemas.generate import load_schema_bytes
from twinarm.schemas.messages import SCHEMA_VERSION

PROFILE = "twinarm"
METADATA_NAME = "twinarm"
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
        max_payload: the service's payload limit, bytes (so that a replay refuses the same).
    """

    service_version: str
    planner_version: str
    namespace: str
    model_document: bytes
    model_name: str
    max_payload: int


class Recorder:
    """Writes :class:`Exchange` records to rotated MCAP files in ``folder`` (thread-safe).

    Args:
        folder: where the files go (created if missing).
        run: what the files record about the run.
        rotate_bytes: size past which a new file is started.
    """

    def __init__(self, folder: str | Path, run: RunInfo,
                 rotate_bytes: int = DEFAULT_ROTATE_BYTES) -> None:
        if rotate_bytes <= 0:
            raise ValueError(f"rotate_bytes must be positive, got {rotate_bytes}")
        self.folder = Path(folder)
        self.folder.mkdir(parents=True, exist_ok=True)
        self.run = run
        self.rotate_bytes = rotate_bytes
        self.run_id = time.strftime("%Y%m%dT%H%M%SZ", time.gmtime()) + f"-{os.getpid()}"
        self.paths: list[Path] = []
        self._lock = threading.Lock()
        self._stream: IO[bytes] | None = None
        self._writer: Writer | None = None
        self._channels: dict[tuple[str, str], int] = {}
        self._schemas: dict[str, int] = {}
        self._open_next()

    @property
    def path(self) -> Path:
        """The file being written."""
        return self.paths[-1]

    def record(self, exchange: Exchange) -> None:
        """Write both records of ``exchange`` and flush them to the file; rotate if due."""
        with self._lock:
            if self._writer is None:
                raise RuntimeError("the recorder is closed")
            role = "reply" if exchange.ok else "error"
            self._add(exchange.kind, "request", exchange.request_encoding, exchange.request,
                      exchange.received_ns, exchange.sequence)
            self._add(exchange.kind, role, exchange.reply_encoding, exchange.reply,
                      exchange.sent_ns, exchange.sequence)
            self._writer.flush()
            if self._stream is not None and self._stream.tell() >= self.rotate_bytes:
                self._finish()
                self._open_next()

    def record_scene(self, messages: list[tuple[int, bytes]]) -> None:
        """Write ``(time_ns, foxglove.SceneUpdate JSON)`` messages on the ``scene`` channel
        (:mod:`.scene`; ``log_time`` = ``publish_time`` = ``time_ns``) and flush."""
        from . import scene

        with self._lock:
            if self._writer is None:
                raise RuntimeError("the recorder is closed")
            key = (scene.TOPIC, scene.MESSAGE_ENCODING)
            if key not in self._channels:
                if scene.SCHEMA_NAME not in self._schemas:
                    self._schemas[scene.SCHEMA_NAME] = self._writer.register_schema(
                        scene.SCHEMA_NAME, scene.SCHEMA_ENCODING, scene.schema_bytes())
                self._channels[key] = self._writer.register_channel(
                    scene.TOPIC, scene.MESSAGE_ENCODING, self._schemas[scene.SCHEMA_NAME],
                    metadata={"kind": "scene"})
            for time_ns, data in messages:
                self._writer.add_message(channel_id=self._channels[key], log_time=time_ns,
                                         data=data, publish_time=time_ns)
            self._writer.flush()

    def close(self) -> None:
        """Finish the current file (summary, index, footer). Idempotent."""
        with self._lock:
            self._finish()

    def __enter__(self) -> Recorder:
        return self

    def __exit__(self, *_: object) -> None:
        self.close()

    # --- internals ----------------------------------------------------------------------------

    def _open_next(self) -> None:
        path = self.folder / f"twinarm-{self.run_id}-{len(self.paths) + 1:04d}.mcap"
        stream = open(path, "xb")  # noqa: SIM115 - closed by _finish
        writer = Writer(stream, compression=CompressionType.NONE,
                        index_types=INDEX_TYPES)
        writer.start(profile=PROFILE, library=f"twinarm-service/{self.run.service_version}")
        writer.add_metadata(METADATA_NAME, self._metadata(len(self.paths) + 1))
        now = time.time_ns()
        writer.add_attachment(create_time=now, log_time=now, name=MODEL_ATTACHMENT,
                              media_type=JSON, data=self.run.model_document)
        writer.flush()
        self.paths.append(path)
        self._stream, self._writer, self._channels, self._schemas = stream, writer, {}, {}

    def _metadata(self, index: int) -> dict[str, str]:
        return {
            "service_version": self.run.service_version,
            "planner_version": self.run.planner_version,
            "schema_version": str(SCHEMA_VERSION),
            "namespace": self.run.namespace,
            "model_name": self.run.model_name,
            "max_payload": str(self.run.max_payload),
            "run_id": self.run_id,
            "file_index": str(index),
        }

    def _add(self, kind: str, role: str, encoding: str, data: bytes, publish_ns: int,
             sequence: int) -> None:
        assert self._writer is not None
        channel = self._channel(kind, role, MCAP_ENCODINGS.get(encoding, encoding))
        self._writer.add_message(channel_id=channel, log_time=time.time_ns(), data=data,
                                 publish_time=publish_ns, sequence=sequence)

    def _channel(self, kind: str, role: str, message_encoding: str) -> int:
        key = (topic(kind, role), message_encoding)
        if key not in self._channels:
            assert self._writer is not None
            schema_id = 0
            known = SCHEMAS.get((kind, role))
            if known and message_encoding in WIRE_ENCODINGS:
                schema_id = self._schema(*known)
            self._channels[key] = self._writer.register_channel(
                key[0], message_encoding, schema_id, metadata={"kind": kind, "role": role})
        return self._channels[key]

    def _schema(self, name: str, stem: str) -> int:
        if name not in self._schemas:
            assert self._writer is not None
            self._schemas[name] = self._writer.register_schema(name, SCHEMA_ENCODING,
                                                               load_schema_bytes(stem))
        return self._schemas[name]

    def _finish(self) -> None:
        if self._writer is not None:
            self._writer.finish()
            self._writer = None
        if self._stream is not None:
            self._stream.close()
            self._stream = None


def run_info(model_document: dict[str, Any], namespace: str, service_version: str,
             planner_version: str, max_payload: int) -> RunInfo:
    """A :class:`RunInfo` for ``model_document`` (a plain model document mapping)."""
    import msgspec

    return RunInfo(
        service_version=service_version,
        planner_version=planner_version,
        namespace=namespace,
        model_document=msgspec.json.encode(model_document),
        model_name=str(model_document.get("name", "")),
        max_payload=max_payload,
    )
