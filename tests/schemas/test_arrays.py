"""MessagePack float64 arrays from and to numpy: the same bytes as msgspec, or a clear refusal."""

from __future__ import annotations

import msgspec
import numpy as np
import pytest
from twinarm.schemas._arrays import decode_msgpack_floats, encode_msgpack_floats

RNG = np.random.default_rng(7)


@pytest.mark.parametrize(
    "shape",
    [
        (0,),
        (1,),
        (15,),
        (16,),
        (70_000,),
        (0, 14),
        (1, 14),
        (15, 14),
        (16, 14),
        (469, 14),
        (3, 16),
        (2, 1),
    ],
)
def test_bytes_are_msgspecs_and_read_back_exactly(shape) -> None:
    values = RNG.normal(size=shape) * 10.0 ** RNG.integers(-300, 300, size=shape)
    if values.size:
        values.flat[0] = -0.0
    data = encode_msgpack_floats(values)
    assert data == msgspec.msgpack.encode(values.tolist())
    width = shape[1] if len(shape) == 2 else None
    back = decode_msgpack_floats(data, width)
    assert back is not None and back.shape == values.shape and back.dtype == np.float64
    assert back.tobytes() == values.tobytes()  # bit for bit, the sign of zero included


@pytest.mark.parametrize(
    "rows, width",
    [
        ([[1, 2.0]], 2),  # an integer item
        ([[1.0, 2.0], [3.0]], 2),  # a short row
        ([[1.0, 2.0]], 3),  # another width than asked
        ([[1.0, "x"]], 2),  # not a number
    ],
)
def test_other_layouts_are_left_to_the_generic_decoder(rows, width) -> None:
    assert decode_msgpack_floats(msgspec.msgpack.encode(rows), width) is None


def test_float32_items_are_not_read_as_float64() -> None:
    data = bytes([0x91, 0xCA]) + np.float32(1.5).astype(">f4").tobytes()
    assert decode_msgpack_floats(data) is None
    assert decode_msgpack_floats(b"") is None
    assert decode_msgpack_floats(b"\x81") is None


def test_three_dimensions_are_refused() -> None:
    with pytest.raises(ValueError, match=r"expected a 1-D or 2-D array, got shape \(1, 1, 1\)"):
        encode_msgpack_floats(np.zeros((1, 1, 1)))
