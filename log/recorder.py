"""The MCAP log of a service run: every query and its reply or error, as the bytes on the wire.

One run writes ``twinarm-<UTC start>-<pid>-<index>.mcap`` files in a folder, a new one whenever
the current file has grown past the rotation size. Each file is self-contained: it starts with
a ``twinarm`` metadata record (service, schema and planner versions, namespace, run id) and the
served model document as the ``model.json`` attachment, so that any one file replays alone.

Per query, two messages share the MCAP ``sequence`` (the query's number in the run): the request
on ``<kind>/request`` and the reply on ``<kind>/reply`` or the error on ``<kind>/error``
(``kind`` is ``plan``, ``model`` or ``ik``). ``publish_time`` is when the query arrived (request)
or when the reply left (reply/error); ``log_time`` is when the record was written; both ns since
the Unix epoch. Both records are flushed to the file (``Writer.flush``, which closes the chunk)
before the reply is sent, so a client never holds a reply that a crash could take out of the log.
Chunks are compressed (``compression``: ``none``, ``lz4`` or ``zstd``;
:data:`DEFAULT_COMPRESSION`), one chunk per exchange since each is flushed alone.

A request larger than the run's payload limit (refused with ``PAYLOAD_TOO_LARGE``) is not
written as it is: a ``<kind>/request_digest`` record (:class:`PayloadDigest`: its size, SHA-256
and first :data:`DIGEST_HEAD_BYTES` bytes) stands in for it, so refused requests cannot fill
the disk.

The folder has a cap (``max_folder_bytes``, every ``twinarm-*.mcap`` file in it, earlier runs
included). Logging stops, and the recorder says why in :attr:`Recorder.stopped`, when the next
exchange would take the folder past the cap (the current file is then finished, complete and
indexed, with a ``twinarm.log_stopped`` metadata record saying why and from which query on), or
when a write fails (a full disk: the file is closed as far as it can be, and ``twinarm log
recover`` completes it). What to do then is the service's decision: it keeps serving and reports
it (see ``twinarm.service._journal``). Logging resumes by itself, in a new file, when space comes
back: at most every :data:`RETRY_INTERVAL_S` the recorder measures the folder again (after a
stop at the cap: resumed once it is back under :data:`RESUME_BELOW_CAP` of the cap) or the free
space of its file system (after a failed write: resumed once there is room for a new file).

Before each exchange the recorder checks that its file is still the one the folder names (an
``fstat`` and a ``stat``, ~5 us): a file removed (link count 0, its folder deleted) or replaced
(the path now names another file, or none) is reported as an ERROR on the ``twinarm.log``
logger, and logging goes on in a new file (the folder created again if need be).

Retention (``keep_bytes``, off by default): whenever a file is finished, the oldest finished
files of the service's own naming (:data:`OWN_FILE`, earlier runs included) are deleted until the
folder's own files hold at most ``keep_bytes``; the open file never is. Apart from that, the
recorder deletes only a file it has just created and that holds no exchange (its opening records
could not be written).
"""

from __future__ import annotations

import base64
import contextlib
import hashlib
import logging
import os
import re
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any, Final

import msgspec
from mcap.writer import CompressionType, IndexType, Writer
from twinarm.schemas._codec import JSON, MSGPACK
from twinarm.schemas.generate import load_schema_bytes
from twinarm.schemas.messages import SCHEMA_VERSION

LOG = logging.getLogger("twinarm.log")
"""Where the recorder reports a lost file (ERROR), a resumption (WARNING) and retention (INFO)."""

PROFILE = "twinarm"
METADATA_NAME = "twinarm"
STOPPED_METADATA_NAME = "twinarm.log_stopped"
"""Metadata record that ends a file where logging stopped at the folder's cap."""
FILE_PATTERN = "twinarm-*.mcap"
"""The log files of a folder that count towards its cap."""
OWN_FILE = re.compile(r"^twinarm-\d{8}T\d{6}Z-\d+-\d{4}\.mcap$")
"""The names the recorder gives its files (``twinarm-<UTC start>-<pid>-<index>.mcap``): the only
files retention deletes."""
MCAP_MAGIC = b"\x89MCAP0\r\n"
"""The bytes a finished MCAP file ends with."""
MODEL_ATTACHMENT = "model.json"
SCHEMA_ENCODING = "jsonschema"
MCAP_ENCODINGS = {JSON: "json", MSGPACK: "msgpack"}
"""MCAP message encoding of each wire encoding (other declared encodings are kept as they are)."""
WIRE_ENCODINGS = {value: key for key, value in MCAP_ENCODINGS.items()}

