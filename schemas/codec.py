"""Encoding and decoding of contract messages, in JSON or MessagePack, with the same Structs.

An encoding is named by its MIME type, as Zenoh carries it: :data:`JSON` or :data:`MSGPACK`.
:func:`resolve_encoding` maps what a query declares (and, when it declares nothing specific,
what its payload looks like) to one of them.
"""

from __future__ import annotations

from functools import cache
from typing import Any, TypeVar

import msgspec

JSON = "application/json"
MSGPACK = "application/msgpack"
ENCODINGS = (JSON, MSGPACK)

JSON_ALIASES = frozenset({JSON, "text/json"})
MSGPACK_ALIASES = frozenset({MSGPACK, "application/x-msgpack", "application/vnd.msgpack"})
UNSPECIFIED = frozenset({"", "zenoh/bytes", "zenoh/string", "text/plain",
                         "application/octet-stream"})
"""Declared encodings that say nothing about the format: the payload is sniffed."""

MSGPACK_MAP_MARKERS = frozenset({*range(0x80, 0x90), 0xDE, 0xDF})
"""First bytes of a MessagePack map (fixmap, map16, map32): every request is a map."""

T = TypeVar("T", bound=msgspec.Struct)


class UnsupportedEncodingError(ValueError):
    """A query declared an encoding that is neither JSON nor MessagePack."""

    def __init__(self, declared: str) -> None:
        super().__init__(
            f"unsupported encoding {declared!r}: send {JSON} or {MSGPACK}"
        )
        self.declared = declared


def resolve_encoding(declared: str | None, payload: bytes) -> str:
    """The encoding of a payload: :data:`JSON` or :data:`MSGPACK`.

    ``declared`` is the query's Zenoh encoding as a string (a ``;schema`` suffix is ignored).
    An unspecified one (none, ``zenoh/bytes``, ``text/plain``...) is sniffed: a payload that
    starts with a MessagePack map marker is MessagePack, anything else (text, as sent by
    zenoh's stock ``z_get`` example) JSON. Raises
    :class:`UnsupportedEncodingError` for any other declared encoding.
    """
    base = (declared or "").split(";", 1)[0].strip().lower()
    if base in JSON_ALIASES:
        return JSON
    if base in MSGPACK_ALIASES:
        return MSGPACK
    if base in UNSPECIFIED:
        return MSGPACK if payload[:1] and payload[0] in MSGPACK_MAP_MARKERS else JSON
    raise UnsupportedEncodingError(declared or "")


class Codec:
    """Encoders and typed decoders for one encoding (built once, reused)."""

    def __init__(self, encoding: str) -> None:
        if encoding not in ENCODINGS:
            raise ValueError(f"unknown encoding {encoding!r}; choose one of {list(ENCODINGS)}")
        self.encoding = encoding
        self._module = msgspec.json if encoding == JSON else msgspec.msgpack
        self._encoder = self._module.Encoder()

    def encode(self, message: Any) -> bytes:
        """Encode a Struct (or plain JSON-compatible values) to bytes."""
        return self._encoder.encode(message)

    def decode(self, data: bytes, kind: type[T]) -> T:
        """Decode and validate ``data`` as ``kind``; raises ``msgspec.DecodeError`` or
        ``msgspec.ValidationError`` (a subclass) naming the path, e.g. ``$.start[3]``."""
        return _decoder(self.encoding, kind).decode(data)

    def decode_untyped(self, data: bytes) -> Any:
        """Decode ``data`` to plain values without a schema."""
        return self._module.decode(data)


@cache
def _decoder(encoding: str, kind: type) -> Any:
    module = msgspec.json if encoding == JSON else msgspec.msgpack
    return module.Decoder(kind)


@cache
def codec(encoding: str) -> Codec:
    """The shared :class:`Codec` of ``encoding``."""
    return Codec(encoding)


def encode(message: Any, encoding: str) -> bytes:
    """Encode ``message`` in ``encoding``."""
    return codec(encoding).encode(message)


def decode(data: bytes, kind: type[T], encoding: str) -> T:
    """Decode ``data`` in ``encoding`` as ``kind`` (validating every field)."""
    return codec(encoding).decode(data, kind)
