"""The Zenoh planning service: queryables, worker pool, liveliness token, lifecycle.

``<ns>/plan`` and ``<ns>/model`` are callback queryables. The Zenoh callback thread only
stamps the query (arrival time, sequence number) and hands it to a worker thread, so a slow
plan never blocks other queries; the worker decodes, plans, records and replies (a Zenoh reply
is held back until the query is dropped, hence ``with query:``). A liveliness token
``<ns>/instances/<session id>`` says the instance is up.

Shutdown (:meth:`PlanningService.stop`) undeclares the queryables, lets the workers finish the
queries in flight, closes the session (a declared queryable would otherwise keep the process
alive) and finishes the log.

Every query gets an answer: a failure anywhere in a worker becomes an ``INTERNAL`` error reply.
When the log stops (the folder's cap, or a failed write such as a full disk; see
``twinarm.log.recorder``) the service keeps serving: a robot's motion service that refused
to plan for want of a log would stop the robot. It says so loudly instead: an ERROR line on
stderr when it happens and at shutdown (with the count of queries served without a log), and,
at the cap, a ``twinarm.log_stopped`` record in the last file.
"""

from __future__ import annotations

import itertools
import logging
import re
import signal
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from types import FrameType
from typing import Any

import zenoh
from twinarm.clients.session import DEFAULT_ENDPOINT, service_config
from twinarm.log.recorder import Exchange, Recorder, run_info
from twinarm.planner import PRESETS, RobotModel, load_model, preset
from twinarm.planner.result import PLANNER_VERSION
from twinarm.schemas import codes
from twinarm.schemas.codec import JSON, MSGPACK

from . import SERVICE_VERSION
from .config import ConfigError, ServiceConfig
from .handler import Handler, Outcome, PlanFunction, error_outcome
from .memory import bound_retained_memory, release_freed_memory

LOG = logging.getLogger("twinarm.service")

SHUTDOWN_POLL_S = 0.2
"""How often (s) the serving loop looks whether a signal asked it to stop."""
LARGE_PAYLOAD_BYTES = 1024 * 1024
"""A query payload at least this large (bytes) is followed by returning freed memory to the
operating system (the allocator would otherwise keep the pages of its copies)."""

_ENCODINGS = {JSON: zenoh.Encoding(JSON), MSGPACK: zenoh.Encoding(MSGPACK)}
_ZENOH_MESSAGE = re.compile(r'msg: "([^"]*)"?')
"""The message inside a Zenoh configuration error (``Json5Err(Message { msg: "..." ...``)."""


def load_service_model(spec: str) -> RobotModel:
    """The model named by ``spec``: a preset name, or the path of a ``.json``/``.toml`` file."""
    if spec in PRESETS:
        return preset(spec)
    path = Path(spec)
    if path.suffix.lower() in (".json", ".toml") and path.is_file():
        return load_model(path)
    raise ConfigError(
        f"model {spec!r} is neither a preset ({', '.join(PRESETS)}) nor an "
        "existing .json/.toml model file"
    )


