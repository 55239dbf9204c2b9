"""Which instance serves the shared keys ``<ns>/plan`` and ``<ns>/model``: one, by liveliness.

Behind a Zenoh router a query on a key that several *complete* queryables serve goes to one of
them; between peers it goes to all of them, so two instances would both plan it. So only one
instance declares the shared queryables: the one whose session id is the smallest among the
liveliness tokens ``<ns>/instances/<zid>`` it sees. :class:`SharedKeys` watches the tokens and
declares or undeclares the shared queryables as instances come and go; when the holder dies,
the next takes over as soon as its token is dropped (milliseconds for a process that ends, the
session's lease for a silent link). For a moment while instances come and go two may hold
them (an old client then gets two replies, one of them consolidated away when both are
plans), or none.

The SDK does not depend on this: it asks the instances' own keys (``twinarm.clients``).
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Any

import zenoh
from twinarm.schemas._keys import instances_selector, token_instance

__all__ = ["INITIAL_GET_TIMEOUT_S", "SharedKeys"]

INITIAL_GET_TIMEOUT_S = 1.0
"""Longest wait (s) for the tokens of the instances already up when an instance starts."""


class SharedKeys:
    """Holds the shared queryables while this instance's id is the smallest one up.

    Args:
        session: the instance's session.
        namespace: the service's namespace.
        zid: the instance's session id.
        declare: declares the shared queryables; returns them (each has ``undeclare()``).
    """

    def __init__(
        self,
        session: zenoh.Session,
        namespace: str,
        zid: str,
        declare: Callable[[], list[Any]],
    ) -> None:
        self._namespace = namespace
        self._zid = zid
        self._declare = declare
        self._held: list[Any] = []
        self._up = {zid}
        self._changed = threading.Condition()
        self._closing = False
        selector = instances_selector(namespace)
        self._subscriber = session.liveliness().declare_subscriber(
            selector, zenoh.handlers.Callback(self._on_token)
        )
        for reply in session.liveliness().get(selector, timeout=INITIAL_GET_TIMEOUT_S):
            other = None if reply.ok is None else token_instance(namespace, str(reply.ok.key_expr))
            if other is not None:
                self._up.add(other)
        with self._changed:
            self._settle()
        self._thread = threading.Thread(
            target=self._follow, name="twinarm-shared-keys", daemon=True
        )
        self._thread.start()

    @property
    def held(self) -> bool:
        """Whether this instance serves the shared keys now."""
        return bool(self._held)

    def _on_token(self, sample: zenoh.Sample) -> None:
        zid = token_instance(self._namespace, str(sample.key_expr))
        if zid is None:  # a wildcard token: not an instance
            return
        with self._changed:
            if sample.kind == zenoh.SampleKind.PUT:
                self._up.add(zid)
            elif zid != self._zid:
                self._up.discard(zid)
            self._changed.notify()

    def _follow(self) -> None:
        """Declare or undeclare after every change, off Zenoh's callback thread."""
        with self._changed:
            while not self._closing:
                self._changed.wait()
                if not self._closing:
                    self._settle()

    def _settle(self) -> None:
        """Hold the shared queryables if and only if this instance's id is the smallest."""
        first = min(self._up) == self._zid
        if first and not self._held:
            self._held = self._declare()
        elif not first and self._held:
            self._release()

    def _release(self) -> None:
        for queryable in self._held:
            queryable.undeclare()
        self._held = []

    def close(self) -> None:
        """Undeclare the shared queryables (if held) and stop watching."""
        with self._changed:
            self._closing = True
            self._changed.notify()
        self._thread.join()
        with self._changed:
            self._release()
        self._subscriber.undeclare()
