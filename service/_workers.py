"""Planner worker processes: plan queries answered outside the service's own process.

Planning is numpy and Python; threads share one interpreter lock, so a service planning on
threads uses one core whatever its worker count. :class:`PlannerPool` runs ``workers`` processes
instead. They are forked by a fork server (the ``forkserver`` start method): a fresh
interpreter the service starts (a Zenoh session and its threads do not survive a fork, and the
service process holds one; the fork server never opens one) which imports the planner, numpy
and the planner's compiled kernels once (:data:`PRELOAD`), so that the workers share those
pages instead of each loading its own copy (2 workers: 10 MB of memory of their own each,
against 24.5 MB when each was a fresh interpreter; with the kernels 13 MB of their own, 89 MB
resident; a replacement worker starts without the imports). Each process builds one
:class:`~.handler.Handler` for the model when it starts and then answers ``(payload bytes,
declared encoding)`` with an :class:`~.handler.Outcome`: the same function on the same model as
in the service's process, so the reply bytes are the same (determinism), whichever process
planned.

A worker process ignores SIGINT and SIGTERM (the service drains and then stops its pool; Ctrl-C
in a terminal signals the whole process group) and exits when the service process dies, even
by SIGKILL (its end of the pipe closes). If a worker dies anyway, the query it held is answered
``INTERNAL`` and another process takes its place.

Two lanes (:class:`PlannerPool`): every query goes first to one express process, which answers
what is cheap and exactly the full answer (a refusal, or a ``direct`` plan that settles an
``auto`` or ``direct`` query, within ``express_ms``), and hands the rest on to the ``workers``
bulk processes, first in, first out. A cheap plan thus never waits for a slow one. A process
whose resident memory grew past ``worker_max_rss_mb`` is replaced between queries; each has
an address-space ceiling of ``worker_max_vm_mb`` as the last net.

``workers = 0`` plans on one thread of the service's process instead (:class:`ThreadPlanner`,
one lane, first in, first out): no process start-up, for tests and small machines.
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
from functools import partial
from multiprocessing.connection import Connection
from multiprocessing.process import BaseProcess
from typing import Final, Protocol

from twinarm.planner import RobotModel, kernels

from ._memory import bound_retained_memory
from .config import (
    DEFAULT_DEADLINE_S,
    DEFAULT_EXPRESS_MS,
    DEFAULT_WORKER_MAX_RSS_MB,
    DEFAULT_WORKER_MAX_VM_MB,
    MIB,
)
from .handler import Handler, Outcome, PlanFunction

LOG = logging.getLogger("twinarm.service")

START_TIMEOUT_S = 120.0
"""Longest wait (s) for every worker process to have loaded the model and the planner."""
START_METHOD: Final = "forkserver"
"""How worker processes start: forked from a fresh interpreter (never ``fork`` a process holding
Zenoh) that has imported :data:`PRELOAD`, so that the workers share its pages."""
PRELOAD = ["twinarm.service._workers", *(f"twinarm.planner.kernels.{m}" for m in kernels.MODULES)]
"""Modules the fork server imports before it forks workers: the planner, numpy, the handler,
and the planner's compiled kernels (numba; compiled, or loaded from their cache, as they are
imported), so that every worker starts with them loaded and shares their pages."""
EXPRESS = "express"
"""The lane of cheap answers (:meth:`Handler.express`)."""
BULK = "bulk"
"""The lane of full plans."""
EXPRESS_GRACE_S = 0.25
"""How long (s) past the express lane's bound an express process may hold a query before it
is killed and replaced (the last net under the planner's own deadline)."""
BULK_NICE = 10
"""Scheduling priority increment of the bulk processes (``nice``): on busy cores the express
process and the service's own threads run first."""
PAGE_BYTES = os.sysconf("SC_PAGE_SIZE") if hasattr(os, "sysconf") else 4096
"""Bytes of a memory page (``/proc/self/statm`` counts pages)."""


class BusyError(RuntimeError):
    """As many queries as allowed are waiting for a planner: the new one is refused."""


PLAN = "plan"
"""A plan query (:meth:`Handler.plan`, or :meth:`Handler.express` in the express lane)."""
IK = "ik"
"""An inverse-kinematics query (:meth:`Handler.ik`): closed form, answered in full by any lane
(an express process that overruns its bound is replaced and the query goes to the bulk lane, as
for a plan)."""


class Planner(Protocol):
    """Where plan and ik queries are answered: processes or a thread (the planner's kernels are
    loaded there, not in the process that holds the Zenoh session)."""

    def submit(
        self,
        payload: bytes,
        declared: str | None,
        arrival: float,
        max_waiting: int,
        kind: str = PLAN,
    ) -> Future[Outcome]:
        """Answer one query of ``kind`` (:data:`PLAN`, :data:`IK`) that arrived at ``arrival``
        (``time.monotonic()``, s); the future holds its :class:`Outcome`. Raises
        :class:`BusyError` if ``max_waiting`` queries are waiting for a planner already (those
        being planned not counted)."""
        ...

    @property
    def waiting(self) -> int:
        """Queries waiting for a planner (not those being planned)."""
        ...

    def shutdown(self) -> None:
        """Finish the queries submitted, then stop."""
        ...


class ThreadPlanner:
    """Plans on one thread of the service's own process (``workers = 0``), first in, first
    out."""

    def __init__(self, handler: Handler) -> None:
        handler.warm()  # this process plans: its kernels are loaded before the service is ready
        self._handler = handler
        self._executor = ThreadPoolExecutor(1, thread_name_prefix="twinarm-planner")
        self._lock = threading.Lock()
        self._waiting = 0

    @property
    def waiting(self) -> int:
        return self._waiting

    def submit(
        self,
        payload: bytes,
        declared: str | None,
        arrival: float,
        max_waiting: int,
        kind: str = PLAN,
    ) -> Future[Outcome]:
        with self._lock:
            if self._waiting >= max_waiting:
                raise BusyError(f"{self._waiting} queries are waiting")
            self._waiting += 1
        try:
            return self._executor.submit(self._plan, payload, declared, arrival, kind)
        except BaseException:
            self._taken()
            raise

    def _plan(self, payload: bytes, declared: str | None, arrival: float, kind: str) -> Outcome:
        self._taken()
        if kind == IK:
            return self._handler.ik(payload, declared)
        return self._handler.plan(payload, declared, arrival)

    def _taken(self) -> None:
        with self._lock:
            self._waiting -= 1

    def shutdown(self) -> None:
        self._executor.shutdown(wait=True)


class WorkerDiedError(RuntimeError):
    """A planner worker process ended while it held a query."""


@dataclass(eq=False)
class _Query:
    """A plan query in the pool: its bytes, its arrival (``time.monotonic()``, s), its answer."""

    payload: bytes
    declared: str | None
    arrival: float
    kind: str = PLAN
    future: Future[Outcome] = field(default_factory=Future)


@dataclass(eq=False)
class _Worker:
    """One planner process of a lane, the service's end of its pipe, and the query it holds.

    Attributes:
        taken: when it took the query it holds (``time.monotonic()``, s).
        retiring: it is being replaced (it grew past the memory threshold, or overran the
            express lane's bound); it takes no more queries.
    """

    lane: str
    process: BaseProcess
    connection: Connection
    ready: threading.Event = field(default_factory=threading.Event)
    pid: int = 0
    holding: _Query | None = None
    taken: float = 0.0
    retiring: bool = False


class PlannerPool:
    """``workers`` bulk planner processes, and one express process, each with its own handler.

    Each process has a pipe of its own: a query is sent to an idle process of its lane, or
    waits in the lane's queue (first in, first out) until one is idle; one thread per process
    reads its answers and hands it the next query. (``concurrent.futures.ProcessPoolExecutor``
    passes every query through two more threads: ~0.25 ms of the service's time a query.)

    **Lanes.** With ``express_s`` > 0 every query goes first to the express process, which
    answers only what is cheap and exactly the full answer (:meth:`Handler.express`: a refused
    request, or the ``direct`` candidate that settles an ``auto`` or ``direct`` query) and hands
    everything else back; that query then waits in the bulk lane for a full plan. The
    planner's deadline stops the ``direct`` attempt ``express_s`` after it began (the query
    goes on to the bulk lane); an express process that still holds a query past ``express_s``
    plus :data:`EXPRESS_GRACE_S` (work the deadline does not cover, e.g. encoding a long reply)
    is killed and replaced, and the query goes to the bulk lane. The bulk processes run at a lower
    scheduling priority (:data:`BULK_NICE`), so that the express process and the service's
    own threads get a core when they need one. A cheap plan thus waits for at most the express
    attempts ahead of it, never for a slow plan. The lanes share the work: a new query goes
    straight to an idle bulk process when the express process is busy, and a bulk process
    with nothing of its own takes the express lane's oldest (its full answer is the same).

    **Growth.** A process whose resident memory is past ``max_rss`` bytes after a query is
    replaced by a fresh one before it takes the next (its lane keeps its count of processes).

    Args:
        model: the robot model served.
        workers: bulk processes, at least 1.
        max_payload: largest request payload, bytes (see :class:`Handler`).
        max_reply: largest plan reply, bytes.
        planner: the planning function (picklable: a module-level function); ``None`` uses
            ``twinarm.planner.plan``.
        express_s: the express lane's bound on its attempt, s; ``0``: no express lane.
        max_rss: resident memory, bytes, past which a process is replaced.
        max_vm: address space, bytes, of each process (``RLIMIT_AS``): the last net under the
            planner's own work bounds, an allocation past it fails (``MemoryError``, answered
            ``INTERNAL``); ``0``: none.
        deadline_s: the handlers' deadline for a query without ``options.timeout``, s.
    """

    def __init__(
        self,
        model: RobotModel,
        workers: int,
        max_payload: int,
        max_reply: int,
        planner: PlanFunction | None = None,
        *,
        express_s: float = DEFAULT_EXPRESS_MS / 1000,
        max_rss: int = int(DEFAULT_WORKER_MAX_RSS_MB * MIB),
        max_vm: int = int(DEFAULT_WORKER_MAX_VM_MB * MIB),
        deadline_s: float = DEFAULT_DEADLINE_S,
    ) -> None:
        if workers < 1:
            raise ValueError(f"a planner pool needs at least 1 worker, got {workers}")
        self.workers = workers
        self.express_s = express_s
        self.max_rss = max_rss
        self._settings = (model, max_payload, max_reply, planner, deadline_s, express_s, max_vm)
        self._context = multiprocessing.get_context(START_METHOD)
        if START_METHOD == "forkserver":
            self._context.set_forkserver_preload(PRELOAD)
        self._changed = threading.Condition()
        self._lanes = (EXPRESS, BULK) if express_s > 0 else (BULK,)
        self._idle: dict[str, deque[_Worker]] = {lane: deque() for lane in self._lanes}
        self._queues: dict[str, deque[_Query]] = {lane: deque() for lane in self._lanes}
        self._closing = False
        self._stopping = threading.Event()
        """Set at shutdown: the express watchdog ends."""
        self.restarts = 0
        """Worker processes started afresh after one died (or was killed over its bound)."""
        self.replaced = 0
        """Worker processes replaced between queries for their memory."""
        self.expressed = 0
        """Queries answered by the express lane."""
        self._pool = [self._start_worker(BULK) for _ in range(workers)]
        if express_s > 0:
            self._pool.append(self._start_worker(EXPRESS))
            threading.Thread(
                target=self._watch_express, name="twinarm-express-watch", daemon=True
            ).start()

    def _start_worker(self, lane: str) -> _Worker:
        ours, theirs = self._context.Pipe()
        process = self._context.Process(
            target=_serve,
            args=(theirs, lane, *self._settings, logging.getLogger().getEffectiveLevel()),
            name=f"twinarm-planner-{lane}",
            daemon=True,
        )
        process.start()
        theirs.close()  # the worker sees the end of the pipe when this process ends
        worker = _Worker(lane, process, ours)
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
                    f"the {len(self._pool)} planner worker processes did not start within "
                    f"{START_TIMEOUT_S:g} s (exit code {worker.process.exitcode})"
                )
        return sorted(worker.pid for worker in self._pool)

    def pids(self, lane: str = BULK) -> list[int]:
        """The process ids of the lane's ready processes now."""
        with self._changed:
            return sorted(w.pid for w in self._pool if w.lane == lane and w.pid)

    @property
    def waiting(self) -> int:
        """Queries waiting in the lanes' queues (not those a process holds)."""
        return sum(len(queue) for queue in self._queues.values())

    def submit(
        self,
        payload: bytes,
        declared: str | None,
        arrival: float | None = None,
        max_waiting: int | None = None,
        kind: str = PLAN,
    ) -> Future[Outcome]:
        """Answer one query (see :class:`Planner`), express lane first if there is one."""
        query = _Query(payload, declared, time.monotonic() if arrival is None else arrival, kind)
        with self._changed:
            if self._closing:
                raise RuntimeError("the planner pool is shut down")
            if max_waiting is not None and self.waiting >= max_waiting:
                raise BusyError(f"{self.waiting} queries are waiting")
            idle_bulk = self._idle[BULK] and not self._idle.get(EXPRESS)
            worker = self._assign(BULK if idle_bulk else self._lanes[0], query)
        _hand(worker)
        return query.future

    def _assign(self, lane: str, query: _Query) -> _Worker | None:
        """Give ``query`` to an idle process of ``lane`` (returned: send it the query), or queue
        it there (``None``). Called with :attr:`_changed` held."""
        if not self._idle[lane]:
            self._queues[lane].append(query)
            return None
        worker = self._idle[lane].popleft()
        worker.holding, worker.taken = query, time.monotonic()
        return worker

    def _read_answers(self, worker: _Worker) -> None:
        """A worker's reader thread: its readiness, then each answer; replaces it if it dies
        or grew past the memory threshold."""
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
                outcome, rss = worker.connection.recv()
            except (EOFError, OSError):
                self._lost(worker)
                return
            query = worker.holding
            if query is not None and outcome is None:  # the express lane hands it on
                with self._changed:  # before this worker lets go of it: shutdown waits for it
                    bulk = self._assign(BULK, query)
                _hand(bulk)
                query = None
            retired = rss > self.max_rss and self._replace(worker, rss)
            if not retired:
                self._idle_or_next(worker)
            if query is not None:
                if worker.lane == EXPRESS:
                    self.expressed += 1
                query.future.set_result(outcome)
            if retired:
                _send(worker, None)
                worker.process.join(timeout=START_TIMEOUT_S)
                worker.connection.close()
                return

    def _idle_or_next(self, worker: _Worker) -> None:
        """Give ``worker`` the query of its lane waiting longest (a bulk process with none: of
        the express lane), or mark it idle."""
        with self._changed:
            queue = self._queues[worker.lane]
            if not queue and worker.lane == BULK and EXPRESS in self._queues:
                queue = self._queues[EXPRESS]
            if not queue:
                worker.holding = None
                self._idle[worker.lane].append(worker)
                self._changed.notify_all()
                return
            worker.holding, worker.taken = queue.popleft(), time.monotonic()
        _hand(worker)

    def _replace(self, worker: _Worker, rss: int) -> bool:
        """Take ``worker``, which grew to ``rss`` bytes, out of its lane and start a fresh
        process in its place; False (nothing done) while shutting down."""
        with self._changed:
            if self._closing or worker not in self._pool:
                return False
            LOG.info(
                "replacing planner process %s (%s lane): its resident memory %.0f MiB is past "
                "%.0f MiB",
                worker.pid,
                worker.lane,
                rss / MIB,
                self.max_rss / MIB,
            )
            worker.retiring, worker.holding = True, None
            self._pool.remove(worker)
            self._pool.append(self._start_worker(worker.lane))
            self.replaced += 1
            self._changed.notify_all()
        return True

    def _watch_express(self) -> None:
        """Kill an express process that holds a query past its bound (the query goes to the
        bulk lane, see :meth:`_lost`); looks twice per bound, on a clock of its own (not woken
        by every answer)."""
        bound = self.express_s + EXPRESS_GRACE_S
        while not self._stopping.wait(bound / 2):
            now = time.monotonic()
            with self._changed:
                for worker in self._pool:
                    if (
                        worker.lane == EXPRESS
                        and worker.holding is not None
                        and now - worker.taken > bound
                        and worker.process.is_alive()
                    ):
                        LOG.info(
                            "the express planner process %s held a query for over %.3g s: "
                            "killing it, the query goes to the bulk lane",
                            worker.pid,
                            bound,
                        )
                        worker.retiring = True
                        worker.process.kill()

    def _lost(self, worker: _Worker) -> None:
        """``worker`` ended: fail the query it held (an express one goes to the bulk lane),
        start another (shutting down: only if queries wait for its lane)."""
        worker.connection.close()
        worker.process.join(timeout=START_TIMEOUT_S)
        bulk = None
        with self._changed:
            held, worker.holding = worker.holding, None
            if worker in self._idle[worker.lane]:
                self._idle[worker.lane].remove(worker)
            if worker in self._pool and (not self._closing or self._queues[worker.lane]):
                LOG.log(
                    logging.INFO if worker.retiring else logging.ERROR,
                    "a planner worker process (pid %s, %s lane) ended with exit code %s; "
                    "starting another",
                    worker.pid,
                    worker.lane,
                    worker.process.exitcode,
                )
                self._pool.remove(worker)
                self._pool.append(self._start_worker(worker.lane))
                self.restarts += 1
            if held is not None and worker.lane == EXPRESS:
                bulk = self._assign(BULK, held)
                held = None
            self._changed.notify_all()
        _hand(bulk)
        if held is not None:
            held.future.set_exception(
                WorkerDiedError(
                    "the planner worker process terminated abruptly while planning this "
                    f"query (exit code {worker.process.exitcode})"
                )
            )

    def shutdown(self) -> None:
        """Let the workers finish every query submitted, then stop them."""
        self._stopping.set()
        with self._changed:
            self._closing = True
            self._changed.wait_for(
                lambda: not self.waiting and all(w.holding is None for w in self._pool)
            )
            workers = list(self._pool)
        for worker in workers:
            _send(worker, None)
        for worker in workers:
            worker.process.join(timeout=START_TIMEOUT_S)


