"""The Zenoh planning service: queryables, planner processes, log writer, liveliness, lifecycle.

One query's path through an instance:

1. Zenoh's callback thread stamps the query (arrival time, sequence number), copies its payload
   and hands ``(payload, encoding, arrival)`` to the planner (``twinarm.service._workers``: an
   express process for the cheap answers, then ``workers`` bulk processes, by default one per
   core; ``0``: one thread of this process). A model query, and a payload over the size limit,
   are answered on the spot (nothing to plan). When ``max_pending`` queries already wait for a
   planner (those being planned not counted), the query is answered ``BUSY`` on the spot, in
   its own encoding.
2. The thread that gets an answer (the planner's reader of that worker, or the callback thread
   for an answer on the spot) records request and reply, flushes them to the file, and only
   then sends the reply (a Zenoh reply is held back until the query is dropped, hence
   ``with query:``), all under one lock: the log has one writer at a time, in the order of
   the replies sent, which is the order the answers are finished. (A writer thread of its
   own cost one more thread hand-off and wake-up on every query.)

Several instances may serve one namespace, on one machine or several, as peers or behind a
Zenoh router. Each declares a liveliness token ``<ns>/instances/<zid>`` (its Zenoh session id)
and, besides the shared keys ``<ns>/plan`` and ``<ns>/model``, queryables on keys of its own,
``<ns>/plan/<zid>`` and ``<ns>/model/<zid>``. The SDK (``twinarm.clients._client``) watches the
tokens and spreads its queries over the instances' own keys. Only one instance at a time
serves the shared keys, the one with the smallest session id up (``._shared_keys``), and every
queryable is declared *complete*: a client that knows nothing of instances still gets each
query planned once and one reply.

Shutdown (:meth:`PlanningService.stop`) undeclares the queryables, lets the planner finish the
queries in flight and waits until their replies are sent, closes the session (a declared queryable
would otherwise keep the process alive) and finishes the log.

Every query gets an answer: a failure anywhere in a worker becomes an ``INTERNAL`` error reply.
When the log stops the service keeps serving (``._journal``); at the cap the last file gets a
``twinarm.log_stopped`` record (``twinarm.log.recorder``).

:class:`PlanningService` is the wiring of its parts: :class:`~._admission.Admission` (queries in
flight, ``BUSY``), the planner (``._workers``), :class:`~._journal.Journal` (the log) and
:class:`~._shared_keys.SharedKeys`. Each kind of query (``plan``, ``model``) is one entry of
:attr:`PlanningService.answers`; its keys, own and shared, follow from the kind's name. The
command line's ``serve`` (ready line, signals) is ``twinarm.cli._serve``.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from concurrent.futures import Future
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import zenoh
from twinarm.clients._session import service_config, zenoh_reason
from twinarm.planner import PRESETS, RobotModel, load_model, preset
from twinarm.schemas._codec import JSON, MSGPACK
from twinarm.schemas._keys import instance_token, own_key, shared_key

from ._admission import Admission
from ._journal import Journal
from ._memory import bound_retained_memory, release_freed_memory
from ._shared_keys import SharedKeys
from ._workers import IK, PLAN, Planner, planner_for
from .config import ConfigError, ServiceConfig
from .handler import Handler, Outcome, PlanFunction, internal_outcome

__all__ = ["PlanningService", "SessionError", "load_service_model"]

LOG = logging.getLogger("twinarm.service")

LARGE_PAYLOAD_BYTES = 1024 * 1024
"""A query payload at least this large (bytes) is followed by returning freed memory to the
operating system (the allocator would otherwise keep the pages of its copies)."""

SHM_REPLIES_KEY = "transport/shared_memory/transport_optimization/enabled"
"""Zenoh's setting that copies every reply over 3 kB to a peer on the same machine into a
shared-memory pool of 16 MiB, which the service turns off (without a Zenoh file): the pool cost
the service 27 MB of memory of its own (USS after 20k plans: 68.0 MB with it, 40.5 MB without)
for no measurable gain in round trip (loopback, 28 kB replies: 1.44-1.52 ms either way, over 4
interleaved runs)."""

_ENCODINGS = {JSON: zenoh.Encoding(JSON), MSGPACK: zenoh.Encoding(MSGPACK)}


class SessionError(ConfigError):
    """The Zenoh session could not open. ``reason``: Zenoh's text, its source location dropped
    (``twinarm.cli._serve`` turns it into advice)."""

    def __init__(self, reason: str) -> None:
        super().__init__(f"cannot open the Zenoh session: {reason}")
        self.reason = reason


@dataclass(frozen=True)
class _Pending:
    """A query taken in, waiting for its answer to be recorded and sent.

    Attributes:
        kind: the kind of query (``plan``, ``model``, ``ik``).
        query: the Zenoh query (replied to and dropped once the exchange is recorded).
        reply_key: the key of the queryable that took it (the reply's key).
        sequence: the instance's count of queries, from 1.
        received: arrival time, ns since the epoch.
        arrival: arrival time, ``time.monotonic()`` s (the planner's deadline counts from it).
        payload: the request's bytes.
        declared: the request's declared encoding, ``None`` if none.
    """

    kind: str
    query: zenoh.Query
    reply_key: str
    sequence: int
    received: int
    arrival: float
    payload: bytes
    declared: str | None


Answer = Callable[[_Pending], None]
"""How a kind of query is answered: given the query taken in, it answers it (now, through
:meth:`PlanningService._answer`) or hands it to the planner; it may raise ``RuntimeError``
while the service shuts down (the query then gets no reply)."""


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
            self.model,
            max_payload=config.max_payload,
            max_reply=config.max_reply,
            planner=planner,
            deadline_s=config.deadline_s,
        )
        self.answers: dict[str, Answer] = {
            "plan": self._answer_plan,
            "model": self._answer_model,
            "ik": self._answer_ik,
        }
        """Each kind of query served, and how it is answered: a kind's keys are
        ``<ns>/<kind>`` and ``<ns>/<kind>/<zid>`` (``twinarm.schemas._keys``)."""
        self.plan_key = shared_key(config.namespace, "plan")
        self.model_key = shared_key(config.namespace, "model")
        self.ik_key = shared_key(config.namespace, "ik")
        self.admission = Admission(config.max_pending)
        self.journal = Journal(None, self.model, config.log_dir, config.scene)
        self._given_session = session
        self._session: zenoh.Session | None = None
        self._planner_function = planner
        self._planner: Planner | None = None
        self._writing = threading.Lock()
        """Held while one exchange is recorded and replied to: one log writer, in order."""
        self._queryables: list[Any] = []
        """The instance's own queryables (the shared ones are :attr:`_shared`'s)."""
        self._token: Any = None
        """The instance's liveliness token, undeclared after the last reply is sent."""
        self._shared: SharedKeys | None = None
        self._stopped = threading.Event()
        self._live: Any = None
        """The live view (``--foxglove``), or ``None``."""

    # --- lifecycle ----------------------------------------------------------------------------

    def start(self) -> PlanningService:
        """Open the log and the session, declare the queryables and the token."""
        bound_retained_memory()
        self.journal = Journal.open(self.config, self.model)
        try:
            if self.config.foxglove is not None:
                from ._live_view import LiveView

                self._live = LiveView(self.model, self.config.foxglove)
            self._planner = planner_for(
                self.handler,
                self.config.workers,
                self._planner_function,
                express_s=self.config.express_ms / 1000,
                max_rss=self.config.worker_max_rss,
                max_vm=self.config.worker_max_vm,
            )
            self._session = self._given_session or self._open_session()
            namespace, zid = self.config.namespace, self.zid
            self._queryables = self._declare(
                {kind: own_key(namespace, kind, zid) for kind in self.answers}
            )
            self._token = self._session.liveliness().declare_token(self.token_key)
            self._shared = SharedKeys(
                self._session,
                namespace,
                zid,
                lambda: self._declare({kind: shared_key(namespace, kind) for kind in self.answers}),
            )
        except BaseException:
            self.stop()
            raise
        return self

    def _declare(self, keys: dict[str, str]) -> list[Any]:
        """Complete queryables on the key of each kind (see the module's docstring)."""
        assert self._session is not None
        return [
            self._session.declare_queryable(key, self._taker(kind, key), complete=True)
            for kind, key in keys.items()
        ]

    def _open_session(self) -> zenoh.Session:
        """The service's Zenoh session; :class:`SessionError` if it cannot open."""
        try:  # a malformed endpoint fails already in the configuration
            settings = service_config(
                self.config.zenoh_config,
                self.config.listen,
                self.config.connect,
                self.config.multicast_scouting,
            )
            if self.config.zenoh_config is None:  # a Zenoh file is taken as it is
                settings.insert_json5(SHM_REPLIES_KEY, "false")
            return zenoh.open(settings)
        except zenoh.ZError as error:
            raise SessionError(zenoh_reason(error)) from error

    def stop(self) -> None:
        """Stop taking queries, finish those in flight, close the session and the log."""
        if self._stopped.is_set():
            return
        self._stopped.set()
        if self._shared is not None:
            self._shared.close()
        for queryable in self._queryables:
            queryable.undeclare()
        self._queryables = []
        if self._planner is not None:
            self._planner.shutdown()  # the queries in flight are planned
        self.admission.drain()  # ... and their replies sent
        if self._token is not None:  # up until the last reply is sent: clients wait for it
            self._token.undeclare()
            self._token = None
        if self._session is not None and self._given_session is None:
            self._session.close()
        self.journal.close()
        if self._live is not None:
            self._live.close()
            self._live = None

    def __enter__(self) -> PlanningService:
        return self.start()

    def __exit__(self, *_: object) -> None:
        self.stop()

    @property
    def token_key(self) -> str:
        """The instance's liveliness token key ``<ns>/instances/<zid>``."""
        return instance_token(self.config.namespace, self.zid)

    @property
    def zid(self) -> str:
        """The instance's Zenoh session id (hex), which names its own keys."""
        session = self._session or self._given_session
        return str(session.zid()) if session is not None else "unknown"

    @property
    def instance_plan_key(self) -> str:
        """The instance's own plan key ``<ns>/plan/<zid>``."""
        return own_key(self.config.namespace, "plan", self.zid)

    @property
    def serves_shared_keys(self) -> bool:
        """Whether this instance answers the shared keys now (one instance of a namespace)."""
        return self._shared is not None and self._shared.held

    @property
    def log_paths(self) -> list[Path]:
        """The log files written so far (empty without a log)."""
        return self.journal.paths

    @property
    def log_stopped(self) -> str | None:
        """Why the log stopped while the service goes on serving (``None``: it has not)."""
        return self.journal.stopped

    @property
    def unlogged(self) -> int:
        """Queries served after the log stopped."""
        return self.journal.unlogged

    # --- queries ------------------------------------------------------------------------------

    def _taker(self, kind: str, key: str) -> Any:
        """The callback of the queryable on ``key`` answering ``kind`` queries."""

        def take(query: zenoh.Query) -> None:
            if self._take(kind, key, query) >= LARGE_PAYLOAD_BYTES:
                release_freed_memory()  # the payload's copies are gone with _take's frame

        return take

    def _take(self, kind: str, reply_key: str, query: zenoh.Query) -> int:
        """Zenoh's callback thread: stamp the query, then answer it or hand it to the planner.
        Returns the payload's size, bytes."""
        received = time.time_ns()
        arrival = time.monotonic()
        sequence = self.admission.stamp()
        try:
            payload, declared = _read(query)
        except Exception:
            LOG.exception("query %d on %s could not be read", sequence, reply_key)
            query.drop()
            return 0
        pending = _Pending(kind, query, reply_key, sequence, received, arrival, payload, declared)
        self.admission.enter()
        try:
            self.answers[kind](pending)
        except RuntimeError:  # shutting down: the query gets no reply
            query.drop()
            self.admission.leave()
        except Exception as error:  # a bug: answer INTERNAL, keep serving
            LOG.exception("query %d on %s failed", sequence, reply_key)
            self._answer(pending, internal_outcome(error))
        return len(payload)

    def _answer_model(self, pending: _Pending) -> None:
        """A model query: the model document, on the spot."""
        self._answer(pending, self.handler.model_document(pending.declared))

    def _answer_ik(self, pending: _Pending) -> None:
        """An ik query: refused on the spot if too large, else handed to the planner processes,
        which hold the kernels its clearance checks need (or answered ``BUSY``)."""
        if len(pending.payload) > self.handler.max_payload:  # refused without solving
            self._answer(pending, self.handler.ik(pending.payload, pending.declared))
            return
        self._admit(pending, IK)

    def _answer_plan(self, pending: _Pending) -> None:
        """A plan query: refused on the spot if too large, else handed to the planner (or
        answered ``BUSY``)."""
        if len(pending.payload) > self.handler.max_payload:  # refused without planning
            self._answer(pending, self.handler.plan(pending.payload, pending.declared))
            return
        self._admit(pending, PLAN)

    def _admit(self, pending: _Pending, kind: str) -> None:
        """Hand a query of ``kind`` to the planner, or answer ``BUSY``."""
        assert self._planner is not None
        admitted = self.admission.submit(
            self._planner, pending.payload, pending.declared, pending.arrival, kind
        )
        if isinstance(admitted, Outcome):
            self._answer(pending, admitted)
        else:
            admitted.add_done_callback(lambda done: self._planned(pending, done))

    def _planned(self, pending: _Pending, done: Future[Outcome]) -> None:
        """A plan's answer is ready (in a worker, or failed there): answer the query."""
        try:
            outcome = done.result()
        except Exception as error:  # a worker process died, or a bug
            LOG.error("query %d on %s failed: %s", pending.sequence, pending.reply_key, error)
            outcome = internal_outcome(error)
        self._answer(pending, outcome)

    def _answer(self, pending: _Pending, outcome: Outcome) -> None:
        """Record the exchange (flushed), then reply, under the writing lock (any thread)."""
        try:
            with self._writing, pending.query:
                self._finish(pending, outcome)
        except Exception:
            LOG.exception(
                "query %d on %s could not be answered", pending.sequence, pending.reply_key
            )
        finally:
            self.admission.leave()

    def _finish(self, pending: _Pending, outcome: Outcome) -> None:
        """Record the exchange (flushed), then send the reply or the error."""
        if not outcome.ok:
            LOG.warning(
                "query %d on %s refused: %s", pending.sequence, pending.reply_key, outcome.code
            )
        self.journal.record(
            pending.kind,
            pending.sequence,
            pending.received,
            pending.payload,
            pending.declared,
            outcome,
        )
        if self._live is not None and pending.kind == "plan":  # queued, never waited for
            self._live.offer(
                pending.sequence, pending.payload, outcome.payload, outcome.encoding, outcome.ok
            )
        encoding = _ENCODINGS[outcome.encoding]
        if outcome.ok:
            pending.query.reply(pending.reply_key, outcome.payload, encoding=encoding)
        else:
            pending.query.reply_err(outcome.payload, encoding=encoding)


def _read(query: zenoh.Query) -> tuple[bytes, str | None]:
    """A query's payload bytes (empty if none) and declared encoding (``None`` if none)."""
    payload = query.payload.to_bytes() if query.payload is not None else b""
    declared = str(query.encoding) if query.encoding is not None else None
    return payload, declared
