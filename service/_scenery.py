"""What a plan request adds to the picture of its plan: its obstacles and held objects."""

from __future__ import annotations

from typing import Any

import msgspec
from twinarm.schemas._codec import codec


class Scenery(msgspec.Struct):
    """A plan request's ``obstacles`` (shape objects, world frame) and ``held`` (per arm,
    shape objects in the flange frame), as sent; the request's other fields are skipped."""

    obstacles: list[dict[str, Any]] = []
    held: list[list[dict[str, Any]]] = msgspec.field(default_factory=lambda: [[], []])


def request_scenery(payload: bytes, encoding: str) -> Scenery:
    """The :class:`Scenery` of a plan request ``payload`` in ``encoding`` (``json`` or
    ``msgpack``); raises ``msgspec.DecodeError`` or ``ValueError`` if it does not decode."""
    return codec(encoding).decode(payload, Scenery)


__all__ = [
    "Scenery",
    "request_scenery",
]