class PlanningService:
    """One service instance serving one model under one namespace.

    Args:
        config: the settings.
        model: the model to serve; ``None`` loads ``config.model``.
        session: an open Zenoh session to serve on (kept open at stop); ``None`` opens one
            from the configuration.
        planner: the planning function; ``None`` uses ``twinarm.planner.plan``.
    """

    def __init__(
        self,
        config: ServiceConfig,
        model: RobotModel | None = None,
        session: zenoh.Session | None = None,
        planner: PlanFunction | None = None,
    ) -> None:
        self.config = config.validated()
        self.model = model if model is not None else load_service_model(config.model)
        self.handler = Handler(
            self.model, max_payload=config.max_payload, max_reply=config.max_reply, planner=planner
        )
        self.plan_key = f"{config.namespace}/plan"
        self.model_key = f"{config.namespace}/model"
        self._given_session = session
        self._session: zenoh.Session | None = None
        self._recorder: Recorder | None = None
        self._pool: ThreadPoolExecutor | None = None
        self._slots = threading.BoundedSemaphore(config.max_pending)
        self._sequence = itertools.count(1)
        self._entities: list[Any] = []
        self._stopped = threading.Event()
        self._log_stop_announced = False
        self._unlogged = 0

    # --- lifecycle ----------------------------------------------------------------------------

    def start(self) -> PlanningService:
        """Open the log and the session, declare the queryables and the token."""
        bound_retained_memory()
        if self.config.log:
            try:
                self.config.log_dir.mkdir(parents=True, exist_ok=True)
            except OSError as error:
                raise ConfigError(
                    f"cannot create the log folder {str(self.config.log_dir)!r}: "
                    f"{error.strerror or error}"
                ) from error
            info = run_info(
                self.model.to_document(),
                self.config.namespace,
                SERVICE_VERSION,
                PLANNER_VERSION,
                self.config.max_payload,
                self.config.max_reply,
            )
            self._recorder = Recorder(
                self.config.log_dir, info, self.config.rotate_bytes, self.config.log_max_bytes
            )
            if self._recorder.stopped:
                self._announce_log_stop()
        try:
            self._session = self._given_session or self._open_session()
            self._pool = ThreadPoolExecutor(
                self.config.workers, thread_name_prefix="twinarm-worker"
            )
            self._entities = [
                self._session.declare_queryable(self.plan_key, self._on_plan),
                self._session.declare_queryable(self.model_key, self._on_model),
                self._session.liveliness().declare_token(self.token_key),
            ]
        except BaseException:
            self.stop()
            raise
        return self

    def _open_session(self) -> zenoh.Session:
        """The service's Zenoh session; :class:`ConfigError` with a hint if it cannot open."""
        try:
            return zenoh.open(
                service_config(
                    self.config.zenoh_config,
                    self.config.listen,
                    self.config.connect,
                    self.config.multicast_scouting,
                )
            )
        except zenoh.ZError as error:
            raise ConfigError(session_failure(str(error), self.config)) from error

    def stop(self) -> None:
        """Stop taking queries, finish those in flight, close the session and the log."""
        if self._stopped.is_set():
            return
        self._stopped.set()
        for entity in self._entities:
            entity.undeclare()
        self._entities = []
        if self._pool is not None:
            self._pool.shutdown(wait=True)
        if self._session is not None and self._given_session is None:
            self._session.close()
        if self._recorder is not None:
            self._recorder.close()
        if self._unlogged:
            LOG.error(
                "LOG STOPPED: %d queries were served without a log (%s)",
                self._unlogged,
                self.log_stopped,
            )

    def __enter__(self) -> PlanningService:
        return self.start()

    def __exit__(self, *_: object) -> None:
        self.stop()

    @property
    def token_key(self) -> str:
        """The instance's liveliness token key."""
        session = self._session or self._given_session
        zid = str(session.zid()) if session is not None else "unknown"
        return f"{self.config.namespace}/instances/{zid}"

    @property
    def log_paths(self) -> list[Path]:
        """The log files written so far (empty without a log)."""
        return list(self._recorder.paths) if self._recorder else []

    @property
    def log_stopped(self) -> str | None:
        """Why the log stopped while the service goes on serving (``None``: it has not)."""
        return self._recorder.stopped if self._recorder else None

    @property
    def unlogged(self) -> int:
        """Queries served after the log stopped."""
        return self._unlogged

    # --- queries ------------------------------------------------------------------------------

    def _on_plan(self, query: zenoh.Query) -> None:
        self._dispatch("plan", query)

    def _on_model(self, query: zenoh.Query) -> None:
        self._dispatch("model", query)

    def _dispatch(self, kind: str, query: zenoh.Query) -> None:
        """Zenoh's callback thread: stamp the query and hand it to a worker."""
        received = time.time_ns()
        sequence = next(self._sequence)
        if not self._slots.acquire(blocking=False):
            try:
                self._answer_busy(kind, query, sequence, received)
            except Exception:
                LOG.exception(
                    "query %d on %s/%s could not be answered BUSY",
                    sequence,
                    self.config.namespace,
                    kind,
                )
            return
        try:
            assert self._pool is not None
            self._pool.submit(self._serve, kind, query, sequence, received)
        except RuntimeError:  # shutting down: the query gets no reply
            self._slots.release()
            query.drop()

    def _serve(self, kind: str, query: zenoh.Query, sequence: int, received: int) -> None:
        """A worker: answer, record, reply; whatever fails, the query gets an answer."""
        payload, declared = b"", None
        try:
            with query:
                try:
                    payload, declared = _read(query)
                    if kind == "plan":
                        outcome = self.handler.plan(payload, declared)
                    else:
                        outcome = self.handler.model_document(declared)
                except Exception as error:  # a bug: answer INTERNAL, keep serving
                    LOG.exception("query %d on %s/%s failed", sequence, self.config.namespace, kind)
                    outcome = error_outcome(
                        JSON,
                        None,
                        codes.INTERNAL,
                        f"internal error: {type(error).__name__}: {error}",
                        {},
                    )
                self._finish(kind, query, sequence, received, payload, declared, outcome)
        except Exception:
            LOG.exception(
                "query %d on %s/%s could not be answered", sequence, self.config.namespace, kind
            )
        finally:
            self._slots.release()
            if len(payload) >= LARGE_PAYLOAD_BYTES:
                del payload
                release_freed_memory()

    def _answer_busy(self, kind: str, query: zenoh.Query, sequence: int, received: int) -> None:
        outcome = error_outcome(
            JSON,
            None,
            codes.BUSY,
            f"more than {self.config.max_pending} queries are waiting; retry later",
            {"max_pending": self.config.max_pending},
        )
        with query:
            payload, declared = _read(query)
            self._finish(kind, query, sequence, received, payload, declared, outcome)

    def _record_scene(self, outcome: Outcome, sent_ns: int) -> None:
        """The ``foxglove.SceneUpdate`` messages of a plan reply; a failure is logged only (the
        scene is a view of the reply, which is already recorded)."""
        from twinarm.log.scene import scene_messages
        from twinarm.schemas.codec import codec

        assert self._recorder is not None
        try:
            reply = codec(outcome.encoding).decode_untyped(outcome.payload)
            trajectory = reply["trajectory"]
            self._recorder.record_scene(
                scene_messages(
                    self.model, trajectory["time_from_start"], trajectory["positions"], sent_ns
                )
            )
        except (KeyError, TypeError, ValueError) as error:
            LOG.warning("no scene for a plan reply: %s: %s", type(error).__name__, error)

    def _finish(
        self,
        kind: str,
        query: zenoh.Query,
        sequence: int,
        received: int,
        payload: bytes,
        declared: str | None,
        outcome: Outcome,
    ) -> None:
        """Record the exchange (flushed), then send the reply or the error."""
        if not outcome.ok:
            LOG.warning(
                "query %d on %s/%s refused: %s", sequence, self.config.namespace, kind, outcome.code
            )
        if self._recorder is not None:
            self._record(kind, sequence, received, payload, declared, outcome)
        encoding = _ENCODINGS[outcome.encoding]
        if outcome.ok:
            key = self.plan_key if kind == "plan" else self.model_key
            query.reply(key, outcome.payload, encoding=encoding)
        else:
            query.reply_err(outcome.payload, encoding=encoding)

    def _record(
        self,
        kind: str,
        sequence: int,
        received: int,
        payload: bytes,
        declared: str | None,
        outcome: Outcome,
    ) -> None:
        """Log the exchange; once the log has stopped, count it and say so (once)."""
        assert self._recorder is not None
        request_encoding = (
            outcome.encoding if outcome.code != codes.UNSUPPORTED_ENCODING else (declared or "")
        )
        sent = time.time_ns()
        try:
            written = self._recorder.record(
                Exchange(
                    kind=kind,
                    sequence=sequence,
                    request=payload,
                    request_encoding=request_encoding,
                    received_ns=received,
                    reply=outcome.payload,
                    reply_encoding=outcome.encoding,
                    ok=outcome.ok,
                    sent_ns=sent,
                )
            )
            if written and self.config.scene and kind == "plan" and outcome.ok:
                self._record_scene(outcome, sent)
        except RuntimeError:  # closed while stopping
            written = False
        if not written:
            self._unlogged += 1
            self._announce_log_stop()

    def _announce_log_stop(self) -> None:
        if not self._log_stop_announced:
            self._log_stop_announced = True
            LOG.error(
                "LOG STOPPED, STILL SERVING: %s; later queries are answered but not "
                "logged. Free space in or move files out of %s (or raise --log-max-mb) "
                "and restart the service to log again.",
                self.log_stopped or "the recorder is closed",
                self.config.log_dir,
            )


