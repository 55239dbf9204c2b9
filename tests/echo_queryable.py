"""A stand-in for the service that only records what it receives: a queryable on
``<ns>/plan`` through a real Zenoh session, answering every query with an error reply (code
:data:`ECHO_CODE` unless told otherwise), so that a client returns at once. It needs neither the
planner nor the service, and shows the exact bytes a client sends.
"""

from __future__ import annotations

import json
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import zenoh
from twinarm.clients._session import service_config

ECHO_CODE = "ECHOED"
"""The code of the error reply the echo answers with by default."""


class Echo:
    """A queryable on ``<namespace>/plan`` that records ``(payload, encoding)`` of each query
    and answers with the error reply ``error``."""

    def __init__(
        self,
        session: zenoh.Session,
        namespace: str = "twinarm",
        error: dict[str, Any] | None = None,
    ) -> None:
        self.received: list[tuple[bytes, str]] = []
        self.error = error or {"code": ECHO_CODE, "message": "echoed", "detail": {}}
        self._lock = threading.Lock()
        self._queryable = session.declare_queryable(f"{namespace}/plan", self._answer)

    def _answer(self, query: zenoh.Query) -> None:
        payload = query.payload.to_bytes() if query.payload is not None else b""
        with self._lock:
            self.received.append((payload, str(query.encoding)))
        with query:
            query.reply_err(
                json.dumps(self.error).encode(), encoding=zenoh.Encoding("application/json")
            )

    def last(self) -> tuple[bytes, str]:
        """The last query's payload and encoding."""
        with self._lock:
            return self.received[-1]

    def undeclare(self) -> None:
        self._queryable.undeclare()


@contextmanager
def echo_on(endpoint: str, **settings: Any) -> Iterator[Echo]:
    """An :class:`Echo` in a peer session listening on ``endpoint`` (loopback)."""
    with zenoh.open(service_config(listen=[endpoint])) as session:
        echo = Echo(session, **settings)
        try:
            yield echo
        finally:
            echo.undeclare()
