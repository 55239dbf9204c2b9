"""Planner worker processes: plan queries answered outside the service's own process.

Planning is numpy and Python; threads share one interpreter lock, so a service planning on
threads uses one core whatever its worker count. :class:`PlannerPool` runs ``workers`` processes
instead. They are forked by a fork server (the ``forkserver`` start method): a fresh
interpreter the service starts (a Zenoh session and its threads do not survive a fork, and the
service process holds one; the fork server never opens one) which imports the planner and numpy
once (:data:`PRELOAD`), so that the workers share those pages instead of each loading its own
copy (2 workers: 10 MB of memory of their own each, against 24.5 MB when each was a fresh
interpreter; a replacement worker starts without the imports). Each process builds one
:class:`~.handler.Handler` for the model when it starts and then answers ``(payload bytes,
declared encoding)`` with an :class:`~.handler.Outcome`: the same function on the same model as
in the service's process, so the reply bytes are the same (determinism), whichever process
planned.

A worker process ignores SIGINT and SIGTERM (the service drains and then stops its pool; Ctrl-C
in a terminal signals the whole process group) and exits when the service process dies, even
by SIGKILL (its end of the pipe closes). If a worker dies anyway, the query it held is answered
``INTERNAL`` and another process takes its place.

``workers = 0`` plans on one thread of the service's process instead (:class:`ThreadPlanner`):
no process start-up, for tests and small machines.
"""

from __future__ import annotations

import contextlib
import gc
import logging
import multiprocessing
import os
import signal
import threading
import time
from collections import deque
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field
from multiprocessing.connection import Connection
from multiprocessing.process import BaseProcess
from typing import Protocol

from twinarm.planner import RobotModel

from .handler import Handler, Outcome, PlanFunction
from .memory import bound_retained_memory

LOG = logging.getLogger("twinarm.service")

START_TIMEOUT_S = 120.0
"""Longest wait (s) for every worker process to have loaded the model and the planner."""
START_METHOD = "forkserver"
"""How worker processes start: forked from a fresh interpreter (never ``fork`` a process holding
Zenoh) that has imported :data:`PRELOAD`, so that the workers share its pages."""
PRELOAD = ["twinarm.service.workers"]
"""Modules the fork server imports before it forks workers: the planner, numpy, the handler."""


class Planner(Protocol):
    """Where plan queries are answered: processes or a thread."""

    def submit(self, payload: bytes, declared: str | None) -> Future[Outcome]:
        """Plan one query; the future holds its :class:`Outcome`."""
        ...

    def shutdown(self) -> None:
        """Finish the queries submitted, then stop."""
        ...


class ThreadPlanner:
    """Plans on one thread of the service's own process (``workers = 0``)."""

    def __init__(self, handler: Handler) -> None:
        self._handler = handler
        self._executor = ThreadPoolExecutor(1, thread_name_prefix="twinarm-planner")

    def submit(self, payload: bytes, declared: str | None) -> Future[Outcome]:
        return self._executor.submit(self._handler.plan, payload, declared)

    def shutdown(self) -> None:
        self._executor.shutdown(wait=True)


class WorkerDiedError(RuntimeError):
    """A planner worker process ended while it held a query."""


@dataclass(eq=False)
class _Worker:
    """One planner process, the service's end of its pipe, and the query it holds."""

    process: BaseProcess
    connection: Connection
    ready: threading.Event = field(default_factory=threading.Event)
    pid: int = 0
    holding: Future[Outcome] | None = None


