"""The Zenoh planning service: queryables, worker pool, liveliness token, lifecycle.

``<ns>/plan`` and ``<ns>/model`` are callback queryables. The Zenoh callback thread only
stamps the query (arrival time, sequence number) and hands it to a worker thread, so a slow
plan never blocks other queries; the worker decodes, plans, records and replies (a Zenoh reply
is held back until the query is dropped, hence ``with query:``). A liveliness token
``<ns>/instances/<session id>`` says the instance is up.

Shutdown (:meth:`PlanningService.stop`) undeclares the queryables, lets the workers finish the
queries in flight, closes the session (a declared queryable would otherwise keep the process
alive) and finishes the log.
"""

from __future__ import annotations

import itertools
import logging
import signal
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from types import FrameType
from typing import Any

import zenoh
from twinarm.planner import PRESETS, RobotModel, load_model, preset
from twinarm.planner.result import PLANNER_VERSION
from twinarm.schemas import codes
from twinarm.schemas.codec import JSON, MSGPACK

from . import SERVICE_VERSION
from .config import ConfigError, ServiceConfig
from .handler import Handler, Outcome, PlanFunction, error_outcome
from .recorder import Exchange, Recorder, run_info
from .zenoh_config import DEFAULT_ENDPOINT, service_config

LOG = logging.getLogger("twinarm.service")

SHUTDOWN_POLL_S = 0.2
"""How often (s) the serving loop looks whether a signal asked it to stop."""

_ENCODINGS = {JSON: zenoh.Encoding(JSON), MSGPACK: zenoh.Encoding(MSGPACK)}


def load_service_model(spec: str) -> RobotModel:
    """The model named by ``spec``: a preset name, or the path of a ``.json``/``.toml`` file."""
    if spec in PRESETS:
        return preset(spec)
    path = Path(spec)
    if path.suffix.lower() in (".json", ".toml") and path.is_file():
        return load_model(path)
    raise ConfigError(f"model {spec!r} is neither a preset ({', '.join(PRESETS)}) nor an "
                      "existing .json/.toml model file")


