"""Encoding resolution and the error codes of the contract."""

from __future__ import annotations

import pytest
from twinarm.schemas import codes
from twinarm.schemas.codec import JSON, MSGPACK, UnsupportedEncodingError, encode, resolve_encoding


@pytest.mark.parametrize("declared, payload, expected", [
    ("application/json", b"\x81", JSON),
    ("text/json", b"", JSON),
    ("application/msgpack", b"{", MSGPACK),
    ("application/x-msgpack;schema", b"", MSGPACK),
    (None, b'{"start": []}', JSON),
    ("zenoh/bytes", b'  {"start": []}', JSON),
    ("zenoh/bytes", encode({"start": []}, MSGPACK), MSGPACK),
    ("text/plain", b"not json", JSON),
    (None, b"", JSON),
])
def test_resolve_encoding(declared, payload, expected) -> None:
    assert resolve_encoding(declared, payload) == expected


def test_an_unsupported_encoding_is_named() -> None:
    with pytest.raises(UnsupportedEncodingError) as error:
        resolve_encoding("application/cbor", b"\xa0")
    assert str(error.value) == ("unsupported encoding 'application/cbor': send "
                                "application/json or application/msgpack")


def test_the_contract_repeats_every_planner_code() -> None:
    from twinarm.planner.errors import CODES

    assert codes.PLANNER_CODES == CODES


def test_codes_are_unique_upper_case_words() -> None:
    assert len(set(codes.CODES)) == len(codes.CODES)
    assert all(code.isupper() and " " not in code for code in codes.CODES)
