"""Encoding and decoding of contract messages, in JSON or MessagePack, with the same Structs.

An encoding is named by its MIME type, as Zenoh carries it: :data:`JSON` or :data:`MSGPACK`.
:func:`resolve_encoding` maps what a query declares (and, when it declares nothing specific,
what its payload looks like) to one of them.
"""

from __future__ import annotations

import json
import struct
from functools import cache
from typing import Any, TypeVar

import msgspec

JSON = "application/json"
MSGPACK = "application/msgpack"
ENCODINGS = (JSON, MSGPACK)

JSON_ALIASES = frozenset({JSON, "text/json"})
MSGPACK_ALIASES = frozenset({MSGPACK, "application/x-msgpack", "application/vnd.msgpack"})
UNSPECIFIED = frozenset(
    {"", "zenoh/bytes", "zenoh/string", "text/plain", "application/octet-stream"}
)
"""Declared encodings that say nothing about the format: the payload is sniffed."""

MSGPACK_MAP_MARKERS = frozenset({*range(0x80, 0x90), 0xDE, 0xDF})
"""First bytes of a MessagePack map (fixmap, map16, map32): every request is a map."""

T = TypeVar("T", bound=msgspec.Struct)


class UnsupportedEncodingError(ValueError):
    """A query declared an encoding that is neither JSON nor MessagePack."""

    def __init__(self, declared: str) -> None:
        super().__init__(f"unsupported encoding {declared!r}: send {JSON} or {MSGPACK}")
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
        encoded: bytes = self._encoder.encode(message)
        return encoded

    def decode(self, data: bytes, kind: type[T]) -> T:
        """Decode and validate ``data`` as ``kind``; raises ``msgspec.DecodeError`` or
        ``msgspec.ValidationError`` (a subclass) naming the path, e.g. ``$.start[3]``."""
        decoded: T = _decoder(self.encoding, kind).decode(data)
        return decoded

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


# --- duplicate keys ---------------------------------------------------------------------------
# msgspec, like most decoders, keeps the last of two equal keys in a map: {"start": S,
# "start": G, "goal": G} would plan G to G. The contract refuses such a payload instead; these
# functions find the first duplicated key of a payload that has already been decoded with its
# Struct (so it is well-formed, shallow and small).


def duplicate_key(data: bytes, encoding: str) -> tuple[str, str] | None:
    """The path of the first map (``$``, ``$.options``) that holds a key twice, and the key;
    ``None`` if every key is unique. ``data`` must be a payload that decoded without error.

    A payload that msgspec writes back byte for byte from its own decoding has no duplicated
    key (:func:`_rewritten_alike`: 1 us, against 10-15 us for the walk below, for a plan
    request); any other payload is walked."""
    if _rewritten_alike(data, encoding):
        return None
    if encoding == JSON:
        try:
            tree = json.loads(data, object_pairs_hook=_Map.from_pairs)
        except ValueError:
            return None
    else:
        try:
            tree, _ = _MsgpackReader(data).value(0)
        except (IndexError, struct.error, ValueError):
            return None
    return _first_duplicate(tree, "$")


def _rewritten_alike(data: bytes, encoding: str) -> bool:
    """Whether msgspec, decoding ``data`` without a type and encoding the result, writes
    ``data`` again. Then no map of it gives a key twice: a decoded map keeps one entry per key,
    so a map that gave one twice is written back with fewer entries (MessagePack: a smaller
    count in its header; JSON: fewer members), and the bytes differ where it begins."""
    try:
        if encoding == JSON:
            return msgspec.json.encode(msgspec.json.decode(data)) == data
        return msgspec.msgpack.encode(msgspec.msgpack.decode(data)) == data
    except (msgspec.DecodeError, msgspec.EncodeError, TypeError, ValueError, OverflowError):
        return False


class _Map(dict[Any, Any]):
    """A decoded map that remembers the keys it was given more than once."""

    duplicates: list[str]

    @classmethod
    def from_pairs(cls, pairs: list[tuple[Any, Any]]) -> _Map:
        result = cls()
        result.duplicates = []
        for key, value in pairs:
            if key in result:
                result.duplicates.append(str(key))
            result[key] = value
        return result


