"""The service instances up under a namespace, from their liveliness tokens.

Every twinarm service instance declares the liveliness token ``<ns>/instances/<zid>`` (its
Zenoh session id) and serves ``<ns>/plan/<zid>`` and ``<ns>/model/<zid>``.
:class:`Instances` subscribes to the tokens (with their history: the instances already up are
announced at once) and tells who is up, and who has just gone: Zenoh drops the token of an
instance whose session ends, closed or killed, or whose link stays silent past its lease.

A token whose last chunk is not a session id (``*``, ``**``) names no instance and is left out.
Anyone who may declare a liveliness token under the namespace can announce an instance: given
the session ids the operator trusts, :class:`Instances` leaves every other token out of
:meth:`Instances.up` and lists it in :meth:`Instances.untrusted` instead (docs/security.md).
"""

from __future__ import annotations

import queue
import threading
from typing import Any

import zenoh
from twinarm.schemas._keys import SESSION_ID, instances_selector, token_instance

__all__ = ["GONE", "SESSION_ID", "Instances"]

GONE = object()
"""Put into a watcher's queue when the instance it watches drops its token."""


class Instances:
    """The set of instances up under ``namespace``, kept current by a liveliness subscriber.

    Args:
        session: an open Zenoh session.
        namespace: the service's namespace.
        trusted: the session ids of the instances to use; ``None``: every instance seen.
    """

    def __init__(
        self, session: zenoh.Session, namespace: str, trusted: frozenset[str] | None = None
    ) -> None:
        self._namespace = namespace
        self._trusted = trusted
        self._lock = threading.Lock()
        self._up: set[str] = set()
        self._untrusted: set[str] = set()
        self._watchers: dict[str, set[queue.SimpleQueue[Any]]] = {}
        self._subscriber = session.liveliness().declare_subscriber(
            instances_selector(namespace), zenoh.handlers.Callback(self._on_token), history=True
        )

    def _on_token(self, sample: zenoh.Sample) -> None:
        zid = token_instance(self._namespace, str(sample.key_expr))
        if zid is None:  # a wildcard token ("*", "**"): not an instance
            return
        if self._trusted is not None and zid not in self._trusted:
            with self._lock:
                if sample.kind == zenoh.SampleKind.PUT:
                    self._untrusted.add(zid)
                else:
                    self._untrusted.discard(zid)
            return
        with self._lock:
            if sample.kind == zenoh.SampleKind.PUT:
                self._up.add(zid)
                return
            self._up.discard(zid)
            watchers = list(self._watchers.get(zid, ()))
        for watcher in watchers:
            watcher.put(GONE)

    def up(self) -> list[str]:
        """The session ids of the instances up, sorted (the same order in every client)."""
        with self._lock:
            return sorted(self._up)

    def untrusted(self) -> list[str]:
        """The session ids of the tokens up that are not trusted, sorted (left unused)."""
        with self._lock:
            return sorted(self._untrusted)

    def watch(self, zid: str, watcher: queue.SimpleQueue[Any]) -> bool:
        """Put :data:`GONE` into ``watcher`` when instance ``zid`` goes; False if it is gone
        already."""
        with self._lock:
            if zid not in self._up:
                return False
            self._watchers.setdefault(zid, set()).add(watcher)
            return True

    def unwatch(self, zid: str, watcher: queue.SimpleQueue[Any]) -> None:
        """Stop watching ``zid`` for ``watcher``."""
        with self._lock:
            watchers = self._watchers.get(zid)
            if watchers is not None:
                watchers.discard(watcher)
                if not watchers:
                    del self._watchers[zid]

    def close(self) -> None:
        """Undeclare the subscriber."""
        self._subscriber.undeclare()