def _hand(worker: _Worker | None) -> None:
    """Send ``worker`` the query it now holds (nothing for ``None``)."""
    if worker is not None and worker.holding is not None:
        query = worker.holding
        _send(worker, (query.kind, query.payload, query.declared, query.arrival))


def _send(worker: _Worker, message: object) -> None:
    """Send ``message`` to ``worker``; if it has died, its reader thread deals with that."""
    with contextlib.suppress(OSError):
        worker.connection.send(message)


def planner_for(
    handler: Handler,
    workers: int,
    planner: PlanFunction | None = None,
    *,
    express_s: float = DEFAULT_EXPRESS_MS / 1000,
    max_rss: int = int(DEFAULT_WORKER_MAX_RSS_MB * MIB),
    max_vm: int = int(DEFAULT_WORKER_MAX_VM_MB * MIB),
) -> ThreadPlanner | PlannerPool:
    """A :class:`ThreadPlanner` for ``workers = 0``, else a started :class:`PlannerPool`."""
    if workers == 0:
        return ThreadPlanner(handler)
    pool = PlannerPool(
        handler.model,
        workers,
        handler.max_payload,
        handler.max_reply,
        planner,
        express_s=express_s,
        max_rss=max_rss,
        max_vm=max_vm,
        deadline_s=handler.deadline_s,
    )
    try:
        pool.wait_ready()
    except BaseException:
        pool.shutdown()
        raise
    return pool