class PlanningService:
    """One service instance serving one model under one namespace.

    Args:
        config: the settings.
        model: the model to serve; ``None`` loads ``config.model``.
        session: an open Zenoh session to serve on (kept open at stop); ``None`` opens one
            from the configuration.
        planner: the planning function; ``None`` uses ``twinarm.planner.plan``.
    """

    def __init__(self, config: ServiceConfig, model: RobotModel | None = None,
                 session: zenoh.Session | None = None,
                 planner: PlanFunction | None = None) -> None:
        self.config = config.validated()
        self.model = model if model is not None else load_service_model(config.model)
        self.handler = Handler(self.model, max_payload=config.max_payload, planner=planner)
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

    # --- lifecycle ----------------------------------------------------------------------------

    def start(self) -> PlanningService:
        """Open the log and the session, declare the queryables and the token."""
        if self.config.log:
            info = run_info(self.model.to_document(), self.config.namespace, SERVICE_VERSION,
                            PLANNER_VERSION, self.config.max_payload)
            self._recorder = Recorder(self.config.log_dir, info, self.config.rotate_bytes)
        try:
            self._session = self._given_session or zenoh.open(service_config(
                self.config.zenoh_config, self.config.listen, self.config.connect,
                self.config.multicast_scouting))
            self._pool = ThreadPoolExecutor(self.config.workers,
                                            thread_name_prefix="twinarm-worker")
            self._entities = [
                self._session.declare_queryable(self.plan_key, self._on_plan),
                self._session.declare_queryable(self.model_key, self._on_model),
                self._session.liveliness().declare_token(self.token_key),
            ]
        except BaseException:
            self.stop()
            raise
        return self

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
            self._answer_busy(kind, query, sequence, received)
            return
        try:
            assert self._pool is not None
            self._pool.submit(self._serve, kind, query, sequence, received)
        except RuntimeError:  # shutting down: the query gets no reply
            self._slots.release()
            query.drop()

    def _serve(self, kind: str, query: zenoh.Query, sequence: int, received: int) -> None:
        """A worker: answer, record, reply."""
        try:
            with query:
                payload = query.payload.to_bytes() if query.payload is not None else b""
                declared = str(query.encoding) if query.encoding is not None else None
                if kind == "plan":
                    outcome = self.handler.plan(payload, declared)
                else:
                    outcome = self.handler.model_document(declared)
                self._finish(kind, query, sequence, received, payload, declared, outcome)
        except Exception:
            LOG.exception("query %d on %s/%s failed", sequence, self.config.namespace, kind)
        finally:
            self._slots.release()

    def _answer_busy(self, kind: str, query: zenoh.Query, sequence: int, received: int) -> None:
        outcome = error_outcome(JSON, None, codes.BUSY,
                         f"more than {self.config.max_pending} queries are waiting; retry later",
                         {"max_pending": self.config.max_pending})
        with query:
            payload = query.payload.to_bytes() if query.payload is not None else b""
            declared = str(query.encoding) if query.encoding is not None else None
            self._finish(kind, query, sequence, received, payload, declared, outcome)

    def _record_scene(self, outcome: Outcome, sent_ns: int) -> None:
        """The ``foxglove.SceneUpdate`` messages of a plan reply; a failure is logged only (the
        scene is a view of the reply, which is already recorded)."""
        from twinarm.schemas.codec import codec

        from .scene import scene_messages

        assert self._recorder is not None
        try:
            reply = codec(outcome.encoding).decode_untyped(outcome.payload)
            trajectory = reply["trajectory"]
            self._recorder.record_scene(scene_messages(
                self.model, trajectory["time_from_start"], trajectory["positions"], sent_ns))
        except (KeyError, TypeError, ValueError) as error:
            LOG.warning("no scene for a plan reply: %s: %s", type(error).__name__, error)

    def _finish(self, kind: str, query: zenoh.Query, sequence: int, received: int,
                payload: bytes, declared: str | None, outcome: Outcome) -> None:
        """Record the exchange (flushed), then send the reply or the error."""
        if not outcome.ok:
            LOG.warning("query %d on %s/%s refused: %s", sequence, self.config.namespace, kind,
                        outcome.code)
        if self._recorder is not None:
            request_encoding = outcome.encoding if outcome.code != codes.UNSUPPORTED_ENCODING \
                else (declared or "")
            try:
                sent = time.time_ns()
                self._recorder.record(Exchange(kind, sequence, payload, request_encoding,
                                               received, outcome.payload, outcome.encoding,
                                               outcome.ok, sent))
                if self.config.scene and kind == "plan" and outcome.ok:
                    self._record_scene(outcome, sent)
            except (OSError, RuntimeError, ValueError) as error:  # e.g. a full disk
                LOG.exception("query %d could not be logged", sequence)
                outcome = error_outcome(outcome.encoding, outcome.request_id, codes.INTERNAL,
                                        f"the log could not be written, so the answer is "
                                        f"withheld: {type(error).__name__}: {error}", {})
        encoding = _ENCODINGS[outcome.encoding]
        if outcome.ok:
            key = self.plan_key if kind == "plan" else self.model_key
            query.reply(key, outcome.payload, encoding=encoding)
        else:
            query.reply_err(outcome.payload, encoding=encoding)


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
            where = ", ".join(config.listen) if config.listen is not None else (
                "the Zenoh file's endpoints" if config.zenoh_config else DEFAULT_ENDPOINT)
            log = str(service.log_paths[-1]) if service.log_paths else "off"
            print(f"twinarm {SERVICE_VERSION} serving model {service.model.name!r} on "
                  f"{service.plan_key} and {service.model_key}; listening on {where}; "
                  f"log {log}", file=ready or sys.stderr, flush=True)
            while not stop.wait(SHUTDOWN_POLL_S):
                pass
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return 0