KINDS = ("plan", "model", "ik")
SCHEMAS = {  # (kind, role) -> (schema name, schema file stem); requests of model carry no schema
    ("plan", "request"): ("twinarm.PlanRequest", "plan_request"),
    ("plan", "reply"): ("twinarm.PlanReply", "plan_reply"),
    ("plan", "error"): ("twinarm.ErrorReply", "error_reply"),
    ("model", "reply"): ("twinarm.ModelDocument", "model"),
    ("model", "error"): ("twinarm.ErrorReply", "error_reply"),
    ("ik", "request"): ("twinarm.IkRequest", "ik_request"),
    ("ik", "reply"): ("twinarm.IkReply", "ik_reply"),
    ("ik", "error"): ("twinarm.ErrorReply", "error_reply"),
}

INDEX_TYPES = IndexType.ALL
"""Chunk, message, attachment and metadata indexes: an indexed reader finds everything."""

DEFAULT_ROTATE_BYTES = 64 * 1024 * 1024
"""Size, bytes, past which the recorder starts a new file."""
COMPRESSIONS = {
    "none": CompressionType.NONE,
    "lz4": CompressionType.LZ4,
    "zstd": CompressionType.ZSTD,
}
"""Chunk compressions by name (``zstd`` is the ``zstandard`` package's default level, 3)."""
DEFAULT_COMPRESSION: Final = "lz4"
"""Measured on 600 plan exchanges of the evaluation suite (docs/benchmarks.md, "The log under
pressure"): lz4 stores MessagePack plans 1.28x and JSON plans 1.43x smaller (slow motions 4.3x)
for ~0.4 and ~2 ns a byte; zstd 1.45x and 2.5x (6.2x) for ~3.4 and 7-13 ns a byte, on the
reply's path (a chunk is compressed when its exchange is flushed, before the reply is sent)."""
RETRY_INTERVAL_S = 1.0
"""Least time, s, between two tries at resuming a stopped log (each measures the folder)."""
RESUME_BELOW_CAP = 0.9
"""After a stop at the cap, logging resumes once the folder (and a new file) would be back
under this fraction of the cap: room for more than a few exchanges before the next stop."""
FREE_SPACE_MARGIN_BYTES = 16 * 1024 * 1024
"""After a failed write, logging resumes once the file system has this many bytes free besides
a new file's opening records and the exchange at hand."""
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
        kind: ``"plan"``, ``"model"`` or ``"ik"``.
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
        folder: where the files go (created if missing, and again if removed).
        run: what the files record about the run.
        rotate_bytes: size past which a new file is started.
        max_folder_bytes: cap of the folder's ``twinarm-*.mcap`` files, bytes (``None``: none).
        compression: chunk compression, a key of :data:`COMPRESSIONS`.
        keep_bytes: retention: the most bytes the folder's finished files of the service's own
            naming may hold, the oldest deleted first (``None``: none deleted).
        retry_interval_s: least time, s, between two tries at resuming a stopped log.
    """

    def __init__(
        self,
        folder: str | Path,
        run: RunInfo,
        rotate_bytes: int = DEFAULT_ROTATE_BYTES,
        max_folder_bytes: int | None = None,
        compression: str = DEFAULT_COMPRESSION,
        keep_bytes: int | None = None,
        retry_interval_s: float = RETRY_INTERVAL_S,
    ) -> None:
        if rotate_bytes <= 0:
            raise ValueError(f"rotate_bytes must be positive, got {rotate_bytes}")
        if compression not in COMPRESSIONS:
            raise ValueError(
                f"compression must be one of {', '.join(COMPRESSIONS)}, got {compression!r}"
            )
        if keep_bytes is not None and keep_bytes <= 0:
            raise ValueError(f"keep_bytes must be positive, got {keep_bytes}")
        self.folder = Path(folder)
        self.folder.mkdir(parents=True, exist_ok=True)
        self.run = run
        self.rotate_bytes = rotate_bytes
        self.max_folder_bytes = max_folder_bytes
        self.compression = compression
        self.keep_bytes = keep_bytes
        self.retry_interval_s = retry_interval_s
        self.run_id = time.strftime("%Y%m%dT%H%M%SZ", time.gmtime()) + f"-{os.getpid()}"
        self.paths: list[Path] = []
        self.stopped: str | None = None
        """Why logging stopped (``None`` while it goes on)."""
        self.unlogged_since_stop = 0
        """Exchanges refused since logging last stopped (reset when it resumes)."""
        self._stop_kind: str | None = None  # "cap" or "write" while stopped
        self._retry_at = 0.0  # time.monotonic() before which no resumption is tried
        self._lock = threading.Lock()
        self._stream: IO[bytes] | None = None
        self._identity: tuple[int, int] = (0, 0)  # (st_dev, st_ino) of the open file
        self._writer: Writer | None = None
        self._channels: dict[tuple[str, str], int] = {}
        self._schemas: dict[str, int] = {}
        self._closed = False
        self._apply_retention()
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

        Returns False, writing nothing, while logging is stopped (see :attr:`stopped`): at
        the folder's cap, or after a failed write, until space comes back. Raises
        ``RuntimeError`` once closed.
        """
        with self._lock:
            if self._closed:
                raise RuntimeError("the recorder is closed")
            request = self._request_record(exchange)
            if not self._ready_for(len(request[2]) + len(exchange.reply), exchange.sequence):
                self.unlogged_since_stop += 1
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
                    self._apply_retention()
                    self._open_next()
            except OSError as error:
                self._fail(error)
                self.unlogged_since_stop += 1
                return False
            return True

    def record_scene(self, messages: list[tuple[int, bytes]]) -> bool:
        """Write ``(time_ns, foxglove.SceneUpdate JSON)`` messages on the ``scene`` channel
        (:mod:`._scene`; ``log_time`` = ``publish_time`` = ``time_ns``) and flush. Returns
        False, writing nothing, while logging is stopped."""
        from . import _scene as scene

        with self._lock:
            if self._closed:
                raise RuntimeError("the recorder is closed")
            size = sum(len(data) + RECORD_OVERHEAD_BYTES for _, data in messages)
            if not self._ready_for(size, None):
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
        """Finish the current file (summary, index, footer). Idempotent. A file that was
        removed or replaced meanwhile is reported (ERROR on the ``twinarm.log`` logger)."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
            lost = self._lost_reason()
            if lost is not None:
                LOG.error(
                    "LOG FILE LOST: %r %s while it was being written; the %d exchanges "
                    "written to it are not in the log folder",
                    str(self.path),
                    lost,
                    self._exchanges_in_file,
                )
            try:
                self._finish()
                self._apply_retention()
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

    def _opening_bytes(self) -> int:
        """Most bytes a new file's opening records and closing summary take, besides its
        exchanges."""
        return len(self.run.model_document) + SUMMARY_FIXED_BYTES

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

    def _ready_for(self, added: int, sequence: int | None) -> bool:
        """Whether ``added`` payload bytes more are to be written now: the file checked (and
        replaced if lost), a stopped log resumed if space came back, the cap kept (at it,
        logging stops)."""
        self._replace_lost_file()
        if self.stopped is not None:
            self._try_resuming(added)
        if self.stopped is not None or self._writer is None:
            return False
        if self.max_folder_bytes is None or self._projected_bytes(added) <= self.max_folder_bytes:
            return True
        self._stop_at_cap(sequence)
        return False

    def _lost_reason(self) -> str | None:
        """What became of the open file if the folder no longer names it (``None``: nothing,
        or no file is open): an ``fstat`` of the open file, then a ``stat`` of its path."""
        if self._stream is None:
            return None
        if os.fstat(self._stream.fileno()).st_nlink == 0:
            gone = "" if self.folder.is_dir() else ", with its folder"
            return f"was deleted (link count 0{gone})"
        try:
            named = os.stat(self.path)
        except FileNotFoundError:
            return "was moved away"
        if (named.st_dev, named.st_ino) != self._identity:
            return "was replaced by another file"
        return None

    def _replace_lost_file(self) -> None:
        """If the open file was removed or replaced, say so (ERROR) and go on in a new one."""
        lost = self._lost_reason()
        if lost is None:
            return
        old, count = self.path, self._exchanges_in_file
        if self._writer is not None:  # finish it where it is now (moved: it stays readable)
            with contextlib.suppress(OSError, ValueError):
                self._writer.finish()
            self._writer = None
        assert self._stream is not None
        with contextlib.suppress(OSError):
            self._stream.close()
        self._stream = None
        self._earlier_bytes = folder_bytes(self.folder)
        self._open_next()
        where = f"goes on in {str(self.path)!r}" if self._writer else f"stopped: {self.stopped}"
        LOG.error(
            "LOG FILE LOST: %r %s while it was being written; the %d exchanges written to it "
            "are not in the log folder; logging %s",
            str(old),
            lost,
            count,
            where,
        )

    def _try_resuming(self, added: int) -> None:
        """At most every :attr:`retry_interval_s`: if space came back, open a new file and say
        so (WARNING on the ``twinarm.log`` logger, with the count of exchanges not logged)."""
        now = time.monotonic()
        if now < self._retry_at:
            return
        self._retry_at = now + self.retry_interval_s
        if not self._space_came_back(added):
            return
        reason = self.stopped
        self.stopped, self._stop_kind = None, None
        self._earlier_bytes = folder_bytes(self.folder)
        self._open_next()
        if self.stopped is not None:  # failed again: a new reason, the same count
            return
        LOG.warning(
            "LOG RESUMED in %r: %d exchanges were served without a log since it stopped (%s)",
            str(self.path),
            self.unlogged_since_stop,
            reason,
        )
        self.unlogged_since_stop = 0

    def _space_came_back(self, added: int) -> bool:
        """Whether a new file with ``added`` payload bytes fits: under :data:`RESUME_BELOW_CAP`
        of the cap after a stop at the cap, in the file system's free space after a failed
        write."""
        needed = self._opening_bytes() + added + RECORD_OVERHEAD_BYTES * 2
        if self._stop_kind == "cap":
            if self.max_folder_bytes is None:
                return True
            return folder_bytes(self.folder) + needed <= RESUME_BELOW_CAP * self.max_folder_bytes
        try:
            return free_bytes(self.folder) >= needed + FREE_SPACE_MARGIN_BYTES
        except OSError:  # the file system cannot be asked: try again later
            return False

    def _stop_at_cap(self, sequence: int | None) -> None:
        reason = (
            f"the log folder {str(self.folder)!r} reached its cap of {self.max_folder_bytes} bytes"
        )
        self._stop(reason, "cap")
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
            self._apply_retention()
        except OSError as error:
            self._fail(error)

    def _stop(self, reason: str, kind: str) -> None:
        """Logging stops for ``reason``: ``kind`` ``cap`` or ``write`` (a failed write); the
        first try at resuming comes :attr:`retry_interval_s` later."""
        self.stopped, self._stop_kind = reason, kind
        self._retry_at = time.monotonic() + self.retry_interval_s

    def _fail(self, error: OSError) -> None:
        """A write failed (a full disk): stop logging, close the file as far as possible."""
        if self.stopped is None:
            where = self.paths[-1] if self.paths else self.folder
            self._stop(f"writing {str(where)!r} failed: {error}", "write")
        self._writer = None
        if self._stream is not None:
            with contextlib.suppress(OSError):  # cut short: `twinarm log recover` completes it
                self._stream.close()
            self._stream = None

    def _open_next(self) -> None:
        """Start the next file (the folder created if missing) with the run's opening records;
        at the cap, or if that fails, stop instead (a new file that failed is removed: it
        holds no exchange)."""
        if self.max_folder_bytes is not None and (
            self._earlier_bytes + self._opening_bytes() > self.max_folder_bytes
        ):
            self._stop(
                f"the log folder {str(self.folder)!r} is at its cap of "
                f"{self.max_folder_bytes} bytes ({self._earlier_bytes} bytes in "
                f"{FILE_PATTERN} files)",
                "cap",
            )
            return
        path = self.folder / f"twinarm-{self.run_id}-{len(self.paths) + 1:04d}.mcap"
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
            stream = open(path, "xb")  # noqa: SIM115 - closed by _finish
        except OSError as error:
            self._fail(error)
            return
        self.paths.append(path)
        self._stream = stream
        try:
            status = os.fstat(stream.fileno())
            self._identity = (status.st_dev, status.st_ino)
            writer = Writer(
                stream, compression=COMPRESSIONS[self.compression], index_types=INDEX_TYPES
            )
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
            self.paths.pop()
            with contextlib.suppress(OSError):
                path.unlink()
            return
        self._writer, self._channels, self._schemas = writer, {}, {}
        self._exchanges_in_file = 0

    def _apply_retention(self) -> None:
        """Delete the oldest finished own files until they hold at most :attr:`keep_bytes`
        (never the open file, nor a file cut short); each deletion is logged (INFO)."""
        if self.keep_bytes is None:
            return
        files = own_files(self.folder)
        total = sum(size for _, size in files)
        open_path = self.paths[-1] if self._stream is not None and self.paths else None
        for path, size in files:  # oldest first
            if total <= self.keep_bytes:
                break
            try:
                if path == open_path or not is_finished(path, size):
                    continue
                path.unlink()
            except FileNotFoundError:  # removed meanwhile
                total -= size
                continue
            except OSError as error:
                LOG.warning("retention could not delete %r: %s", str(path), error)
                continue
            total -= size
            LOG.info("retention deleted %r (%d bytes; keeping %d)", str(path), size, total)
        self._earlier_bytes = folder_bytes(self.folder) - (
            self._stream.tell() if self._stream is not None else 0
        )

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
    """Total size, bytes, of the ``twinarm-*.mcap`` files in ``folder`` (0 if it is gone)."""
    total = 0
    for path in folder.glob(FILE_PATTERN):
        try:
            total += path.stat().st_size
        except OSError:
            continue  # removed meanwhile
    return total


def own_files(folder: Path) -> list[tuple[Path, int]]:
    """The files of ``folder`` named as a service names its files (:data:`OWN_FILE`), oldest
    (last modified) first: ``(path, size in bytes)``."""
    found = []
    for path in folder.glob(FILE_PATTERN):
        if not OWN_FILE.match(path.name):
            continue
        try:
            status = path.stat()
        except OSError:
            continue  # removed meanwhile
        found.append((status.st_mtime_ns, path.name, path, status.st_size))
    found.sort()
    return [(path, size) for _, _, path, size in found]


def is_finished(path: Path, size: int) -> bool:
    """Whether the MCAP file ``path`` of ``size`` bytes ends with MCAP's closing magic: a file
    being written, or one cut short, does not."""
    if size < 2 * len(MCAP_MAGIC):
        return False
    with open(path, "rb") as stream:
        stream.seek(size - len(MCAP_MAGIC))
        return stream.read(len(MCAP_MAGIC)) == MCAP_MAGIC


def free_bytes(folder: Path) -> int:
    """Bytes free to an unprivileged writer on the file system of ``folder`` (or of its
    nearest existing parent, if it is gone)."""
    where = folder.absolute()
    while not where.exists() and where != where.parent:
        where = where.parent
    status = os.statvfs(where)
    return status.f_bavail * status.f_frsize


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


__all__ = [
    "COMPRESSIONS",
    "DEFAULT_COMPRESSION",
    "DEFAULT_ROTATE_BYTES",
    "DIGEST_HEAD_BYTES",
    "DIGEST_ROLE",
    "DIGEST_SCHEMA_NAME",
    "FILE_PATTERN",
    "FREE_SPACE_MARGIN_BYTES",
    "INDEX_TYPES",
    "KINDS",
    "MCAP_ENCODINGS",
    "MCAP_MAGIC",
    "METADATA_NAME",
    "MODEL_ATTACHMENT",
    "OWN_FILE",
    "PROFILE",
    "RECORD_OVERHEAD_BYTES",
    "RESUME_BELOW_CAP",
    "RETRY_INTERVAL_S",
    "SCHEMAS",
    "SCHEMA_ENCODING",
    "STOPPED_METADATA_NAME",
    "SUMMARY_BYTES_PER_EXCHANGE",
    "SUMMARY_FIXED_BYTES",
    "WIRE_ENCODINGS",
    "Exchange",
    "PayloadDigest",
    "Recorder",
    "RunInfo",
    "folder_bytes",
    "free_bytes",
    "is_finished",
    "own_files",
    "payload_digest",
    "run_info",
    "topic",
]
