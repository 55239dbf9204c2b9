"""The key expressions of the service's contract under a namespace ``<ns>``.

* ``<ns>/<kind>``: the shared key of a kind of query (``plan``, ``model``), served by one
  instance at a time;
* ``<ns>/<kind>/<zid>``: the same, on the own key of the instance with session id ``zid``;
* ``<ns>/instances/<zid>``: the liveliness token of that instance, declared while it serves.

The service declares them and the SDK finds the instances by them; both take the names here.
"""

from __future__ import annotations

import re

__all__ = [
    "INSTANCES",
    "SESSION_ID",
    "instance_token",
    "instances_selector",
    "own_key",
    "shared_key",
    "token_instance",
]

INSTANCES = "instances"
"""The chunk under the namespace holding the instances' liveliness tokens."""
SESSION_ID = re.compile(r"[1-9a-f][0-9a-f]{0,31}")
"""A Zenoh session id as Zenoh prints it: 1 to 32 lower-case hex digits, no leading zero."""


def shared_key(namespace: str, kind: str) -> str:
    """``<ns>/<kind>``: the key every instance of the namespace may serve (one at a time)."""
    return f"{namespace}/{kind}"


def own_key(namespace: str, kind: str, zid: str) -> str:
    """``<ns>/<kind>/<zid>``: the key of instance ``zid`` alone."""
    return f"{namespace}/{kind}/{zid}"


def instance_token(namespace: str, zid: str) -> str:
    """``<ns>/instances/<zid>``: the liveliness token of instance ``zid``."""
    return f"{namespace}/{INSTANCES}/{zid}"


def instances_selector(namespace: str) -> str:
    """``<ns>/instances/*``: every instance's token."""
    return f"{namespace}/{INSTANCES}/*"


def token_instance(namespace: str, key: str) -> str | None:
    """The session id that the token ``key`` announces, ``None`` if its last chunk is none
    (a wildcard token such as ``*`` or ``**``, or a key outside the namespace's tokens)."""
    prefix = f"{namespace}/{INSTANCES}/"
    if not key.startswith(prefix):
        return None
    zid = key[len(prefix) :]
    return zid if SESSION_ID.fullmatch(zid) else None
