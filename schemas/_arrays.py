"""MessagePack float64 arrays straight to and from numpy, byte-identical to msgspec's encoding.

A trajectory is thousands of floats; going through Python lists costs ~20 ns a float each way
(``tolist`` and back), more than the rest of a query. MessagePack writes a float64 as the byte
``0xcb`` and 8 big-endian bytes, and an array as a length header, so an (N, 14) float64 array is
a fixed byte layout that numpy builds and reads in one pass. :func:`encode_msgpack_floats` gives
exactly the bytes ``msgspec.msgpack.encode(array.tolist())`` gives; :func:`decode_msgpack_floats`
reads that layout and returns ``None`` for any other (so that a caller falls back to the
generic decoder, e.g. for a peer that wrote integers or float32).

Importing this module imports numpy: the schemas package itself does not.
"""

from __future__ import annotations

import numpy as np

FLOAT64 = 0xCB
"""MessagePack marker of a float64."""
_BIG_ENDIAN = np.dtype(">f8")


def array_header(length: int) -> bytes:
    """The MessagePack header of an array of ``length`` items."""
    if length < 16:
        return bytes([0x90 | length])
    if length < 1 << 16:
        return b"\xdc" + length.to_bytes(2, "big")
    return b"\xdd" + length.to_bytes(4, "big")


def encode_msgpack_floats(values: np.ndarray) -> bytes:
    """A 1-D array as a MessagePack array of float64, a 2-D one as an array of such rows."""
    values = np.asarray(values, dtype=float)
    if values.ndim == 1:
        return array_header(values.size) + _items(values).tobytes()
    if values.ndim != 2:
        raise ValueError(f"expected a 1-D or 2-D array, got shape {values.shape}")
    rows, cols = values.shape
    head = np.frombuffer(array_header(cols), dtype=np.uint8)
    out = np.empty((rows, head.size + 9 * cols), dtype=np.uint8)
    out[:, : head.size] = head
    out[:, head.size :] = _items(values).reshape(rows, 9 * cols)
    return array_header(rows) + out.tobytes()


def decode_msgpack_floats(data: bytes, width: int | None = None) -> np.ndarray | None:
    """Read what :func:`encode_msgpack_floats` writes: shape (N,) if ``width`` is None, else
    (N, width). Returns ``None`` if ``data`` has any other layout."""
    rows, offset = _read_header(data, 0)
    if rows is None:
        return None
    if width is None:
        return _values(data, offset, rows)
    head = array_header(width)
    row_size = len(head) + 9 * width
    if len(data) - offset != rows * row_size:
        return None
    table = np.frombuffer(data, dtype=np.uint8, offset=offset).reshape(rows, row_size)
    if rows and not (table[:, : len(head)] == np.frombuffer(head, dtype=np.uint8)).all():
        return None
    items = np.ascontiguousarray(table[:, len(head) :]).reshape(rows * width, 9)
    if not (items[:, 0] == FLOAT64).all():
        return None
    return items[:, 1:].copy().view(_BIG_ENDIAN).reshape(rows, width).astype(float)


def _items(values: np.ndarray) -> np.ndarray:
    """Shape (..., 9) uint8: the marker then the big-endian bytes of each value."""
    flat = np.ascontiguousarray(values, dtype=_BIG_ENDIAN).reshape(-1)
    items = np.empty((flat.size, 9), dtype=np.uint8)
    items[:, 0] = FLOAT64
    items[:, 1:] = flat.view(np.uint8).reshape(-1, 8)
    return items


def _read_header(data: bytes, offset: int) -> tuple[int | None, int]:
    if len(data) <= offset:
        return None, offset
    first = data[offset]
    if 0x90 <= first <= 0x9F:
        return first & 0x0F, offset + 1
    if first == 0xDC and len(data) >= offset + 3:
        return int.from_bytes(data[offset + 1 : offset + 3], "big"), offset + 3
    if first == 0xDD and len(data) >= offset + 5:
        return int.from_bytes(data[offset + 1 : offset + 5], "big"), offset + 5
    return None, offset


def _values(data: bytes, offset: int, count: int) -> np.ndarray | None:
    if len(data) - offset != 9 * count:
        return None
    items = np.frombuffer(data, dtype=np.uint8, offset=offset).reshape(count, 9)
    if not (items[:, 0] == FLOAT64).all():
        return None
    return items[:, 1:].copy().view(_BIG_ENDIAN).reshape(count).astype(float)


__all__ = [
    "FLOAT64",
    "array_header",
    "decode_msgpack_floats",
    "encode_msgpack_floats",
]