class PlannerPool:
    """``workers`` planner processes, each with its own handler for ``model``.

    Each process has a pipe of its own: a query is sent to an idle process, or waits in a
    queue (first in, first out) until one is idle; one thread per process reads its answers
    and hands it the next query. (``concurrent.futures.ProcessPoolExecutor`` passes every
    query through two more threads: ~0.25 ms of the service's time a query.)

    Args:
        model: the robot model served.
        workers: processes, at least 1.
        max_payload: largest request payload, bytes (see :class:`Handler`).
        max_reply: largest plan reply, bytes.
        planner: the planning function (picklable: a module-level function); ``None`` uses
            ``twinarm.planner.plan``.
    """

    def __init__(
        self,
        model: RobotModel,
        workers: int,
        max_payload: int,
        max_reply: int,
        planner: PlanFunction | None = None,
    ) -> None:
        if workers < 1:
            raise ValueError(f"a planner pool needs at least 1 worker, got {workers}")
        self.workers = workers
        self._settings = (model, max_payload, max_reply, planner)
        self._context = multiprocessing.get_context(START_METHOD)
        if START_METHOD == "forkserver":
            self._context.set_forkserver_preload(PRELOAD)
        self._changed = threading.Condition()
        self._idle: deque[_Worker] = deque()
        self._waiting: deque[tuple[bytes, str | None, Future[Outcome]]] = deque()
        self._closing = False
        self.restarts = 0
        """Worker processes started afresh after one died."""
        self._pool = [self._start_worker() for _ in range(workers)]

    def _start_worker(self) -> _Worker:
        ours, theirs = self._context.Pipe()
        process = self._context.Process(
            target=_serve,
            args=(theirs, *self._settings, logging.getLogger().getEffectiveLevel()),
            name="twinarm-planner",
            daemon=True,
        )
        process.start()
        theirs.close()  # the worker sees the end of the pipe when this process ends
        worker = _Worker(process, ours)
        threading.Thread(
            target=self._read_answers, args=(worker,), name="twinarm-planner-reader", daemon=True
        ).start()
        return worker

    def wait_ready(self) -> list[int]:
        """Wait until every worker process has loaded the planner; returns their process ids.
        Raises :class:`RuntimeError` if one does not come up within :data:`START_TIMEOUT_S`."""
        deadline = time.monotonic() + START_TIMEOUT_S
        for worker in list(self._pool):
            if not worker.ready.wait(max(deadline - time.monotonic(), 0.0)) or not worker.pid:
                raise RuntimeError(
                    f"the {self.workers} planner worker processes did not start within "
                    f"{START_TIMEOUT_S:g} s (exit code {worker.process.exitcode})"
                )
        return sorted(worker.pid for worker in self._pool)

    def submit(self, payload: bytes, declared: str | None) -> Future[Outcome]:
        """Plan one query in a worker process."""
        future: Future[Outcome] = Future()
        with self._changed:
            if self._closing:
                raise RuntimeError("the planner pool is shut down")
            if not self._idle:
                self._waiting.append((payload, declared, future))
                return future
            worker = self._idle.popleft()
            worker.holding = future
        _send(worker, (payload, declared))
        return future

    def _read_answers(self, worker: _Worker) -> None:
        """A worker's reader thread: its readiness, then each answer; replaces it if it dies."""
        try:
            worker.pid = worker.connection.recv()
        except (EOFError, OSError):
            worker.ready.set()
            self._lost(worker)
            return
        worker.ready.set()
        self._idle_or_next(worker)
        while True:
            try:
                outcome = worker.connection.recv()
            except (EOFError, OSError):
                self._lost(worker)
                return
            future = worker.holding
            self._idle_or_next(worker)
            if future is not None:
                future.set_result(outcome)

    def _idle_or_next(self, worker: _Worker) -> None:
        """Give ``worker`` the query waiting longest, or mark it idle."""
        with self._changed:
            if not self._waiting:
                worker.holding = None
                self._idle.append(worker)
                self._changed.notify_all()
                return
            payload, declared, worker.holding = self._waiting.popleft()
        _send(worker, (payload, declared))

    def _lost(self, worker: _Worker) -> None:
        """``worker`` ended: fail the query it held, start another (unless shutting down)."""
        worker.connection.close()
        worker.process.join(timeout=START_TIMEOUT_S)
        with self._changed:
            held, worker.holding = worker.holding, None
            if worker in self._idle:
                self._idle.remove(worker)
            if not self._closing:
                LOG.error(
                    "a planner worker process (pid %s) ended with exit code %s; starting another",
                    worker.pid,
                    worker.process.exitcode,
                )
                self._pool.remove(worker)
                self._pool.append(self._start_worker())
                self.restarts += 1
            self._changed.notify_all()
        if held is not None:
            held.set_exception(
                WorkerDiedError(
                    "the planner worker process terminated abruptly while planning this "
                    f"query (exit code {worker.process.exitcode})"
                )
            )

    def shutdown(self) -> None:
        """Let the workers finish every query submitted, then stop them."""
        with self._changed:
            self._closing = True
            self._changed.wait_for(
                lambda: not self._waiting and all(w.holding is None for w in self._pool)
            )
            workers = list(self._pool)
        for worker in workers:
            _send(worker, None)
        for worker in workers:
            worker.process.join(timeout=START_TIMEOUT_S)


def _send(worker: _Worker, message: object) -> None:
    """Send ``message`` to ``worker``; if it has died, its reader thread deals with that."""
    with contextlib.suppress(OSError):
        worker.connection.send(message)


def planner_for(
    handler: Handler, workers: int, planner: PlanFunction | None = None
) -> ThreadPlanner | PlannerPool:
    """A :class:`ThreadPlanner` for ``workers = 0``, else a started :class:`PlannerPool`."""
    if workers == 0:
        return ThreadPlanner(handler)
    pool = PlannerPool(handler.model, workers, handler.max_payload, handler.max_reply, planner)
    try:
        pool.wait_ready()
    except BaseException:
        pool.shutdown()
        raise
    return pool


# --- in the worker process ----------------------------------------------------------------------


def _serve(
    connection: Connection,
    model: RobotModel,
    max_payload: int,
    max_reply: int,
    planner: PlanFunction | None,
    log_level: int,
) -> None:
    """A worker process: load the handler, say so, then answer queries until told to stop
    (``None``) or until the service's end of the pipe closes (the service ended)."""
    gc.freeze()  # the collector leaves the fork server's objects (and their shared pages) alone
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, signal.SIG_IGN)
    logging.basicConfig(level=log_level, format="%(asctime)s %(name)s %(levelname)s %(message)s")
    logging.captureWarnings(True)  # as the service: numpy's warnings become log records
    bound_retained_memory()
    handler = Handler(model, max_payload=max_payload, max_reply=max_reply, planner=planner)
    handler.planner()  # import the planner now, not on the first query
    connection.send(os.getpid())
    while True:
        try:
            query = connection.recv()
        except (EOFError, OSError):
            return
        if query is None:
            return
        connection.send(handler.plan(*query))


__all__ = ["Planner", "PlannerPool", "ThreadPlanner", "WorkerDiedError", "planner_for"]