def session_failure(reason: str, config: ServiceConfig) -> str:
    """What went wrong opening the session (Zenoh's ``reason``), and what to do about it."""
    reason = reason.split(" at /", 1)[0].strip()  # drop Zenoh's source location
    quoted = _ZENOH_MESSAGE.search(reason)
    reason = quoted.group(1) if quoted else reason
    endpoints = (
        ", ".join(config.listen)
        if config.listen is not None
        else ("the Zenoh file's endpoints" if config.zenoh_config else DEFAULT_ENDPOINT)
    )
    if "Address already in use" in reason:
        return (
            f"cannot listen on {endpoints}: the address is in use (another twinarm serve or "
            f"Zenoh router there?); choose a free port, e.g. --listen tcp/127.0.0.1:7448"
        )
    if "invalid port" in reason or "must be of the form" in reason or "Invalid" in reason:
        return (
            f"invalid endpoint in {endpoints}: {reason}; an endpoint is "
            f"<protocol>/<host>:<port>, e.g. tcp/127.0.0.1:7447"
        )
    hint = f" (check {config.zenoh_config})" if config.zenoh_config else ""
    return f"cannot open the Zenoh session on {endpoints}: {reason}{hint}"


def _read(query: zenoh.Query) -> tuple[bytes, str | None]:
    """A query's payload bytes (empty if none) and declared encoding (``None`` if none)."""
    payload = query.payload.to_bytes() if query.payload is not None else b""
    declared = str(query.encoding) if query.encoding is not None else None
    return payload, declared


def serve(config: ServiceConfig, ready: Any = None) -> int:
    """Run the service until SIGINT or SIGTERM; returns the exit status (0).

    ``ready`` (a text stream, default stderr) gets one line when the service is up.
    """
    stop = threading.Event()

    def on_signal(signum: int, _frame: FrameType | None) -> None:
        stop.set()

    previous = {sig: signal.signal(sig, on_signal) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        with PlanningService(config) as service:
            where = (
                ", ".join(config.listen)
                if config.listen is not None
                else ("the Zenoh file's endpoints" if config.zenoh_config else DEFAULT_ENDPOINT)
            )
            log = str(service.log_paths[-1]) if service.log_paths else "off"
            if service.log_stopped:
                log = f"STOPPED ({service.log_stopped})"
            print(
                f"twinarm {SERVICE_VERSION} serving model {service.model.name!r} on "
                f"{service.plan_key} and {service.model_key}; listening on {where}; "
                f"log {log}",
                file=ready or sys.stderr,
                flush=True,
            )
            while not stop.wait(SHUTDOWN_POLL_S):
                pass
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return 0