def _first_duplicate(value: Any, path: str) -> tuple[str, str] | None:
    if isinstance(value, _Map):
        if value.duplicates:
            return path, value.duplicates[0]
        children: Any = ((f"{path}.{key}", item) for key, item in value.items())
    elif isinstance(value, list):
        children = ((f"{path}[{index}]", item) for index, item in enumerate(value))
    else:
        return None
    for child_path, child in children:
        found = _first_duplicate(child, child_path)
        if found:
            return found
    return None


_FIXED_WIDTH = {
    0xC0: 0,
    0xC2: 0,
    0xC3: 0,
    0xCA: 4,
    0xCB: 8,
    0xCC: 1,
    0xCD: 2,
    0xCE: 4,
    0xCF: 8,
    0xD0: 1,
    0xD1: 2,
    0xD2: 4,
    0xD3: 8,
    0xD4: 2,
    0xD5: 3,
    0xD6: 5,
    0xD7: 9,
    0xD8: 17,
}
"""MessagePack scalars of fixed size: marker -> bytes after it (nil, bools, floats, ints,
fixext with its type byte)."""
_SIZED = {0xC4: 1, 0xC5: 2, 0xC6: 4, 0xD9: 1, 0xDA: 2, 0xDB: 4}
"""bin and str: marker -> width of the length that follows."""
_EXT = {0xC7: 1, 0xC8: 2, 0xC9: 4}
"""ext: marker -> width of the length that follows (then a type byte)."""
_CONTAINERS = {0xDC: (list, 2), 0xDD: (list, 4), 0xDE: (dict, 2), 0xDF: (dict, 4)}
_WIDTH_FORMAT = {1: ">B", 2: ">H", 4: ">I"}


class _MsgpackReader:
    """Just enough of a MessagePack reader to see map keys: strings are decoded (keys), other
    scalars are skipped and stand as ``None``; maps become :class:`_Map`."""

    def __init__(self, data: bytes) -> None:
        self.data = data

    def _length(self, at: int, width: int) -> int:
        return int(struct.unpack_from(_WIDTH_FORMAT[width], self.data, at)[0])

    def value(self, at: int) -> tuple[Any, int]:
        """The value starting at offset ``at`` and the offset after it."""
        marker = self.data[at]
        if marker <= 0x7F or marker >= 0xE0:
            return None, at + 1
        if 0xA0 <= marker <= 0xBF:
            return self._text(at + 1, marker & 0x1F)
        if 0x80 <= marker <= 0x8F:
            return self._map(at + 1, marker & 0x0F)
        if 0x90 <= marker <= 0x9F:
            return self._list(at + 1, marker & 0x0F)
        if marker in _FIXED_WIDTH:
            return None, at + 1 + _FIXED_WIDTH[marker]
        if marker in _SIZED:
            width = _SIZED[marker]
            size = self._length(at + 1, width)
            if marker >= 0xD9:
                return self._text(at + 1 + width, size)
            return None, at + 1 + width + size
        if marker in _EXT:
            width = _EXT[marker]
            return None, at + 2 + width + self._length(at + 1, width)
        if marker in _CONTAINERS:
            kind, width = _CONTAINERS[marker]
            count = self._length(at + 1, width)
            read = self._map if kind is dict else self._list
            return read(at + 1 + width, count)
        raise ValueError(f"not MessagePack: marker 0x{marker:02x}")

    def _text(self, at: int, size: int) -> tuple[str, int]:
        return self.data[at : at + size].decode("utf-8", "replace"), at + size

    def _list(self, at: int, count: int) -> tuple[list[Any], int]:
        items = []
        for _ in range(count):
            item, at = self.value(at)
            items.append(item)
        return items, at

    def _map(self, at: int, count: int) -> tuple[_Map, int]:
        pairs = []
        for _ in range(count):
            key, at = self.value(at)
            item, at = self.value(at)
            pairs.append((key, item))
        return _Map.from_pairs(pairs), at


__all__ = [
    "ENCODINGS",
    "JSON",
    "JSON_ALIASES",
    "MSGPACK",
    "MSGPACK_ALIASES",
    "MSGPACK_MAP_MARKERS",
    "UNSPECIFIED",
    "Codec",
    "T",
    "UnsupportedEncodingError",
    "codec",
    "decode",
    "duplicate_key",
    "encode",
    "resolve_encoding",
]
