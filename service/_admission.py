"""Admission: which queries a service instance takes in, and knowing when all are answered.

Every query taken in is counted *in flight* until it is answered (or dropped), so that
shutdown can wait for the last reply. A plan query goes to the planner unless ``max_pending``
queries already wait for one (those being planned not counted): then it is refused ``BUSY``
on the spot, in its own encoding (JSON if it has none the service speaks).
"""

from __future__ import annotations

import itertools
import threading
from concurrent.futures import Future

from twinarm.schemas import codes
from twinarm.schemas._codec import JSON, UnsupportedEncodingError, resolve_encoding

from ._workers import PLAN, BusyError, Planner
from .handler import Outcome, error_outcome

__all__ = ["Admission"]


class Admission:
    """The queries of one instance in flight, their sequence numbers, and the ``BUSY`` bound.

    Args:
        max_pending: queries that may wait for a planner before new ones get ``BUSY``.
    """

    def __init__(self, max_pending: int) -> None:
        self.max_pending = max_pending
        self._sequence = itertools.count(1)
        self._in_flight = 0
        """Queries taken in and not yet answered (guarded by :attr:`_answered`)."""
        self._answered = threading.Condition()

    def stamp(self) -> int:
        """The next query's sequence number (the instance's count of queries, from 1)."""
        return next(self._sequence)

    def enter(self) -> None:
        """A query is taken in: count it in flight until :meth:`leave`."""
        with self._answered:
            self._in_flight += 1

    def leave(self) -> None:
        """A query is answered (or dropped): count it out of the flight."""
        with self._answered:
            self._in_flight -= 1
            if self._in_flight == 0:
                self._answered.notify_all()

    def drain(self) -> None:
        """Wait until every query taken in is answered."""
        with self._answered:
            self._answered.wait_for(lambda: self._in_flight == 0)

    def submit(
        self,
        planner: Planner,
        payload: bytes,
        declared: str | None,
        arrival: float,
        kind: str = PLAN,
    ) -> Future[Outcome] | Outcome:
        """Hand a query of ``kind`` (arrived at ``arrival``, ``time.monotonic()`` s) to
        ``planner``: the future of its answer, or the ``BUSY`` answer if too many wait already."""
        try:
            return planner.submit(payload, declared, arrival, self.max_pending, kind)
        except BusyError:
            return self.busy(payload, declared)

    def busy(self, payload: bytes, declared: str | None) -> Outcome:
        """The ``BUSY`` error, in the request's encoding (JSON if it has none we speak)."""
        try:
            encoding = resolve_encoding(declared, payload)
        except UnsupportedEncodingError:
            encoding = JSON
        return error_outcome(
            encoding,
            None,
            codes.BUSY,
            f"{self.max_pending} queries are already waiting for a planner (those "
            "being planned not counted); retry later",
            {"max_pending": self.max_pending},
        )