# --- in the worker process ----------------------------------------------------------------------


def _serve(
    connection: Connection,
    lane: str,
    model: RobotModel,
    max_payload: int,
    max_reply: int,
    planner: PlanFunction | None,
    deadline_s: float,
    express_s: float,
    max_vm: int,
    log_level: int,
) -> None:
    """A worker process of ``lane``: load the handler, say so, then answer queries (with its
    resident memory, bytes) until told to stop (``None``) or until the service's end of the
    pipe closes (the service ended)."""
    gc.freeze()  # the collector leaves the fork server's objects (and their shared pages) alone
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, signal.SIG_IGN)
    if lane == BULK:
        with contextlib.suppress(OSError):
            os.nice(BULK_NICE)
    logging.basicConfig(level=log_level, format="%(asctime)s %(name)s %(levelname)s %(message)s")
    logging.captureWarnings(True)  # as the service: numpy's warnings become log records
    bound_retained_memory()
    if max_vm:
        limit_address_space(max_vm)
    handler = Handler(
        model, max_payload=max_payload, max_reply=max_reply, planner=planner, deadline_s=deadline_s
    )
    handler.warm()  # the planner and its kernels now (the fork server's: loaded), not later
    answer = partial(handler.express, bound_s=express_s) if lane == EXPRESS else handler.plan
    resident_bytes = ResidentMeter()
    connection.send(os.getpid())
    while True:
        try:
            query = connection.recv()
        except (EOFError, OSError):
            return
        if query is None:
            return
        kind, payload, declared, arrival = query
        outcome = (
            handler.ik(payload, declared) if kind == IK else answer(payload, declared, arrival)
        )
        connection.send((outcome, resident_bytes()))


