"""Planner worker processes: plan queries answered outside the service's own process.

Planning is numpy and Python; threads share one interpreter lock, so a service planning on
threads uses one core whatever its worker count. :class:`PlannerPool` runs ``workers`` processes
instead, started with the ``spawn`` method (a Zenoh session and its threads do not survive a
fork; the service process holds one). Each process builds one :class:`~.handler.Handler` for
the model when it starts and then answers ``(payload bytes, declared encoding)`` with an
:class:`~.handler.Outcome`: the same function on the same model as in the service's process,
so the reply bytes are the same (determinism), whichever process planned.

A worker process ignores SIGINT and SIGTERM (the service drains and then stops its pool; Ctrl-C
in a terminal signals the whole process group) and exits when the service process dies, even
by SIGKILL. If a worker dies anyway, the queries it held are answered ``INTERNAL`` and the pool
is started afresh for the next query.

``workers = 0`` plans on one thread of the service's process instead (:class:`ThreadPlanner`):
no process start-up, for tests and small machines.
"""

from __future__ import annotations

import logging
import multiprocessing
import os
import signal
import threading
from concurrent.futures import Future, ProcessPoolExecutor, ThreadPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from typing import Protocol

from twinarm.planner import RobotModel

from .handler import Handler, Outcome, PlanFunction
from .memory import bound_retained_memory

LOG = logging.getLogger("twinarm.service")

START_TIMEOUT_S = 120.0
"""Longest wait (s) for every worker process to have loaded the model and the planner."""
START_METHOD = "spawn"
"""How worker processes start: a fresh interpreter (never ``fork`` a process holding Zenoh)."""

_handler: Handler | None = None
"""The worker process's handler (set by :func:`_start_worker`)."""
_ready: threading.Barrier | None = None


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


class PlannerPool:
    """``workers`` planner processes, each with its own handler for ``model``.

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
        self._lock = threading.Lock()
        self._executor = self._new_executor()
        self.restarts = 0
        """Times the pool was started afresh after a worker process died."""

    def _new_executor(self) -> ProcessPoolExecutor:
        barrier = self._context.Barrier(self.workers)
        return ProcessPoolExecutor(
            self.workers,
            mp_context=self._context,
            initializer=_start_worker,
            initargs=(*self._settings, logging.getLogger().getEffectiveLevel(), barrier),
        )

    def wait_ready(self) -> list[int]:
        """Start every worker process and wait until each has loaded the planner; returns
        their process ids. Raises :class:`RuntimeError` if they do not come up in
        :data:`START_TIMEOUT_S`."""
        futures = [self._executor.submit(_wait_ready) for _ in range(self.workers)]
        try:
            return sorted(future.result(timeout=START_TIMEOUT_S) for future in futures)
        except Exception as error:
            raise RuntimeError(
                f"the {self.workers} planner worker processes did not start: "
                f"{type(error).__name__}: {error}"
            ) from error

    def submit(self, payload: bytes, declared: str | None) -> Future[Outcome]:
        """Plan one query in a worker process."""
        with self._lock:
            try:
                return self._executor.submit(_answer, payload, declared)
            except BrokenProcessPool:
                LOG.error("a planner worker process died; starting the pool afresh")
                self._executor.shutdown(wait=False, cancel_futures=True)
                self._executor = self._new_executor()
                self.restarts += 1
                return self._executor.submit(_answer, payload, declared)

    def shutdown(self) -> None:
        with self._lock:
            self._executor.shutdown(wait=True)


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


def _start_worker(
    model: RobotModel,
    max_payload: int,
    max_reply: int,
    planner: PlanFunction | None,
    log_level: int,
    ready: threading.Barrier,
) -> None:
    """Initialise a worker process: signals, parent watch, logging, the handler."""
    global _handler, _ready
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, signal.SIG_IGN)
    threading.Thread(target=_exit_with_parent, name="twinarm-parent-watch", daemon=True).start()
    logging.basicConfig(level=log_level, format="%(asctime)s %(name)s %(levelname)s %(message)s")
    logging.captureWarnings(True)  # as the service: numpy's warnings become log records
    bound_retained_memory()
    _handler = Handler(model, max_payload=max_payload, max_reply=max_reply, planner=planner)
    _handler.planner()  # import the planner now, not on the first query
    _ready = ready


def _exit_with_parent() -> None:
    """Wait for the service process to end (however it ends), then end this one."""
    parent = multiprocessing.parent_process()
    if parent is not None:
        parent.join()
        os._exit(0)


def _wait_ready() -> int:
    """Block until every worker process of the pool runs this; returns this one's id."""
    assert _ready is not None
    _ready.wait(timeout=START_TIMEOUT_S)
    return os.getpid()


def _answer(payload: bytes, declared: str | None) -> Outcome:
    assert _handler is not None, "the worker process was not initialised"
    return _handler.plan(payload, declared)


__all__ = ["Planner", "PlannerPool", "ThreadPlanner", "planner_for"]