def limit_address_space(size: int) -> bool:
    """Cap this process's address space at ``size`` bytes (under a lower hard limit: that);
    False where it cannot."""
    try:
        import resource

        _, hard = resource.getrlimit(resource.RLIMIT_AS)
        soft = size if hard == resource.RLIM_INFINITY else min(size, hard)
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))
    except (ImportError, OSError, ValueError):
        return False
    return True


class ResidentMeter:
    """This process's resident memory, read from ``/proc/self/statm`` through a descriptor
    opened once (1.4 us a reading, against 9.5 us opening the file each time). Make it in the
    process that reads it: ``/proc/self`` is the process that opened it, so a descriptor
    inherited through a fork would read the parent's."""

    def __init__(self) -> None:
        try:
            self._fd: int | None = os.open("/proc/self/statm", os.O_RDONLY)
        except OSError:
            self._fd = None

    def __call__(self) -> int:
        """The resident memory now, bytes (0 where ``/proc`` does not say)."""
        if self._fd is None:
            return 0
        try:
            return int(os.pread(self._fd, STATM_BYTES, 0).split()[1]) * PAGE_BYTES
        except (OSError, IndexError, ValueError):
            return 0


STATM_BYTES = 256
"""Bytes read of ``/proc/self/statm``: its seven page counts, with room to spare."""


__all__ = [
    "IK",
    "PLAN",
    "BusyError",
    "Planner",
    "PlannerPool",
    "ResidentMeter",
    "ThreadPlanner",
    "WorkerDiedError",
    "planner_for",
]
